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
//! Exploration acts with clip(μ(s) + ε·OU, action bounds).

use super::nets::{self, Mlp, SoftUpdate};
use super::noise::{self, OrnsteinUhlenbeck};
use super::{ActionBounds, Agent, Update};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::RunSpec;
use tch::nn::{self, OptimizerConfig, VarStore};
use tch::Tensor;

/// Bound of the uniform init of the last layer of actor and critic (paper, §7).
const FINAL_LAYER_INIT: f64 = 3e-3;

/// A DDPG agent: networks, optimisers, exploration noise.
pub struct Ddpg {
    actor: Mlp,
    actor_target: Mlp,
    critic: Mlp,
    critic_target: Mlp,
    actor_opt: nn::Optimizer,
    critic_opt: nn::Optimizer,
    actor_soft: SoftUpdate,
    critic_soft: SoftUpdate,
    // The stores own the variables; kept alive with the agent.
    _stores: [VarStore; 4],
    bounds: ActionBounds,
    action_scale: Tensor,
    action_bias: Tensor,
    obs_dim: usize,
    discount: f64,
    tau: f64,
    epsilon: crate::spec::EpsilonSpec,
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
        let actor_vs = nets::var_store();
        let critic_vs = nets::var_store();
        let mut actor_target_vs = nets::var_store();
        let mut critic_target_vs = nets::var_store();
        let actor = Mlp::new(
            &actor_vs.root(),
            obs_dim,
            &spec.hidden,
            act_dim,
            FINAL_LAYER_INIT,
            init_rng,
        );
        let critic = Mlp::new(
            &critic_vs.root(),
            obs_dim + act_dim,
            &spec.hidden,
            1,
            FINAL_LAYER_INIT,
            init_rng,
        );
        // Targets start as exact copies (θ' ← θ) and are never trained directly.
        let actor_target = actor.copy_to(&actor_target_vs.root());
        let critic_target = critic.copy_to(&critic_target_vs.root());
        actor_target_vs.freeze();
        critic_target_vs.freeze();
        let adam = |wd: f64| nn::Adam {
            wd,
            ..Default::default()
        };
        let actor_opt = adam(spec.weight_decay).build(&actor_vs, spec.actor_lr)?;
        let critic_opt = adam(spec.weight_decay).build(&critic_vs, spec.critic_lr)?;
        let actor_soft = SoftUpdate::new(&actor_target_vs, &actor_vs);
        let critic_soft = SoftUpdate::new(&critic_target_vs, &critic_vs);
        Ok(Ddpg {
            actor,
            actor_target,
            critic,
            critic_target,
            actor_opt,
            critic_opt,
            actor_soft,
            critic_soft,
            _stores: [actor_vs, critic_vs, actor_target_vs, critic_target_vs],
            action_scale: bounds.scale(),
            action_bias: bounds.bias(),
            bounds,
            obs_dim,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            epsilon: spec.epsilon.clone(),
            noise: OrnsteinUhlenbeck::new(&spec.ou, act_dim),
        })
    }

    /// μ(s): tanh output scaled to the action bounds.
    fn policy(&self, net: &Mlp, s: &Tensor) -> Tensor {
        net.forward(s).tanh() * &self.action_scale + &self.action_bias
    }

    /// Q(s, a).
    fn q(net: &Mlp, s: &Tensor, a: &Tensor) -> Tensor {
        net.forward(&Tensor::cat(&[s, a], 1))
    }
}

impl Agent for Ddpg {
    fn metric_names(&self) -> &'static [&'static str] {
        &["critic_loss", "actor_loss"]
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        let rows = obs.len() / self.obs_dim;
        tch::no_grad(|| nets::to_vec(&self.policy(&self.actor, &nets::matrix(obs, rows))))
    }

    fn start_episode(&mut self) {
        self.noise.reset();
    }

    fn explore(&mut self, obs: &[f32], episode: usize, rng: &mut Rng) -> Vec<f32> {
        let mean = self.act(obs);
        let eps = noise::epsilon(&self.epsilon, episode);
        let ou = self.noise.sample(rng);
        noise::explore(&mean, eps, ou, &self.bounds.low, &self.bounds.high)
    }

    fn update(&mut self, batch: &Batch, _rng: &mut Rng, out: &mut Update) {
        let n = batch.len();
        let s = nets::matrix(&batch.obs, n);
        let a = nets::matrix(&batch.actions, n);
        let r = nets::matrix(&batch.rewards, n);
        let s2 = nets::matrix(&batch.next_obs, n);
        let d = nets::matrix(&batch.dones, n);
        let w = nets::matrix(&batch.weights, n);

        // y = r + γ(1 − d) Q'(s', μ'(s'))
        let y = tch::no_grad(|| {
            let a2 = self.policy(&self.actor_target, &s2);
            &r + (1.0 - &d) * Self::q(&self.critic_target, &s2, &a2) * self.discount
        });

        // Critic: minimise 1/N Σ w (y − Q(s, a))².
        let td = Self::q(&self.critic, &s, &a) - &y;
        let critic_loss = (&w * td.square()).mean(None);
        self.critic_opt.backward_step(&critic_loss);

        // Actor: minimise −1/N Σ Q(s, μ(s)).
        let actor_loss = -Self::q(&self.critic, &s, &self.policy(&self.actor, &s)).mean(None);
        self.actor_opt.backward_step(&actor_loss);

        self.actor_soft.apply(self.tau);
        self.critic_soft.apply(self.tau);

        out.td_errors = nets::to_vec(&td.detach());
        out.metrics.clear();
        out.metrics.push(critic_loss.double_value(&[]));
        out.metrics.push(actor_loss.double_value(&[]));
    }
}
