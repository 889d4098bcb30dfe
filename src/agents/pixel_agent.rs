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

/// An algorithm `A` on the features of a pixel encoder.
pub struct PixelAgent<A: Agent + ?Sized = dyn Agent> {
    inner: Box<A>,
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

impl<A: Agent + ?Sized> PixelAgent<A> {
    /// The encoder of `spec.pixels` (drawn from `init_rng`), then the
    /// algorithm `make` builds on its features (drawn after it).
    pub fn new(spec: &RunSpec, init_rng: &mut Rng, make: impl FnOnce(usize, &mut Rng) -> Box<A>) -> Self {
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

impl<A: Agent + ?Sized> Agent for PixelAgent<A> {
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

    fn retune(&mut self, spec: &RunSpec) {
        self.encoder.set_lr(spec.critic_lr);
        self.inner.retune(spec);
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
impl<A: Agent + ?Sized> Persist for PixelAgent<A> {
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

/// The whole pixel update against the same update written in libtorch ops.
#[cfg(test)]
mod drq_tests {
    use super::*;
    use crate::agents::nn::reference::{
        squashed_sample, standard_normal_values, to_vec, TorchCritic, TorchEncoder, TorchMlp,
    };
    use crate::agents::{ActionBounds, Sac};
    use crate::spec::{Algorithm, Observation, PixelSpec};
    use rand::Rng as _;
    use tch::nn::{Optimizer, OptimizerConfig, VarStore};
    use tch::{Kind, Tensor};

    /// DrQ's random shift in libtorch ops: `images` (NHWC bytes) / 255 as NCHW,
    /// replicate-padded by `pad`, each cropped back at its (row, column) offset.
    fn shifted(images: &[u8], offsets: &[(usize, usize)], (h, w, c): (usize, usize, usize), pad: usize) -> Tensor {
        let n = offsets.len() as i64;
        let x = Tensor::from_slice(images).view([n, h as i64, w as i64, c as i64]).to_kind(Kind::Float) / 255.0;
        let padded = x.permute([0, 3, 1, 2]).pad([pad as i64; 4], "replicate", None);
        let crops: Vec<Tensor> = (offsets.iter().enumerate())
            .map(|(i, &(oy, ox))| padded.get(i as i64).narrow(1, oy as i64, h as i64).narrow(2, ox as i64, w as i64))
            .collect();
        Tensor::stack(&crops, 0)
    }

    /// |x − y| ≤ tol · scale element-wise, scale = max(1, max |y|) when `relative_to_largest`, else max(1, |y|).
    fn assert_close(x: &[f32], y: &[f32], tol: f32, relative_to_largest: bool, what: &str) {
        assert_eq!(x.len(), y.len(), "{what}: lengths");
        let largest = y.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(largest > 0.0, "{what}: all zeros");
        for (k, (a, b)) in x.iter().zip(y).enumerate() {
            let scale = if relative_to_largest { largest.max(1e-3) } else { b.abs().max(1.0) };
            assert!((a - b).abs() <= tol * scale, "{what}[{k}]: {a} vs libtorch's {b}");
        }
    }

    /// libtorch's Adam (its defaults: β 0.9, 0.999, ε 1e-8) over the variables of `vs`.
    fn adam(vs: &VarStore, lr: f64) -> Optimizer {
        tch::nn::Adam::default().build(vs, lr).expect("an Adam over a var store")
    }

    #[test]
    fn three_pixel_updates_are_drqs_sac_in_libtorch_step_for_step() {
        // DrQ's shift of 4 on 16 × 16 pictures, 3 stacked RGB frames; a small encoder and SAC-autotune.
        let spec = RunSpec {
            algorithm: Algorithm::SacAutotune,
            observation: Observation::Pixels,
            pixels: PixelSpec { size: 16, filters: 4, features: 6, ..PixelSpec::default() },
            hidden: vec![8, 8],
            actor_lr: 3e-3,
            critic_lr: 2e-3,
            alpha_lr: 5e-2,
            alpha: 0.3,
            discount: 0.9,
            soft_target_tau: 0.1,
            ..RunSpec::default()
        };
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        let make = |features: usize, rng: &mut Rng| Box::new(Sac::new(&spec, features, bounds, rng));
        let mut agent: PixelAgent<Sac> = PixelAgent::new(&spec, &mut crate::rng::seeded(3), make);
        let (image, len, pad) = (agent.image(), agent.encoder.online.input_len(), spec.pixels.shift);
        assert_eq!((image, pad), ((16, 16, 9), 4));
        let n = 6;
        let mut rng = crate::rng::seeded(4);
        let mut bytes = |count: usize| -> Vec<u8> { (0..count).map(|_| rng.random::<u8>()).collect() };
        let batch = Batch {
            pixels: bytes(n * len),
            next_pixels: bytes(n * len),
            actions: vec![0.5, -1.0, 1.5, 0.0, -1.9, 0.8],
            rewards: vec![-1.0, -2.0, -0.5, -3.0, -0.1, -6.0],
            dones: vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            weights: vec![1.0, 0.5, 2.0, 1.0, 0.7, 1.3],
            indices: (0..n).collect(),
            ..Batch::default()
        };

        // The same networks as libtorch variables (online) and constants (targets).
        let stores: Vec<VarStore> = (0..4).map(|_| VarStore::new(tch::Device::Cpu)).collect();
        let phi = TorchEncoder::in_store(&agent.encoder.online, &stores[0].root());
        let phi_target = TorchEncoder::of(agent.encoder.target(), false);
        let nets = &agent.inner.nets;
        let q = TorchCritic::in_store(&nets.critic.online, &stores[1].root());
        let q_target = TorchCritic::of(nets.critic.target(), false);
        let pi = TorchMlp::in_store(&nets.actor.online, &stores[2].root());
        let log_alpha = stores[3].root().var_copy("log_alpha", &Tensor::from_slice(&[spec.alpha.ln() as f32]));
        let (mut opt_phi, mut opt_q) = (adam(&stores[0], spec.critic_lr), adam(&stores[1], spec.critic_lr));
        let (mut opt_pi, mut opt_alpha) = (adam(&stores[2], spec.actor_lr), adam(&stores[3], spec.alpha_lr));
        let column = |v: &[f32]| Tensor::from_slice(v).view([n as i64, 1]);
        let (a, r, d, w) =
            (column(&batch.actions), column(&batch.rewards), column(&batch.dones), column(&batch.weights));
        let target_entropy = -1.0;

        for update in 0..3 {
            let seed = 20 + update;
            let mut out = Update::default();
            agent.update(&batch, &mut crate::rng::seeded(seed), &mut out);

            // The update's draws, in its order: the offsets of s, then of s′, then SAC's ξ′ and ξ.
            let mut draws = crate::rng::seeded(seed);
            let offsets: Vec<(usize, usize)> =
                (0..2 * n).map(|_| (draws.random_range(0..=2 * pad), draws.random_range(0..=2 * pad))).collect();
            let xi_next = column(&standard_normal_values(n, &mut draws));
            let xi = column(&standard_normal_values(n, &mut draws));
            let s = shifted(&batch.pixels, &offsets[..n], image, pad);
            let s2 = shifted(&batch.next_pixels, &offsets[n..], image, pad);
            let alpha = log_alpha.exp().detach();

            // Critics and encoder: y = r + γ(1 − d)(min Q̄(f_φ'(s′), a′) − α log π(a′|f_φ(s′))),
            // J_Q = Σ_i ½ mean(w (Q_i(f_φ(s), a) − y)²).
            let x = phi.forward(&s);
            let y = tch::no_grad(|| {
                let next = squashed_sample(&pi.forward(&phi.forward(&s2), 0), &xi_next, &agent.inner.nets.action);
                let soft_q = q_target.min_q(&phi_target.forward(&s2), &next.action) - &alpha * &next.log_prob;
                &r + (1.0 - &d) * soft_q * spec.discount
            });
            let j_q = (0..2)
                .map(|i| (&w * (q.q(&x, &a, i) - &y).square()).mean(None) * 0.5)
                .fold(Tensor::from(0.0f32), |s, t| s + t);
            opt_q.zero_grad();
            opt_phi.zero_grad();
            j_q.backward();
            let what = |name: &str| format!("update {update}: {name}");
            assert_close(&agent.inner.nets.critic.grad, &q.0.grads(), 1e-4, true, &what("∂J_Q/∂θ_Q"));
            assert_close(&agent.encoder.grad, &phi.grads(), 1e-4, true, &what("∂J_Q/∂φ"));
            opt_q.step();
            opt_phi.step();

            // Actor on f_φ(s) detached (the encoder before its step), the critics after theirs.
            let xd = x.detach();
            let policy = squashed_sample(&pi.forward(&xd, 0), &xi, &agent.inner.nets.action);
            let j_pi = (&alpha * &policy.log_prob - q.min_q(&xd, &policy.action)).mean(None);
            opt_pi.zero_grad();
            j_pi.backward();
            assert_close(&agent.inner.nets.actor.grad, &pi.grads(), 1e-4, true, &what("∂J_π/∂θ_π"));
            opt_pi.step();

            // Temperature, then the targets: θ̄ ← τθ + (1 − τ)θ̄, φ' ← τ_enc φ + (1 − τ_enc) φ'.
            let j_alpha = -(&log_alpha * (policy.log_prob.detach() + target_entropy)).mean(None);
            opt_alpha.zero_grad();
            j_alpha.backward();
            opt_alpha.step();
            q_target.0.follow(&q.0, spec.soft_target_tau);
            phi_target.follow(&phi, spec.pixels.encoder_tau);

            let metrics: Vec<f32> = out.metrics.iter().map(|m| m.unwrap() as f32).collect();
            let entropy = -policy.log_prob.mean(None);
            let expected: Vec<f32> =
                [&j_q, &j_pi, &alpha.view([1]).get(0), &entropy].iter().map(|t| t.double_value(&[]) as f32).collect();
            assert_close(&metrics, &expected, 1e-4, false, &what("J_Q, J_π, α, entropy"));
            let nets = &agent.inner.nets;
            for (ours, theirs, name) in [
                (agent.encoder.online.params(), phi.values(), "φ"),
                (agent.encoder.target().params(), phi_target.values(), "φ'"),
                (nets.critic.online.params(), q.0.values(), "θ_Q"),
                (nets.critic.target().params(), q_target.0.values(), "θ̄_Q"),
                (nets.actor.online.params(), pi.values(), "θ_π"),
            ] {
                assert_close(ours, &theirs, 1e-5, false, &what(name));
            }
        }
        // α after three steps: the next update reports it.
        let mut out = Update::default();
        agent.update(&batch, &mut crate::rng::seeded(99), &mut out);
        let alpha = to_vec(&log_alpha.exp())[0];
        assert!((out.metrics[2].unwrap() as f32 - alpha).abs() <= 1e-5 * alpha, "α {:?} vs {alpha}", out.metrics[2]);
    }
}
