//! TD3 — Fujimoto et al. 2018, "Addressing Function Approximation Error in
//! Actor-Critic Methods", Algorithm 1.
//!
//! Deterministic actor π_φ, twin critics Q_θ1, Q_θ2 and target copies. Per
//! update, on a minibatch of N transitions (s, a, r, s', d):
//!
//!   ã  = clip(π_φ'(s') + ε, a_low, a_high),  ε ~ clip(N(0, σ̃), −c, c)   (target policy smoothing)
//!   y  = r + γ (1 − d) min_i Q_θ'i(s', ã)                                  (clipped double-Q)
//!   L  = Σ_i 1/N Σ w (y − Q_θi(s, a))²                                     (both critics)
//!   every `policy_delay` updates:
//!     ∇_φ J = 1/N Σ ∇_a Q_θ1(s, a)|_{a=π_φ(s)} ∇_φ π_φ(s)                  (minimise −Q_θ1(s, π(s)))
//!     θ'_i ← τθ_i + (1 − τ)θ'_i,  φ' ← τφ + (1 − τ)φ'                      (soft_update)
//!
//! σ̃, c and the exploration noise are in units of the action scale
//! ((high − low)/2). Exploration acts with clip(π(s) + N(0, σ), bounds).
//!
//! The gradients are taken by the chain rule written out ([`Critic::backward`],
//! [`losses::deterministic_policy_step`]) on the networks' own buffers; the
//! `nn` tests compare them with autograd. `critics` (default 2) sets the size
//! of the ensemble the minimum is taken over.
//!
//! [`Critic::backward`]: super::nn::Critic::backward

use super::actor_critic::{ActorCritic, Shape};
use super::nn::losses::{self, CriticError, PolicyWork};
use super::nn::Pass;
use super::noise::{self, Gaussian};
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::RunSpec;

/// A TD3 agent.
pub struct Td3 {
    pub(super) nets: ActorCritic,
    bounds: ActionBounds,
    discount: f64,
    tau: f64,
    policy_delay: usize,
    smoothing: Smoothing,
    exploration: Gaussian,
    clip_exploration: bool,
    /// Critic updates so far (the actor moves every `policy_delay`-th).
    updates: usize,
    work: Work,
}

/// The buffers of an update, reused from update to update.
#[derive(Default)]
struct Work {
    xi: Vec<f32>,
    target: Pass,
    next_actions: Vec<f32>,
    next_q: Vec<f32>,
    y: Vec<f32>,
    critic: Pass,
    error: CriticError,
    policy: PolicyWork,
}

impl Td3 {
    /// Builds the networks (drawn from `init_rng`) and optimisers of `spec`.
    pub fn new(spec: &RunSpec, obs_dim: usize, bounds: ActionBounds, init_rng: &mut Rng) -> Self {
        Td3 {
            nets: ActorCritic::new(spec, obs_dim, &bounds, Shape::deterministic(spec), init_rng),
            bounds,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            policy_delay: spec.policy_delay,
            smoothing: Smoothing { sigma: spec.target_noise as f32, clip: spec.target_noise_clip as f32 },
            exploration: Gaussian::new(spec.exploration_noise),
            clip_exploration: spec.clip_exploration,
            updates: 0,
            work: Work::default(),
        }
    }

    /// y = r + γ(1 − d) min_i Q'_i(s', clip(π'(s') + ε, bounds)) into the
    /// work's `y`, with the work's ξ for ε.
    fn target(&mut self, batch: &Batch) {
        let n = batch.len();
        let (low, high, k) = (&self.bounds.low, &self.bounds.high, self.bounds.low.len());
        let w = &mut self.work;
        self.nets.target_actions(&batch.next_obs, n, &mut w.target, &mut w.next_actions);
        let action_scale = &self.nets.action.action_scale;
        for (i, a) in w.next_actions.iter_mut().enumerate() {
            let eps = self.smoothing.noise(w.xi[i], action_scale[i % k]);
            *a = (*a + eps).max(low[i % k]).min(high[i % k]);
        }
        self.nets.critic.target().min_q(batch.critic_next_obs(), &w.next_actions, n, &mut w.target, &mut w.next_q);
        losses::bellman_target(batch, &w.next_q, self.discount, &mut w.y);
    }
}

/// TD3's target policy smoothing, in f32.
#[derive(Debug, Clone, Copy)]
struct Smoothing {
    /// σ̃, in units of the action scale.
    sigma: f32,
    /// c, in units of the action scale.
    clip: f32,
}

impl Smoothing {
    /// ε = clip(σ̃·ξ, −c, c)·action_scale for a standard normal ξ.
    fn noise(self, xi: f32, action_scale: f32) -> f32 {
        (xi * self.sigma).clamp(-self.clip, self.clip) * action_scale
    }
}

/// Networks and targets, both optimisers, the update count (the policy delay's phase).
impl Persist for Td3 {
    fn save(&self, w: &mut StateWriter) {
        self.nets.save(w);
        w.section("td3");
        w.u64(self.updates as u64);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.nets.restore(r)?;
        r.section("td3")?;
        self.updates = r.usize()?;
        Ok(())
    }
}

