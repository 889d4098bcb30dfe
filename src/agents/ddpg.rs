//! DDPG — Lillicrap et al. 2016, "Continuous control with deep reinforcement
//! learning", Algorithm 1.
//!
//! Actor μ(s|θ^μ) and critic Q(s, a|θ^Q), with target copies μ' and Q'.
//! Per update, on a minibatch of N transitions (s_i, a_i, r_i, s'_i, d_i):
//!
//!   y_i = r_i + γ (1 − d_i) Q'(s'_i, μ'(s'_i))                 (target)
//!   L   = 1/N Σ w_i (y_i − Q(s_i, a_i))²                       (critic loss;
//!         w_i = importance weights, 1 for uniform replay)
//!   ∇_θ^μ J ≈ 1/N Σ ∇_a Q(s_i, a)|_{a=μ(s_i)} ∇_θ^μ μ(s_i)      (actor: minimise −Q(s, μ(s)))
//!   θ' ← τθ + (1 − τ)θ'                                         (soft_update, both nets)
//!
//! Exploration acts with clip(μ(s) + ε·OU, action bounds) (unclipped with
//! `clip_exploration: false`, as the study's code).
//!
//! Both gradients are taken by the chain rule written out
//! ([`QNetwork::backward`], [`nets::deterministic_policy_step`]) on plain
//! buffers; unit tests compare them with autograd.

use super::adam::Adam;
use super::nets::{self, Mlp, QNetwork, SoftUpdate};
use super::noise::{self, OrnsteinUhlenbeck};
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::{EpsilonSpec, RunSpec};
use tch::nn::VarStore;

/// Bound of the uniform init of the last layer of actor and critic (paper, §7).
pub const FINAL_LAYER_INIT: f64 = 3e-3;

/// A DDPG agent: networks, optimisers, exploration noise.
pub struct Ddpg {
    actor: Mlp,
    actor_target: Mlp,
    critic: QNetwork,
    critic_target: QNetwork,
    actor_opt: Adam,
    critic_opt: Adam,
    actor_soft: SoftUpdate,
    critic_soft: SoftUpdate,
    // The stores own the variables; kept alive with the agent.
    stores: [VarStore; 4],
    bounds: ActionBounds,
    action_scale: Vec<f32>,
    action_bias: Vec<f32>,
    obs_dim: usize,
    discount: f64,
    tau: f64,
    epsilon: EpsilonSpec,
    clip_exploration: bool,
    noise: OrnsteinUhlenbeck,
}

impl Ddpg {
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
        let critic = QNetwork::new(&critic_vs.root(), obs_dim, act_dim, &spec.hidden, FINAL_LAYER_INIT, init_rng);
        // Targets start as exact copies (θ' ← θ) and are never trained directly.
        let actor_target = actor.copy_to(&actor_target_vs.root());
        let critic_target = critic.copy_to(&critic_target_vs.root());
        actor_target_vs.freeze();
        critic_target_vs.freeze();
        let actor_opt = Adam::over(actor.parameters(), spec.actor_lr, spec.weight_decay);
        let critic_opt = Adam::over(critic.parameters(), spec.critic_lr, spec.weight_decay);
        Ok(Ddpg {
            actor_soft: SoftUpdate::new(&actor_target_vs, &actor_vs),
            critic_soft: SoftUpdate::new(&critic_target_vs, &critic_vs),
            actor,
            actor_target,
            critic,
            critic_target,
            actor_opt,
            critic_opt,
            stores: [actor_vs, critic_vs, actor_target_vs, critic_target_vs],
            action_scale: bounds.scale(),
            action_bias: bounds.bias(),
            bounds,
            obs_dim,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            epsilon: spec.epsilon.clone(),
            clip_exploration: spec.clip_exploration,
            noise: OrnsteinUhlenbeck::new(&spec.ou, act_dim),
        })
    }

    /// μ(s) for `rows` observations: tanh output scaled to the action bounds.
    fn policy(&self, net: &Mlp, s: &[f32], rows: usize) -> Vec<f32> {
        nets::squash(&net.forward(s, rows), &self.action_scale, &self.action_bias)
    }
}

