//! Any built-in algorithm on pixels, as SAC-AE (Yarats et al. 2019) and DrQ
//! (Kostrikov et al. 2020) put an encoder below SAC: one encoder f_φ shared
//! by the actor and the critics, trained by the critics' loss alone; the
//! actor reads its features detached; the target critics read a target
//! encoder f_φ' that follows φ by Polyak averaging at its own rate.
//!
//! Per update, on a minibatch of stacks (s, a, r, s', d):
//!
//!   s, s'  ← aug(s), aug(s')        DrQ's random shift, each image its own offset
//!   x      = f_φ(s),  x' = f_φ(s') (detached),  x̄' = f_φ'(s')
//!   the algorithm's update on (x, a, r, x', d), its target critics on x̄'
//!   φ      ← Adam(φ, ∂J_Q/∂x · ∂x/∂φ)  at the critics' learning rate
//!   φ'     ← τ_enc φ + (1 − τ_enc) φ'
//!
//! ∂J_Q/∂x comes from the critics' written-out backward pass
//! ([`super::Agent::state_grad`]), ∂x/∂φ from the encoder's
//! ([`Encoder::backward`]). Acting (exploration and test phases) encodes the
//! unshifted stack with φ.

use super::actor_critic::{Network, Trained};
use super::augment::random_shift;
use super::nn::{Encoder, EncoderPass};
use super::{Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::RunSpec;

impl Network for Encoder {
    fn params(&self) -> &[f32] {
        Encoder::params(self)
    }
    fn params_mut(&mut self) -> &mut [f32] {
        Encoder::params_mut(self)
    }
}

/// An algorithm on the features of a pixel encoder.
pub struct PixelAgent {
    inner: Box<dyn Agent>,
    encoder: Trained<Encoder>,
    encoder_tau: f64,
    shift: usize,
    work: Work,
}

/// The buffers of an update, reused from update to update.
#[derive(Default)]
struct Work {
    /// f_φ on s (kept for the backward pass), on s', and f_φ' on s'.
    online: EncoderPass,
    next: EncoderPass,
    target: EncoderPass,
    /// The batch as the algorithm sees it: features for observations.
    features: Batch,
}

impl PixelAgent {
    /// The encoder of `spec.pixels` (drawn from `init_rng`), then the
    /// algorithm `make` builds on its features (drawn after it).
    pub fn new(spec: &RunSpec, init_rng: &mut Rng, make: impl FnOnce(usize, &mut Rng) -> Box<dyn Agent>) -> Self {
        let shape = spec.pixels.encoder();
        let encoder = Encoder::new(&shape, init_rng);
        let mut inner = make(shape.features, init_rng);
        inner.keep_state_grad();
        PixelAgent {
            inner,
            encoder: Trained::new(encoder, true, spec.critic_lr, spec.weight_decay),
            encoder_tau: spec.pixels.encoder_tau,
            shift: spec.pixels.shift,
            work: Work::default(),
        }
    }

    fn image(&self) -> (usize, usize, usize) {
        let s = self.encoder.online.shape();
        (s.height, s.width, s.channels)
    }

    /// f_φ of observations (rows of [0, 1] values, as the environment gives them), unshifted.
    fn encode(&self, obs: &[f32]) -> Vec<f32> {
        let len = self.encoder.online.input_len();
        let mut pass = EncoderPass::default();
        pass.input_mut(obs.len(), obs.len() / len).copy_from_slice(obs);
        self.encoder.online.forward(&mut pass);
        pass.features().to_vec()
    }
}

impl Agent for PixelAgent {
    fn metric_names(&self) -> &'static [&'static str] {
        self.inner.metric_names()
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        self.inner.act(&self.encode(obs))
    }

    fn keep_state_grad(&mut self) {
        self.inner.keep_state_grad();
    }

    fn state_grad(&self) -> &[f32] {
        self.inner.state_grad()
    }

    fn value(&self, obs: &[f32]) -> Option<Vec<f32>> {
        self.inner.value(&self.encode(obs))
    }

    fn start_episode(&mut self) {
        self.inner.start_episode();
    }

    fn explore(&mut self, obs: &[f32], actor: usize, episode: usize, rng: &mut Rng) -> Vec<f32> {
        let x = self.encode(obs);
        self.inner.explore(&x, actor, episode, rng)
    }

    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update) {
        let (n, image, len) = (batch.len(), self.image(), self.encoder.online.input_len());
        let w = &mut self.work;
        // s ← aug(s), s' ← aug(s'): every image of s, then of s', draws its offset.
        random_shift(&batch.pixels, n, image, self.shift, rng, w.online.input_mut(n * len, n));
        random_shift(&batch.next_pixels, n, image, self.shift, rng, w.next.input_mut(n * len, n));
        w.target.input_mut(n * len, n).copy_from_slice(w.next.input());
        self.encoder.online.forward(&mut w.online);
        self.encoder.online.forward(&mut w.next);
        self.encoder.target().forward(&mut w.target);

        let f = &mut w.features;
        for (to, from) in [(&mut f.obs, w.online.features()), (&mut f.next_obs, w.next.features())] {
            to.clear();
            to.extend_from_slice(from);
        }
        f.target_next_obs.clear();
        f.target_next_obs.extend_from_slice(w.target.features());
        for (to, from) in [
            (&mut f.actions, &batch.actions),
            (&mut f.rewards, &batch.rewards),
            (&mut f.dones, &batch.dones),
            (&mut f.discounts, &batch.discounts),
            (&mut f.weights, &batch.weights),
        ] {
            to.clear();
            to.extend_from_slice(from);
        }
        f.indices.clear();
        f.indices.extend_from_slice(&batch.indices);

        self.inner.update(&w.features, rng, out);

        // φ ← Adam(φ, ∂J_Q/∂φ), then φ' ← τφ + (1 − τ)φ'.
        let encoder = &mut self.encoder;
        encoder.online.backward(&mut w.online, self.inner.state_grad(), &mut encoder.grad);
        encoder.step();
        encoder.soft_update(self.encoder_tau);
    }
}

