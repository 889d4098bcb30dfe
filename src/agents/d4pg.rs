//! D4PG — Barth-Maron et al. 2018, "Distributed Distributional Deterministic
//! Policy Gradients", Algorithm 1 (the learner).
//!
//! Actor π_θ and a distributional critic Z_w: `atoms` logits over the fixed
//! support z_k = v_min + kΔz ([`Support`]), p_k = softmax, Q = Σ_k p_k z_k.
//! Target copies θ', w'. Per update, on a minibatch of M N-step transitions
//! (x_t, a_t, r_{t:t+N−1} = Σ_{i<N} γ^i r_{t+i}, x_{t+N}, d, γ^N) from replay:
//!
//!   Y_t = Φ(r_{t:t+N−1} + γ^N (1 − d) Z_w'(x_{t+N}, π_θ'(x_{t+N})))       (target distribution, projected)
//!   δ_w = 1/M Σ_t w_t ∇_w (−Σ_k Y_tk log p_k(x_t, a_t))                   (critic: cross-entropy d(Y, Z))
//!   δ_θ = 1/M Σ_t ∇_θ π_θ(x_t) E[∇_a Z_w(x_t, a)]|_{a=π_θ(x_t)}           (actor: through the mean Q)
//!   w ← w − β δ_w,  θ ← θ + α δ_θ                                         (Adam, both)
//!   θ' ← τθ + (1 − τ)θ',  w' ← τw + (1 − τ)w'                             (soft_update)
//!   p_t ← d(Y_t, Z_w(x_t, a_t))                                           (priorities: each transition's loss)
//!
//! The paper copies the targets every t_target steps; here they move by
//! Polyak averaging at τ by default, as DDPG's (t_target = 1/τ on average),
//! or are copied every `d4pg.target_update_period` updates. acme's options
//! beside the paper's: dQ/da clipped to [−1, 1] (`d4pg.dqda_clipping`) and the
//! priority as KL(Y ‖ p) = H(Y, p) − H(Y) (`d4pg.priority: kl`). N-step
//! transitions are assembled by the replay side ([`crate::replay::NStep`]:
//! windows cut by a terminal state end there, those cut by a time limit
//! bootstrap with γ^m of their own length m); the K actors are K
//! environments the training loop steps in lockstep, each exploring with
//! clip(π(x) + σ·N(0, 1)·scale, bounds) from its own generator (σ =
//! `exploration_noise`, TD3's), or with `d4pg.exploration: ou` with the
//! study's DDPG noise, ε·OU, one process per actor. The gradients are written out
//! ([`CrossEntropy`], [`MeanValue`], [`Critic::backward`]); the `nn` tests
//! compare them with autograd.
//!
//! [`Critic::backward`]: super::nn::Critic::backward

use super::actor_critic::{ActorCritic, Shape};
use super::nn::categorical::{softmax, CrossEntropy, MeanValue, Support};
use super::nn::losses::PolicyWork;
use super::nn::Pass;
use super::noise::{Exploration, Gaussian};
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::math;
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::{D4pgNoise, D4pgPriority, RunSpec};

/// A D4PG learner (its actors are the training loop's environments).
pub struct D4pg {
    pub(super) nets: ActorCritic,
    bounds: ActionBounds,
    tau: f64,
    /// Copy the targets every this many updates instead of averaging at τ.
    target_update_period: Option<usize>,
    /// Updates done (counted for the periodic copies only).
    updates: u64,
    /// Whether the priorities are KL(Y ‖ p) rather than H(Y, p).
    kl_priority: bool,
    exploration: Exploration,
    clip_exploration: bool,
    /// The actor's objective, holding the support.
    objective: MeanValue,
    work: Work,
}

/// The buffers of an update, reused from update to update.
#[derive(Default)]
struct Work {
    target: Pass,
    next_actions: Vec<f32>,
    next_probs: Vec<f32>,
    /// γ^N (1 − d) per transition.
    discounts: Vec<f32>,
    /// Y, the projected target distributions (M × atoms).
    y: Vec<f32>,
    critic: Pass,
    loss: CrossEntropy,
    policy: PolicyWork,
}