/// Networks and targets, both optimisers, the noise process.
impl Persist for Ddpg {
    fn save(&self, w: &mut StateWriter) {
        super::save_learned(&self.stores, &[&self.actor_opt, &self.critic_opt], w);
        self.noise.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        super::restore_learned(&self.stores, &mut [&mut self.actor_opt, &mut self.critic_opt], r)?;
        self.noise.restore(r)
    }
}

impl Agent for Ddpg {
    fn metric_names(&self) -> &'static [&'static str] {
        &["critic_loss", "actor_loss"]
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        let rows = obs.len() / self.obs_dim;
        self.policy(&self.actor, obs, rows)
    }

    fn start_episode(&mut self) {
        self.noise.reset();
    }

    fn explore(&mut self, obs: &[f32], episode: usize, rng: &mut Rng) -> Vec<f32> {
        let mean = self.act(obs);
        let eps = noise::epsilon(&self.epsilon, episode);
        let ou = self.noise.sample(rng);
        noise::explore(&mean, eps, ou, &self.bounds.low, &self.bounds.high, self.clip_exploration)
    }

    fn update(&mut self, batch: &Batch, _rng: &mut Rng, out: &mut Update) {
        let (s, a, s2, n) = (&batch.obs, &batch.actions, &batch.next_obs, batch.len());

        // y = r + γ(1 − d) Q'(s', μ'(s'))
        let next_q = self.critic_target.q(s2, &self.policy(&self.actor_target, s2, n), n);
        let y = nets::bellman_target(batch, &next_q, self.discount);

        // Critic: minimise 1/N Σ w (y − Q(s, a))² (its gradient written out: QNetwork::backward).
        let q = self.critic.trace(s, a, n);
        let critic = nets::CriticError::new(&q.output, &y, &batch.weights, 1.0);
        self.critic_opt.step_with(&self.critic.backward(&q, &critic.grad));

        // Actor: minimise −1/N Σ Q(s, μ(s)) (the chain rule written out: nets::deterministic_policy_step).
        let (actor_loss, actor_grads) =
            nets::deterministic_policy_step(&self.actor, s, n, &self.action_scale, &self.action_bias, |mu, g| {
                self.critic.q_and_action_grad(s, mu, n, g)
            });
        self.actor_opt.step_with(&actor_grads);

        // soft_update: θ' ← τθ + (1 − τ)θ'
        self.actor_soft.apply(self.tau);
        self.critic_soft.apply(self.tau);

        out.metrics = vec![Some(critic.loss), Some(actor_loss)];
        out.td_errors = critic.td;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::testing::{fixed_batch, forward, layers, row, Layers};
    use crate::rng;

    fn small_agent(spec: &RunSpec, seed: u64) -> Ddpg {
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        Ddpg::new(spec, 3, bounds, &mut rng::seeded(seed)).unwrap()
    }

    #[test]
    fn losses_and_td_errors_match_the_equations() {
        // lr 0: the update computes everything but moves nothing, so the
        // networks read afterwards are the ones the losses were computed with.
        // γ = 0.95, no common default (0.9, 0.99): a discount hard-coded in the target shows.
        let spec = RunSpec { hidden: vec![5, 4], actor_lr: 0.0, critic_lr: 0.0, discount: 0.95, ..RunSpec::default() };
        let mut agent = small_agent(&spec, 1);
        let batch = fixed_batch();
        let mut update = Update::default();
        agent.update(&batch, &mut rng::seeded(0), &mut update);

        let (actor, critic) = (layers(&agent.actor), layers(&agent.critic.0));
        let (actor_t, critic_t) = (layers(&agent.actor_target), layers(&agent.critic_target.0));
        let mu = |net: &Layers, s: &[f64]| 2.0 * forward(net, s)[0].tanh();
        let q = |net: &Layers, s: &[f64], a: f64| forward(net, &[s[0], s[1], s[2], a])[0];
        let (mut critic_loss, mut actor_loss) = (0.0, 0.0);
        for i in 0..3 {
            let (s, s2) = (row(&batch.obs, 3, i), row(&batch.next_obs, 3, i));
            let y = f64::from(batch.rewards[i])
                + 0.95 * (1.0 - f64::from(batch.dones[i])) * q(&critic_t, &s2, mu(&actor_t, &s2));
            let delta = q(&critic, &s, f64::from(batch.actions[i])) - y;
            assert!(
                (f64::from(update.td_errors[i]) - delta).abs() < 1e-5,
                "δ[{i}]: {} vs {delta}",
                update.td_errors[i]
            );
            critic_loss += f64::from(batch.weights[i]) * delta * delta / 3.0;
            actor_loss -= q(&critic, &s, mu(&actor, &s)) / 3.0;
        }
        let (got_critic, got_actor) = (update.metrics[0].unwrap(), update.metrics[1].unwrap());
        assert!((got_critic - critic_loss).abs() < 1e-5, "critic loss {got_critic} vs {critic_loss}");
        assert!((got_actor - actor_loss).abs() < 1e-5, "actor loss {got_actor} vs {actor_loss}");
    }

    #[test]
    fn updates_fit_the_critic_to_its_target() {
        let spec = RunSpec { hidden: vec![16, 16], critic_lr: 1e-2, actor_lr: 0.0, ..RunSpec::default() };
        let mut agent = small_agent(&spec, 2);
        let batch = fixed_batch();
        let mut update = Update::default();
        agent.update(&batch, &mut rng::seeded(0), &mut update);
        let first = update.metrics[0].unwrap();
        for _ in 0..200 {
            agent.update(&batch, &mut rng::seeded(0), &mut update);
        }
        let last = update.metrics[0].unwrap();
        assert!(last < first * 0.05, "critic loss {first} → {last}");
    }

    #[test]
    fn every_episode_starts_its_exploration_noise_afresh() {
        // After 50 noisy steps and `start_episode`, exploring draws what a fresh
        // agent's first step draws: the OU state does not leak into the next episode.
        let spec = RunSpec { hidden: vec![8], ..RunSpec::default() };
        let (mut used, mut fresh) = (small_agent(&spec, 3), small_agent(&spec, 3));
        let obs = [0.1f32, -0.2, 0.3];
        let mut rng = rng::seeded(1);
        used.start_episode();
        for _ in 0..50 {
            used.explore(&obs, 11, &mut rng);
        }
        used.start_episode();
        fresh.start_episode();
        assert_eq!(used.explore(&obs, 11, &mut rng::seeded(9)), fresh.explore(&obs, 11, &mut rng::seeded(9)));
    }

    #[test]
    fn init_comes_from_the_run_generator_only() {
        let spec = RunSpec { hidden: vec![8], ..RunSpec::default() };
        tch::manual_seed(1);
        let a = small_agent(&spec, 5);
        tch::manual_seed(2); // libtorch's global generator must not matter
        let b = small_agent(&spec, 5);
        let c = small_agent(&spec, 6);
        assert_eq!(layers(&a.actor), layers(&b.actor));
        assert_eq!(layers(&a.critic.0), layers(&b.critic.0));
        assert_ne!(layers(&a.actor), layers(&c.actor));
        // Targets start equal to the online networks.
        assert_eq!(layers(&a.actor), layers(&a.actor_target));
        assert_eq!(layers(&a.critic.0), layers(&a.critic_target.0));
        // Last layer within ±3e-3 (DDPG's init), hidden within ±1/√fan_in.
        let actor = layers(&a.actor);
        assert!(actor[1].0.iter().flatten().all(|w| w.abs() <= 3e-3));
        assert!(actor[0].0.iter().flatten().all(|w| w.abs() <= 1.0 / 3f64.sqrt()));
    }
}