/// The algorithm's state, then φ, φ' and the encoder's Adam.
impl Persist for PixelAgent {
    fn save(&self, w: &mut StateWriter) {
        self.inner.save(w);
        w.section("encoder");
        self.encoder.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.inner.restore(r)?;
        r.section("encoder")?;
        self.encoder.restore(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::{ActionBounds, Sac};
    use crate::spec::{Algorithm, Observation, PixelSpec};
    use rand::Rng as _;

    #[test]
    fn the_critics_train_the_encoder_through_s_and_its_target_follows_at_its_own_rate() {
        let spec = RunSpec {
            algorithm: Algorithm::SacAutotune,
            observation: Observation::Pixels,
            pixels: PixelSpec { size: 16, features: 6, ..PixelSpec::default() },
            hidden: vec![8],
            critic_lr: 1e-2,
            ..RunSpec::default()
        };
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        let sac =
            |features: usize, rng: &mut Rng| -> Box<dyn Agent> { Box::new(Sac::new(&spec, features, bounds, rng)) };
        let mut agent = PixelAgent::new(&spec, &mut crate::rng::seeded(3), sac);
        let n = 5;
        let len = agent.encoder.online.input_len();
        let mut rng = crate::rng::seeded(4);
        let mut bytes = |count: usize| -> Vec<u8> { (0..count).map(|_| rng.random::<u8>()).collect() };
        let batch = Batch {
            pixels: bytes(n * len),
            next_pixels: bytes(n * len),
            actions: vec![0.5, -1.0, 1.5, 0.0, -2.0],
            rewards: vec![-1.0, -2.0, -0.5, -3.0, -0.1],
            dones: vec![0.0; n],
            weights: vec![1.0; n],
            indices: (0..n).collect(),
            ..Batch::default()
        };
        let (phi, phi_target) = (agent.encoder.online.params().to_vec(), agent.encoder.target().params().to_vec());
        assert_eq!(phi, phi_target, "φ' = φ at the start");
        agent.update(&batch, &mut crate::rng::seeded(5), &mut Update::default());

        // ∂J_Q/∂φ is the encoder's backward pass of ∂J_Q/∂x on the shifted s (the first n
        // offsets drawn), not on s'.
        let mut pass = EncoderPass::default();
        let shifted = pass.input_mut(n * len, n);
        random_shift(&batch.pixels, n, agent.image(), spec.pixels.shift, &mut crate::rng::seeded(5), shifted);
        let encoder = Encoder::new(&spec.pixels.encoder(), &mut crate::rng::seeded(3));
        assert_eq!(encoder.params(), &phi[..], "the encoder is drawn first from the init generator");
        encoder.forward(&mut pass);
        assert_eq!(agent.work.features.obs, pass.features(), "the critics read f_φ(aug(s))");
        let mut grads = vec![0.0; phi.len()];
        encoder.backward(&mut pass, agent.inner.state_grad(), &mut grads);
        assert_eq!(&agent.encoder.grad[..], &grads[..]);
        assert!(grads.iter().any(|&g| g != 0.0));
        assert_eq!(agent.inner.state_grad().len(), n * spec.pixels.features);

        // φ moved by Adam; φ' ← τφ + (1 − τ)φ' at the encoder's own τ.
        let phi_new = agent.encoder.online.params();
        assert!(phi_new.iter().zip(&phi).filter(|(a, b)| a != b).count() > phi.len() / 2);
        let tau = spec.pixels.encoder_tau;
        for ((&t, &p), &old) in agent.encoder.target().params().iter().zip(phi_new).zip(&phi_target) {
            let expected = tau * f64::from(p) + (1.0 - tau) * f64::from(old);
            assert!((f64::from(t) - expected).abs() <= 1e-6 * expected.abs().max(1.0), "{t} vs {expected}");
        }
        // The target critics read f_φ'(aug(s')), the actor f_φ(aug(s')): the same image, two
        // encoders, which differ from the second update on.
        assert_eq!(agent.work.features.target_next_obs, agent.work.features.next_obs);
        agent.update(&batch, &mut crate::rng::seeded(6), &mut Update::default());
        assert_eq!(agent.work.target.input(), agent.work.next.input());
        assert_ne!(agent.work.features.target_next_obs, agent.work.features.next_obs);
    }
}
