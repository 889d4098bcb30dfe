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
//! The gradients are taken by the chain rule written out ([`TwinQ::backward`],
//! [`nets::deterministic_policy_step`]) on plain buffers; unit tests compare
//! them with autograd.

use super::adam::Adam;
use super::ddpg::FINAL_LAYER_INIT;
use super::nets::{self, Mlp, SoftUpdate, TwinQ};
use super::noise::Gaussian;
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::RunSpec;
use tch::nn::VarStore;

/// A TD3 agent.
pub struct Td3 {
    actor: Mlp,
    actor_target: Mlp,
    critic: TwinQ,
    critic_target: TwinQ,
    actor_opt: Adam,
    critic_opt: Adam,
    actor_soft: SoftUpdate,
    critic_soft: SoftUpdate,
    stores: [VarStore; 4],
    bounds: ActionBounds,
    action_scale: Vec<f32>,
    action_bias: Vec<f32>,
    obs_dim: usize,
    discount: f64,
    tau: f64,
    policy_delay: usize,
    target_noise: f64,
    target_noise_clip: f64,
    exploration: Gaussian,
    clip_exploration: bool,
    /// Critic updates so far (the actor moves every `policy_delay`-th).
    updates: usize,
}

impl Td3 {
    /// Builds the networks (drawn from `init_rng`) and optimisers of `spec`.
    pub fn new(
        spec: &RunSpec,
        obs_dim: usize,
        bounds: ActionBounds,
        init_rng: &mut Rng,
    ) -> Result<Self, tch::TchError> {
        let act_dim = bounds.low.len();
        let (actor_vs, critic_vs) = (nets::var_store(), nets::var_store());
        let (mut actor_target_vs, mut critic_target_vs) = (nets::var_store(), nets::var_store());
        let actor = Mlp::new(&actor_vs.root(), obs_dim, &spec.hidden, act_dim, FINAL_LAYER_INIT, init_rng);
        let critic = TwinQ::new(&critic_vs.root(), obs_dim, act_dim, &spec.hidden, FINAL_LAYER_INIT, init_rng);
        let actor_target = actor.copy_to(&actor_target_vs.root());
        let critic_target = critic.copy_to(&critic_target_vs.root());
        actor_target_vs.freeze();
        critic_target_vs.freeze();
        Ok(Td3 {
            actor_opt: Adam::over(actor.parameters(), spec.actor_lr, spec.weight_decay),
            critic_opt: Adam::over(critic.parameters(), spec.critic_lr, spec.weight_decay),
            actor_soft: SoftUpdate::new(&actor_target_vs, &actor_vs),
            critic_soft: SoftUpdate::new(&critic_target_vs, &critic_vs),
            actor,
            actor_target,
            critic,
            critic_target,
            stores: [actor_vs, critic_vs, actor_target_vs, critic_target_vs],
            action_scale: bounds.scale(),
            action_bias: bounds.bias(),
            bounds,
            obs_dim,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            policy_delay: spec.policy_delay,
            target_noise: spec.target_noise,
            target_noise_clip: spec.target_noise_clip,
            exploration: Gaussian::new(spec.exploration_noise),
            clip_exploration: spec.clip_exploration,
            updates: 0,
        })
    }

    /// π(s) for `rows` observations: tanh output scaled to the action bounds.
    fn policy(&self, net: &Mlp, s: &[f32], rows: usize) -> Vec<f32> {
        nets::squash(&net.forward(s, rows), &self.action_scale, &self.action_bias)
    }

    /// ε = clip(σ̃·ξ, −c, c)·scale per component, for standard normal ξ
    /// (row-major, act_dim columns): the target smoothing noise, in f32.
    fn smoothing_noise(&self, xi: &[f32]) -> Vec<f32> {
        let (sigma, c, k) = (self.target_noise as f32, self.target_noise_clip as f32, self.action_scale.len());
        xi.iter().enumerate().map(|(i, x)| (x * sigma).clamp(-c, c) * self.action_scale[i % k]).collect()
    }

    /// y = r + γ(1 − d) min_i Q'_i(s', clip(π'(s') + ε, bounds)), with ξ for ε given.
    fn target(&self, batch: &Batch, s2: &[f32], xi: &[f32]) -> Vec<f32> {
        let n = batch.len();
        let (low, high, k) = (&self.bounds.low, &self.bounds.high, self.bounds.low.len());
        let a2: Vec<f32> = (self.policy(&self.actor_target, s2, n).iter().zip(self.smoothing_noise(xi)))
            .enumerate()
            .map(|(i, (pi, eps))| (pi + eps).max(low[i % k]).min(high[i % k]))
            .collect();
        nets::bellman_target(batch, &self.critic_target.min_q(s2, &a2, n), self.discount)
    }
}