impl Agent for Td3 {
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

    fn start_episode(&mut self) {}

    fn explore(&mut self, obs: &[f32], _actor: usize, _episode: usize, rng: &mut Rng) -> Vec<f32> {
        self.exploration.explore(&self.act(obs), &self.bounds, self.clip_exploration, rng)
    }

    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update) {
        let n = batch.len();
        noise::standard_normal(n * self.bounds.low.len(), rng, &mut self.work.xi);
        self.target(batch);

        // Every critic: L = Σ_i 1/N Σ w (y − Q_i(s, a))², the gradient written out (Critic::backward).
        let w = &mut self.work;
        self.nets.critic.fit(batch, &w.y, 1.0, &mut w.critic, &mut w.error, self.nets.state_grad.as_mut());
        self.updates += 1;

        let mut actor_loss = None;
        if self.updates % self.policy_delay == 0 {
            // −1/N Σ Q1(s, π(s)), the chain rule written out (losses::deterministic_policy_step).
            actor_loss = Some(self.nets.deterministic_policy_step(&batch.obs, n, &mut w.policy));
            self.nets.soft_update(self.tau);
        }

        out.metrics.clear();
        out.metrics.extend([Some(w.error.loss), actor_loss]);
        w.error.mean_abs_over_members(n, &mut out.td_errors);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::testing::{critic_layers, fixed_batch, forward, layers, row, Layers};
    use crate::rng;

    fn agent(spec: &RunSpec) -> Td3 {
        Td3::new(spec, 3, ActionBounds { low: vec![-2.0], high: vec![2.0] }, &mut rng::seeded(1))
    }

    #[test]
    fn smoothing_noise_is_clipped_in_units_of_the_action_scale() {
        let agent = agent(&RunSpec { hidden: vec![4], ..RunSpec::default() });
        // σ̃ = 0.2, c = 0.5, scale 2: ξ = 1 → 0.2·2 = 0.4; ξ = 10 → clip(2, −0.5, 0.5)·2 = 1; ξ = −4 → −0.8·… → −1.
        let noise: Vec<f32> = [1.0f32, 10.0, -4.0, 0.0].iter().map(|&xi| agent.smoothing.noise(xi, 2.0)).collect();
        let expected = [0.4, 1.0, -1.0, 0.0];
        for (n, e) in noise.iter().zip(expected) {
            assert!((n - e).abs() < 1e-6, "{noise:?}");
        }
    }

    #[test]
    fn target_uses_smoothed_clipped_actions_and_the_smaller_critic() {
        // γ = 0.95, no common default (0.9, 0.99): a discount hard-coded in the target shows.
        let spec = RunSpec { hidden: vec![5, 4], discount: 0.95, ..RunSpec::default() };
        let mut agent = agent(&spec);
        let batch = fixed_batch();
        let xi = [0.3f32, -7.0, 2.5];
        agent.work.xi = xi.to_vec();
        agent.target(&batch);
        let y = agent.work.y.clone();
        let actor_t = layers(agent.nets.actor.target());
        let critic_t = agent.nets.critic.target();
        let (q1_t, q2_t) = (critic_layers(critic_t, 0), critic_layers(critic_t, 1));
        let q = |net: &Layers, s: &[f64], a: f64| forward(net, &[s[0], s[1], s[2], a])[0];
        for i in 0..3 {
            let s2 = row(&batch.next_obs, 3, i);
            let eps = (0.2 * f64::from(xi[i])).clamp(-0.5, 0.5) * 2.0;
            let a2 = (2.0 * forward(&actor_t, &s2)[0].tanh() + eps).clamp(-2.0, 2.0);
            let expected = f64::from(batch.rewards[i])
                + 0.95 * (1.0 - f64::from(batch.dones[i])) * q(&q1_t, &s2, a2).min(q(&q2_t, &s2, a2));
            assert!((f64::from(y[i]) - expected).abs() < 1e-5, "y[{i}] = {} vs {expected}", y[i]);
        }
    }

    #[test]
    fn actor_and_targets_move_every_policy_delay_updates() {
        let spec = RunSpec { hidden: vec![8], actor_lr: 1e-2, critic_lr: 1e-2, policy_delay: 2, ..RunSpec::default() };
        let mut agent = agent(&spec);
        let batch = fixed_batch();
        let mut update = Update::default();
        let mut rng = rng::seeded(0);
        let mut actor_before = layers(&agent.nets.actor.online);
        let mut target_before = critic_layers(agent.nets.critic.target(), 0);
        for k in 1..=6 {
            agent.update(&batch, &mut rng, &mut update);
            let (actor, target) = (layers(&agent.nets.actor.online), critic_layers(agent.nets.critic.target(), 0));
            let delayed = k % 2 == 0;
            assert_eq!(update.metrics[1].is_some(), delayed, "actor loss reported on update {k}");
            assert_eq!(actor != actor_before, delayed, "actor moved on update {k}");
            assert_eq!(target != target_before, delayed, "targets moved on update {k}");
            (actor_before, target_before) = (actor, target);
        }
    }
}