impl D4pg {
    /// Builds the networks (drawn from `init_rng`) and optimisers of `spec`.
    pub fn new(spec: &RunSpec, obs_dim: usize, bounds: ActionBounds, init_rng: &mut Rng) -> Self {
        let d = &spec.d4pg;
        let exploration = match d.exploration {
            D4pgNoise::Gaussian => Exploration::Gaussian(Gaussian::new(spec.exploration_noise)),
            D4pgNoise::Ou => Exploration::study(&spec.ou, &spec.epsilon, bounds.low.len(), d.actors),
        };
        D4pg {
            nets: ActorCritic::new(spec, obs_dim, &bounds, Shape::distributional(spec), init_rng),
            bounds,
            tau: spec.soft_target_tau,
            target_update_period: d.target_update_period,
            updates: 0,
            kl_priority: d.priority == D4pgPriority::Kl,
            exploration,
            clip_exploration: spec.clip_exploration,
            objective: MeanValue::new(Support::of(spec), d.dqda_clipping),
            work: Work::default(),
        }
    }

    fn support(&self) -> &Support {
        &self.objective.support
    }

    /// Y = Φ(r + γ^N (1 − d) Z'(x', π'(x'))) into the work's `y`; returns
    /// the share of its mass the support clipped.
    fn target(&mut self, batch: &Batch) -> f64 {
        let (s2, n, atoms) = (&batch.next_obs, batch.len(), self.support().atoms);
        let w = &mut self.work;
        self.nets.target_actions(s2, n, &mut w.target, &mut w.next_actions);
        self.nets.critic.target().q(batch.critic_next_obs(), &w.next_actions, n, &mut w.target);
        softmax(w.target.output(), atoms, &mut w.next_probs);
        w.discounts.clear();
        w.discounts.extend(batch.discounts.iter().zip(&batch.dones).map(|(g, d)| g * (1.0 - d)));
        self.objective.support.project(&batch.rewards, &w.discounts, &w.next_probs, &mut w.y)
    }
}

/// Networks and targets, both optimisers, the OU processes (Gaussian noise
/// has no state), and with periodic target copies the updates done.
impl Persist for D4pg {
    fn save(&self, w: &mut StateWriter) {
        self.nets.save(w);
        self.exploration.save(w);
        if self.target_update_period.is_some() {
            w.u64(self.updates);
        }
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.nets.restore(r)?;
        self.exploration.restore(r)?;
        if self.target_update_period.is_some() {
            self.updates = r.u64()?;
        }
        Ok(())
    }
}

