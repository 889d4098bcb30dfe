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
//! Both gradients are taken by the chain rule written out ([`Critic::backward`],
//! [`losses::deterministic_policy_step`]) on the networks' own buffers; the
//! `nn` tests compare them with autograd.
//!
//! [`Critic::backward`]: super::nn::Critic::backward

use super::actor_critic::{ActorCritic, Shape};
use super::nn::losses::{self, CriticError, PolicyWork};
use super::nn::Pass;
use super::noise::Exploration;
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::RunSpec;

/// A DDPG agent: networks, optimisers, exploration noise.
pub struct Ddpg {
    pub(super) nets: ActorCritic,
    bounds: ActionBounds,
    discount: f64,
    tau: f64,
    clip_exploration: bool,
    noise: Exploration,
    work: Work,
}

/// The buffers of an update, reused from update to update.
#[derive(Default)]
struct Work {
    target: Pass,
    critic: Pass,
    next_actions: Vec<f32>,
    next_q: Vec<f32>,
    y: Vec<f32>,
    error: CriticError,
    policy: PolicyWork,
}

impl Ddpg {
    /// Builds the networks (drawn from `init_rng`) and optimisers of `spec`.
    pub fn new(spec: &RunSpec, obs_dim: usize, bounds: ActionBounds, init_rng: &mut Rng) -> Self {
        Ddpg {
            nets: ActorCritic::new(spec, obs_dim, &bounds, Shape::deterministic(spec), init_rng),
            noise: Exploration::study(&spec.ou, &spec.epsilon, bounds.low.len(), 1),
            bounds,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            clip_exploration: spec.clip_exploration,
            work: Work::default(),
        }
    }
}

/// Networks and targets, both optimisers, the noise process.
impl Persist for Ddpg {
    fn save(&self, w: &mut StateWriter) {
        self.nets.save(w);
        self.noise.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.nets.restore(r)?;
        self.noise.restore(r)
    }
}

impl Agent for Ddpg {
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
        self.noise.reset();
    }

    fn explore(&mut self, obs: &[f32], actor: usize, episode: usize, rng: &mut Rng) -> Vec<f32> {
        self.noise.explore(&self.act(obs), actor, episode, &self.bounds, self.clip_exploration, rng)
    }

    fn update(&mut self, batch: &Batch, _rng: &mut Rng, out: &mut Update) {
        let (s, s2, n) = (&batch.obs, &batch.next_obs, batch.len());
        let w = &mut self.work;

        // y = r + γ(1 − d) Q'(s', μ'(s'))   (the minimum over Q' with more than one critic)
        self.nets.target_actions(s2, n, &mut w.target, &mut w.next_actions);
        self.nets.critic.target().min_q(batch.critic_next_obs(), &w.next_actions, n, &mut w.target, &mut w.next_q);
        losses::bellman_target(batch, &w.next_q, self.discount, &mut w.y);

        // Critic: minimise 1/N Σ w (y − Q(s, a))² (its gradient written out: Critic::backward).
        self.nets.critic.fit(batch, &w.y, 1.0, &mut w.critic, &mut w.error, self.nets.state_grad.as_mut());

        // Actor: minimise −1/N Σ Q(s, μ(s)) (the chain rule written out: losses::deterministic_policy_step).
        let actor_loss = self.nets.deterministic_policy_step(s, n, &mut w.policy);

        // soft_update: θ' ← τθ + (1 − τ)θ'
        self.nets.soft_update(self.tau);

        out.metrics.clear();
        out.metrics.extend([Some(w.error.loss), Some(actor_loss)]);
        w.error.mean_abs_over_members(n, &mut out.td_errors);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::testing::{critic_layers, fixed_batch, forward, layers, row, Layers};
    use crate::rng;

    fn small_agent(spec: &RunSpec, seed: u64) -> Ddpg {
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        Ddpg::new(spec, 3, bounds, &mut rng::seeded(seed))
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

        let (actor, critic) = (layers(&agent.nets.actor.online), critic_layers(&agent.nets.critic.online, 0));
        let (actor_t, critic_t) = (layers(agent.nets.actor.target()), critic_layers(agent.nets.critic.target(), 0));
        let mu = |net: &Layers, s: &[f64]| 2.0 * forward(net, s)[0].tanh();
        let q = |net: &Layers, s: &[f64], a: f64| forward(net, &[s[0], s[1], s[2], a])[0];
        let (mut critic_loss, mut actor_loss) = (0.0, 0.0);
        for i in 0..3 {
            let (s, s2) = (row(&batch.obs, 3, i), row(&batch.next_obs, 3, i));
            let y = f64::from(batch.rewards[i])
                + 0.95 * (1.0 - f64::from(batch.dones[i])) * q(&critic_t, &s2, mu(&actor_t, &s2));
            let delta = q(&critic, &s, f64::from(batch.actions[i])) - y;
            assert!(
                (f64::from(update.td_errors[i]) - delta.abs()).abs() < 1e-5,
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
            used.explore(&obs, 0, 11, &mut rng);
        }
        used.start_episode();
        fresh.start_episode();
        assert_eq!(used.explore(&obs, 0, 11, &mut rng::seeded(9)), fresh.explore(&obs, 0, 11, &mut rng::seeded(9)));
    }

    #[test]
    fn init_comes_from_the_run_generator_only() {
        let spec = RunSpec { hidden: vec![8], ..RunSpec::default() };
        tch::manual_seed(1);
        let a = small_agent(&spec, 5);
        tch::manual_seed(2); // libtorch's global generator must not matter
        let b = small_agent(&spec, 5);
        let c = small_agent(&spec, 6);
        let (actor, critic) =
            (|x: &Ddpg| layers(&x.nets.actor.online), |x: &Ddpg| critic_layers(&x.nets.critic.online, 0));
        assert_eq!(actor(&a), actor(&b));
        assert_eq!(critic(&a), critic(&b));
        assert_ne!(actor(&a), actor(&c));
        // Targets start equal to the online networks.
        assert_eq!(actor(&a), layers(a.nets.actor.target()));
        assert_eq!(critic(&a), critic_layers(a.nets.critic.target(), 0));
        // Last layer within ±3e-3 (DDPG's init), hidden within ±1/√fan_in.
        let actor = actor(&a);
        assert!(actor[1].0.iter().flatten().all(|w| w.abs() <= 3e-3));
        assert!(actor[0].0.iter().flatten().all(|w| w.abs() <= 1.0 / 3f64.sqrt()));
    }
}