/// Networks and targets, both optimisers, the update count (the policy delay's phase).
impl Persist for Td3 {
    fn save(&self, w: &mut StateWriter) {
        super::save_learned(&self.stores, &[&self.actor_opt, &self.critic_opt], w);
        w.section("td3");
        w.u64(self.updates as u64);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        super::restore_learned(&self.stores, &mut [&mut self.actor_opt, &mut self.critic_opt], r)?;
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
        let rows = obs.len() / self.obs_dim;
        self.policy(&self.actor, obs, rows)
    }

    fn start_episode(&mut self) {}

    fn explore(&mut self, obs: &[f32], _episode: usize, rng: &mut Rng) -> Vec<f32> {
        let mean = self.act(obs);
        let mut noise = vec![0.0; mean.len()];
        self.exploration.sample(rng, &mut noise);
        let scale: Vec<f64> =
            self.bounds.low.iter().zip(&self.bounds.high).map(|(l, h)| f64::from(h - l) / 2.0).collect();
        let noise: Vec<f64> = noise.iter().zip(&scale).map(|(n, s)| n * s).collect();
        super::noise::explore(&mean, 1.0, &noise, &self.bounds.low, &self.bounds.high, self.clip_exploration)
    }

    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update) {
        let (s, a, s2, n) = (&batch.obs, &batch.actions, &batch.next_obs, batch.len());
        let xi = nets::standard_normal_values(n * self.bounds.low.len(), rng);

        let y = self.target(batch, s2, &xi);
        // δ holds both critics' n; Σ_i mean_batch is twice the mean over it.
        // The gradient is written out (TwinQ::backward).
        let q = self.critic.trace(s, a, n);
        let critic = nets::CriticError::new(&q.output, &y, &batch.weights, 2.0);
        self.critic_opt.step_with(&self.critic.backward(&q, &critic.grad));
        self.updates += 1;

        let mut actor_loss = None;
        if self.updates % self.policy_delay == 0 {
            // −1/N Σ Q1(s, π(s)), the chain rule written out (nets::deterministic_policy_step).
            let (loss, grads) =
                nets::deterministic_policy_step(&self.actor, s, n, &self.action_scale, &self.action_bias, |pi, g| {
                    self.critic.q1_and_action_grad(s, pi, n, g)
                });
            self.actor_opt.step_with(&grads);
            self.actor_soft.apply(self.tau);
            self.critic_soft.apply(self.tau);
            actor_loss = Some(loss);
        }

        out.td_errors = critic.mean_abs_over_twins();
        out.metrics = vec![Some(critic.loss), actor_loss];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::testing::{fixed_batch, forward, layers, row, twin_layers, Layers};
    use crate::rng;

    fn agent(spec: &RunSpec) -> Td3 {
        Td3::new(spec, 3, ActionBounds { low: vec![-2.0], high: vec![2.0] }, &mut rng::seeded(1)).unwrap()
    }

    #[test]
    fn smoothing_noise_is_clipped_in_units_of_the_action_scale() {
        let agent = agent(&RunSpec { hidden: vec![4], ..RunSpec::default() });
        // σ̃ = 0.2, c = 0.5, scale 2: ξ = 1 → 0.2·2 = 0.4; ξ = 10 → clip(2, −0.5, 0.5)·2 = 1; ξ = −4 → −0.8·… → −1.
        let noise = agent.smoothing_noise(&[1.0f32, 10.0, -4.0, 0.0]);
        let expected = [0.4, 1.0, -1.0, 0.0];
        for (n, e) in noise.iter().zip(expected) {
            assert!((n - e).abs() < 1e-6, "{noise:?}");
        }
    }

    #[test]
    fn target_uses_smoothed_clipped_actions_and_the_smaller_critic() {
        // γ = 0.95, no common default (0.9, 0.99): a discount hard-coded in the target shows.
        let spec = RunSpec { hidden: vec![5, 4], discount: 0.95, ..RunSpec::default() };
        let agent = agent(&spec);
        let batch = fixed_batch();
        let xi = [0.3f32, -7.0, 2.5];
        let y = agent.target(&batch, &batch.next_obs, &xi);
        let actor_t = layers(&agent.actor_target);
        let (q1_t, q2_t) = (twin_layers(&agent.critic_target, 0), twin_layers(&agent.critic_target, 1));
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
        let mut actor_before = layers(&agent.actor);
        let mut target_before = twin_layers(&agent.critic_target, 0);
        for k in 1..=6 {
            agent.update(&batch, &mut rng, &mut update);
            let (actor, target) = (layers(&agent.actor), twin_layers(&agent.critic_target, 0));
            let delayed = k % 2 == 0;
            assert_eq!(update.metrics[1].is_some(), delayed, "actor loss reported on update {k}");
            assert_eq!(actor != actor_before, delayed, "actor moved on update {k}");
            assert_eq!(target != target_before, delayed, "targets moved on update {k}");
            (actor_before, target_before) = (actor, target);
        }
    }
}