impl Agent for D4pg {
    fn metric_names(&self) -> &'static [&'static str] {
        &["critic_loss", "actor_loss"]
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        self.nets.act(obs)
    }

    fn keep_state_grad(&mut self) {
        self.nets.keep_state_grad();
    }

    fn state_grad(&self) -> &[f32] {
        self.nets.state_grad()
    }

    fn retune(&mut self, spec: &RunSpec) {
        self.nets.retune(spec);
        self.tau = spec.soft_target_tau;
    }

    fn start_episode(&mut self) {
        self.exploration.reset();
    }

    fn explore(&mut self, obs: &[f32], actor: usize, episode: usize, rng: &mut Rng) -> Vec<f32> {
        self.exploration.explore(&self.act(obs), actor, episode, &self.bounds, self.clip_exploration, rng)
    }

    fn update(&mut self, batch: &Batch, _rng: &mut Rng, out: &mut Update) {
        let (s, n, atoms) = (&batch.obs, batch.len(), self.support().atoms);
        let clipped_mass = self.target(batch);

        // Critic: minimise 1/M Σ w_t H(Y_t, Z(x_t, a_t)), its gradient written out (CrossEntropy).
        let (critic, w) = (&mut self.nets.critic, &mut self.work);
        critic.online.q(s, &batch.actions, n, &mut w.critic);
        w.loss.compute(w.critic.output(), &w.y, &batch.weights, atoms);
        critic.online.backward(&mut w.critic, &w.loss.grad, &mut critic.grad, self.nets.state_grad.as_mut());
        critic.step();

        // Actor: minimise −1/M Σ Q(x_t, π(x_t)), Q the critic's mean (MeanValue).
        let actor_loss = self.nets.policy_step(s, n, &mut self.objective, &mut w.policy);

        // soft_update: θ' ← τθ + (1 − τ)θ', w' ← τw + (1 − τ)w'; or θ' ← θ, w' ← w every t_target updates.
        match self.target_update_period {
            None => self.nets.soft_update(self.tau),
            Some(period) => {
                self.updates += 1;
                if self.updates % period as u64 == 0 {
                    self.nets.soft_update(1.0);
                }
            }
        }

        out.metrics.clear();
        out.metrics.extend([Some(w.loss.loss), Some(actor_loss)]);
        out.td_errors.clear();
        out.td_errors.extend_from_slice(&w.loss.per_row);
        if self.kl_priority {
            // KL(Y ‖ p) = H(Y, p) − H(Y), H(Y) = −Σ_k Y_k log Y_k over the atoms Y holds.
            for (priority, y) in out.td_errors.iter_mut().zip(w.y.chunks_exact(atoms)) {
                let entropy: f32 = y.iter().filter(|&&m| m > 0.0).map(|&m| -m * math::ln_f32(m)).sum();
                *priority = (*priority - entropy).max(0.0);
            }
        }
        out.clipped_mass = Some(clipped_mass);
    }

    fn value(&self, obs: &[f32]) -> Option<Vec<f32>> {
        let n = obs.len() / self.nets.obs_dim;
        let (mut pass, mut probs, mut q) = (Pass::default(), Vec::new(), Vec::new());
        self.nets.critic.online.q(obs, &self.act(obs), n, &mut pass);
        softmax(pass.output(), self.support().atoms, &mut probs);
        self.support().mean(&probs, &mut q);
        Some(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::testing::{critic_layers, fixed_batch, forward, layers, row, Layers};
    use crate::rng;
    use crate::spec::D4pgSpec;

    fn agent(spec: &RunSpec, seed: u64) -> D4pg {
        D4pg::new(spec, 3, ActionBounds { low: vec![-2.0], high: vec![2.0] }, &mut rng::seeded(seed))
    }

    /// A support the batch's targets leave at both ends: rewards −3.5 … −0.25.
    fn spec(lr: f64) -> RunSpec {
        let d4pg = D4pgSpec { atoms: 7, v_min: Some(-3.0), v_max: Some(0.5), ..D4pgSpec::default() };
        RunSpec {
            algorithm: crate::spec::Algorithm::D4pg,
            hidden: vec![5, 4],
            actor_lr: lr,
            critic_lr: lr,
            d4pg,
            ..RunSpec::default()
        }
    }

    fn softmax64(x: &[f64]) -> Vec<f64> {
        let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e: Vec<f64> = x.iter().map(|v| (v - max).exp()).collect();
        let sum: f64 = e.iter().sum();
        e.iter().map(|v| v / sum).collect()
    }

    /// The paper's projection (Bellemare et al. 2017, eq. 7), in f64:
    /// (ΦTZ)_i = Σ_j [1 − |clip(r + γ z_j) − z_i| / Δz]₀¹ p_j.
    fn projected(z: &[f64], r: f64, gamma: f64, p: &[f64]) -> Vec<f64> {
        let (lo, hi, dz) = (z[0], z[z.len() - 1], z[1] - z[0]);
        z.iter()
            .map(|zi| {
                let mass = |(zj, pj): (&f64, &f64)| {
                    (1.0 - ((r + gamma * zj).clamp(lo, hi) - zi).abs() / dz).clamp(0.0, 1.0) * pj
                };
                z.iter().zip(p).map(mass).sum()
            })
            .collect()
    }

    #[test]
    fn losses_and_priorities_match_the_equations() {
        // lr 0: the update computes everything but moves nothing, so the
        // networks read afterwards are the ones the losses were computed with.
        let mut agent = agent(&spec(0.0), 1);
        let mut batch = fixed_batch();
        // γ^N of 5-, 2- and 3-step transitions (γ = 0.9): the stored discounts, not spec.discount, bootstrap.
        batch.discounts = vec![0.9f32.powi(5), 0.81, 0.729];
        let mut update = Update::default();
        agent.update(&batch, &mut rng::seeded(0), &mut update);

        let (actor, critic) = (layers(&agent.nets.actor.online), critic_layers(&agent.nets.critic.online, 0));
        let (actor_t, critic_t) = (layers(agent.nets.actor.target()), critic_layers(agent.nets.critic.target(), 0));
        let z: Vec<f64> = (0..7).map(|k| -3.0 + k as f64 * 3.5 / 6.0).collect();
        let mu = |net: &Layers, s: &[f64]| 2.0 * forward(net, s)[0].tanh();
        let logits = |net: &Layers, s: &[f64], a: f64| forward(net, &[s[0], s[1], s[2], a]);
        let (mut critic_loss, mut actor_loss) = (0.0, 0.0);
        for i in 0..3 {
            let (s, s2) = (row(&batch.obs, 3, i), row(&batch.next_obs, 3, i));
            let p_next = softmax64(&logits(&critic_t, &s2, mu(&actor_t, &s2)));
            let gamma = f64::from(batch.discounts[i]) * (1.0 - f64::from(batch.dones[i]));
            let y = projected(&z, f64::from(batch.rewards[i]), gamma, &p_next);
            assert!((y.iter().sum::<f64>() - 1.0).abs() < 1e-12, "Y conserves mass");
            let p = softmax64(&logits(&critic, &s, f64::from(batch.actions[i])));
            let h: f64 = -y.iter().zip(&p).map(|(y, p)| y * p.ln()).sum::<f64>();
            assert!(
                (f64::from(update.td_errors[i]) - h).abs() < 1e-5,
                "priority[{i}]: {} vs H {h}",
                update.td_errors[i]
            );
            critic_loss += f64::from(batch.weights[i]) * h / 3.0;
            let p_mu = softmax64(&logits(&critic, &s, mu(&actor, &s)));
            actor_loss -= p_mu.iter().zip(&z).map(|(p, z)| p * z).sum::<f64>() / 3.0;
        }
        let (got_critic, got_actor) = (update.metrics[0].unwrap(), update.metrics[1].unwrap());
        assert!((got_critic - critic_loss).abs() < 1e-5, "critic loss {got_critic} vs {critic_loss}");
        assert!((got_actor - actor_loss).abs() < 1e-5, "actor loss {got_actor} vs {actor_loss}");
    }

    #[test]
    fn the_critic_learns_its_projected_target() {
        // Repeated updates on one batch: the critic's distribution approaches
        // the projected target, so the cross-entropy falls toward the target's entropy.
        let mut agent = agent(&RunSpec { hidden: vec![16, 16], actor_lr: 0.0, ..spec(1e-2) }, 2);
        let mut batch = fixed_batch();
        batch.discounts = vec![0.99; 3];
        let mut update = Update::default();
        agent.update(&batch, &mut rng::seeded(0), &mut update);
        let first = update.metrics[0].unwrap();
        for _ in 0..300 {
            agent.update(&batch, &mut rng::seeded(0), &mut update);
        }
        let entropy: f64 = (0..3)
            .map(|i| {
                let y = &agent.work.y[i * 7..(i + 1) * 7];
                let h: f64 = y.iter().filter(|&&m| m > 0.0).map(|&m| -f64::from(m) * f64::from(m).ln()).sum();
                f64::from(batch.weights[i]) * h / 3.0
            })
            .sum();
        let last = update.metrics[0].unwrap();
        assert!(last - entropy < 0.05 * (first - entropy), "cross-entropy {first} → {last}, floor {entropy}");
    }

    #[test]
    fn the_critic_has_one_member_of_atoms_outputs_and_small_initial_logits() {
        let agent = agent(&spec(1e-3), 3);
        assert_eq!(agent.nets.critic.online.members(), 1);
        let critic = critic_layers(&agent.nets.critic.online, 0);
        assert_eq!(critic.last().unwrap().1.len(), 7, "one logit per atom");
        assert!(critic.last().unwrap().0.iter().flatten().all(|w| w.abs() <= 3e-3), "DDPG's last-layer init");
        assert_eq!(critic, critic_layers(agent.nets.critic.target(), 0), "w' = w at the start");
    }

    #[test]
    fn a_critic_starts_at_its_initial_value_or_near_its_supports_midpoint() {
        // Q(s, π(s)) at two states, in f64 from the networks' parameters, on spec()'s support [−3, 0.5].
        let q_at = |agent: &D4pg| -> Vec<f64> {
            let (actor, critic) = (layers(&agent.nets.actor.online), critic_layers(&agent.nets.critic.online, 0));
            let z = |k: usize| -3.0 + k as f64 * 3.5 / 6.0;
            [[0.3, -0.2, 1.5], [-1.0, 0.9, -6.0]]
                .iter()
                .map(|s| {
                    let a = 2.0 * forward(&actor, s)[0].tanh();
                    let p = softmax64(&forward(&critic, &[s[0], s[1], s[2], a]));
                    p.iter().enumerate().map(|(k, pk)| pk * z(k)).sum()
                })
                .collect()
        };
        let eps = f64::from(crate::agents::nn::categorical::STARTING_UNIFORM);
        // Stated: (1 − ε)·value + ε·midpoint, between two atoms, on one, at an end.
        for value in [-1.1, -0.0833333, -3.0] {
            let stated = RunSpec { d4pg: D4pgSpec { initial_value: Some(value), ..spec(1e-3).d4pg }, ..spec(1e-3) };
            let expected = (1.0 - eps) * value + eps * -1.25;
            for q in q_at(&agent(&stated, 3)) {
                assert!((q - expected).abs() < 0.02, "initial value {value}: Q {q}, expected {expected}");
            }
        }
        // Without one, near the midpoint, as before.
        for q in q_at(&agent(&spec(1e-3), 3)) {
            assert!((q + 1.25).abs() < 0.02, "Q {q}, the midpoint −1.25");
        }
    }
}
