//! What DDPG, TD3, SAC and D4PG share: an actor and a critic ensemble, each
//! trained by its own Adam with a gradient buffer laid out as its parameters,
//! Polyak-averaged target copies, and the squashing of the actor's output
//! into the action bounds.

use super::nn::categorical::Support;
use super::nn::losses::{self, ActionScale, CriticError, PolicyObjective, PolicyWork};
use super::nn::{soft_update, Activation, Adam, Buffer, Critic, Mlp, MlpShape, Pass};
use super::ActionBounds;
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::RunSpec;

/// A network with parameters in one buffer (the unit Adam and Polyak work on).
pub trait Network: Clone {
    /// Every parameter.
    fn params(&self) -> &[f32];
    /// Every parameter, to write.
    fn params_mut(&mut self) -> &mut [f32];
}

impl Network for Mlp {
    fn params(&self) -> &[f32] {
        Mlp::params(self)
    }
    fn params_mut(&mut self) -> &mut [f32] {
        Mlp::params_mut(self)
    }
}

impl Network for Critic {
    fn params(&self) -> &[f32] {
        self.net().params()
    }
    fn params_mut(&mut self) -> &mut [f32] {
        self.net_mut().params_mut()
    }
}

/// A network trained by Adam, the buffer its gradient is written into, and
/// (when it has one) its target copy θ', which starts equal (θ' ← θ) and
/// moves only by [`soft_update`](Self::soft_update).
#[derive(Debug)]
pub struct Trained<N> {
    /// θ.
    pub online: N,
    /// θ', if the algorithm keeps one.
    target: Option<N>,
    /// ∂J/∂θ of the current update, laid out as θ.
    pub grad: Buffer,
    adam: Adam,
}

impl<N: Network> Trained<N> {
    /// `online` with Adam at learning rate `lr` and L2 penalty `weight_decay`,
    /// and a target copy when `with_target`.
    pub fn new(online: N, with_target: bool, lr: f64, weight_decay: f64) -> Self {
        let len = online.params().len();
        let target = with_target.then(|| online.clone());
        Trained { online, target, grad: Buffer::zeros(len), adam: Adam::new(len, lr, weight_decay) }
    }

    /// θ'.
    pub fn target(&self) -> &N {
        self.target.as_ref().expect("a network with a target")
    }

    /// Adam's learning rate from now on.
    pub fn set_lr(&mut self, lr: f64) {
        self.adam.set_lr(lr);
    }

    /// One Adam step of θ with [`grad`](Self::grad).
    pub fn step(&mut self) {
        self.adam.step(self.online.params_mut(), &self.grad);
    }

    /// θ' ← τθ + (1 − τ)θ'.
    pub fn soft_update(&mut self, tau: f64) {
        let target = self.target.as_mut().expect("a network with a target");
        soft_update(target.params_mut(), self.online.params(), tau);
    }
}

impl Trained<Critic> {
    /// One Adam step of the critics on J = `coefficient` · Σ_c 1/N Σ w (Q_c(s, a) − y)²
    /// over the batch (see [`CriticError`]), the gradient written out
    /// ([`Critic::backward`]); δ and J stay in `error`.
    /// With `grad_s`, ∂J/∂s goes into it too ([`Critic::backward`]).
    pub fn fit(
        &mut self,
        batch: &Batch,
        y: &[f32],
        coefficient: f32,
        pass: &mut Pass,
        error: &mut CriticError,
        grad_s: Option<&mut Vec<f32>>,
    ) {
        self.online.q(&batch.obs, &batch.actions, batch.len(), pass);
        error.compute(pass.output(), y, &batch.weights, coefficient);
        self.online.backward(pass, &error.grad, &mut self.grad, grad_s);
        self.step();
    }
}

/// θ, θ' and Adam's state.
impl<N: Network> Persist for Trained<N> {
    fn save(&self, w: &mut StateWriter) {
        w.f32s(self.online.params());
        if let Some(target) = &self.target {
            w.f32s(target.params());
        }
        self.adam.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.f32s_into("parameters", self.online.params_mut())?;
        if let Some(target) = &mut self.target {
            r.f32s_into("target parameters", target.params_mut())?;
        }
        self.adam.restore(r)
    }
}

/// Bound of the uniform init of the last layer of a deterministic actor and
/// its critics (DDPG paper, §7; TD3 keeps it), so that initial outputs are
/// near zero.
pub const FINAL_LAYER_INIT: f64 = 3e-3;

/// The networks of an actor-critic agent, as [`ActorCritic::new`] builds them.
pub struct Shape {
    /// Outputs of the actor per action dimension (1: a deterministic action,
    /// 2: SAC's mean and log σ).
    pub actor_outputs_per_action: usize,
    /// Critics in the ensemble.
    pub critics: usize,
    /// Outputs of each critic (1: Q; D4PG's: the logits of its value distribution).
    pub critic_outputs: usize,
    /// Init bound of both networks' last layer.
    pub final_bound: f64,
    /// Whether the actor has a target copy (DDPG, TD3; SAC's has none).
    pub actor_target: bool,
    /// The critics' last-layer biases at the start (one per output; `None`:
    /// drawn as the weights are).
    pub critic_bias: Option<Vec<f32>>,
}

impl Shape {
    /// DDPG's and TD3's: a deterministic actor with a target, `spec.critics()`
    /// critics, last layers U(±[`FINAL_LAYER_INIT`]).
    pub fn deterministic(spec: &RunSpec) -> Self {
        Shape {
            actor_outputs_per_action: 1,
            critics: spec.critics(),
            critic_outputs: 1,
            final_bound: FINAL_LAYER_INIT,
            actor_target: true,
            critic_bias: None,
        }
    }

    /// D4PG's: DDPG's networks, with one critic of `spec.d4pg.atoms` outputs,
    /// their biases starting it at `d4pg.initial_value` if one is given.
    pub fn distributional(spec: &RunSpec) -> Self {
        let critic_bias = spec.d4pg.initial_value.map(|q| Support::of(spec).starting_logits(q as f32));
        Shape { critics: 1, critic_outputs: spec.d4pg.atoms, critic_bias, ..Shape::deterministic(spec) }
    }
}

/// An actor and a critic ensemble with their optimisers and targets.
pub struct ActorCritic {
    /// μ (or SAC's π), trained at `actor_lr`.
    pub actor: Trained<Mlp>,
    /// Q_1…Q_N, trained at `critic_lr`, with targets.
    pub critic: Trained<Critic>,
    /// The squashing of actions into the bounds.
    pub action: ActionScale,
    /// Observation width.
    pub obs_dim: usize,
    /// Weight λ of the deterministic actor's saturation guard (0: none).
    pub guard: f32,
    /// ∂J_Q/∂s of the last critic step, batch × obs_dim, when kept (for an
    /// encoder below the agent: [`super::Agent::keep_state_grad`]).
    pub state_grad: Option<Vec<f32>>,
}

impl ActorCritic {
    /// The actor, then the critics, drawn from `init_rng` (hidden widths
    /// `spec.hidden`, ReLU between layers).
    pub fn new(spec: &RunSpec, obs_dim: usize, bounds: &ActionBounds, shape: Shape, init_rng: &mut Rng) -> Self {
        let act_dim = bounds.low.len();
        let actor_shape = MlpShape {
            inputs: obs_dim,
            hidden: &spec.hidden,
            outputs: shape.actor_outputs_per_action * act_dim,
            members: 1,
            activation: Activation::Relu,
            final_bound: shape.final_bound,
        };
        let actor = Mlp::new(&actor_shape, init_rng);
        let (members, outputs) = (shape.critics, shape.critic_outputs);
        let mut critic =
            Critic::with_outputs(obs_dim, act_dim, &spec.hidden, members, outputs, shape.final_bound, init_rng);
        if let Some(bias) = &shape.critic_bias {
            let net = critic.net_mut();
            let at = net.layers().last().expect("a critic has layers").bias_at;
            for member in net.params_mut()[at..][..members * outputs].chunks_exact_mut(outputs) {
                member.copy_from_slice(bias);
            }
        }
        ActorCritic {
            actor: Trained::new(actor, shape.actor_target, spec.actor_lr, spec.weight_decay),
            critic: Trained::new(critic, true, spec.critic_lr, spec.weight_decay),
            action: ActionScale {
                action_scale: bounds.scale(),
                action_bias: bounds.bias(),
                linear: spec.inverted_gradients,
            },
            obs_dim,
            guard: spec.pre_activation_weight as f32,
            state_grad: None,
        }
    }

    /// The deterministic action for each observation of `obs` (rows ×
    /// obs_dim): the squashed first act_dim outputs of the actor (μ for DDPG
    /// and TD3, the mean of SAC's Gaussian).
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        let mut pass = Pass::default();
        pass.set_input(obs, obs.len() / self.obs_dim);
        self.actor.online.forward(&mut pass, 1);
        let (k, outputs) = (self.action.dims(), self.actor.online.outputs());
        let mean: Vec<f32> = pass.output().chunks_exact(outputs).flat_map(|row| row[..k].iter().copied()).collect();
        let mut action = Vec::new();
        self.action.squash(&mean, &mut action);
        action
    }
}

impl ActorCritic {
    /// μ'(s') of the target actor for `rows` observations, squashed into the
    /// action bounds, into `actions`.
    pub fn target_actions(&self, s2: &[f32], rows: usize, pass: &mut Pass, actions: &mut Vec<f32>) {
        pass.set_input(s2, rows);
        self.actor.target().forward(pass, 1);
        self.action.squash(pass.output(), actions);
    }

    /// One Adam step of a deterministic actor on J = −1/N Σ Q_1(s, μ(s)) over
    /// `rows` observations `s` ([`losses::deterministic_policy_step`]); returns J.
    pub fn deterministic_policy_step(&mut self, s: &[f32], rows: usize, work: &mut PolicyWork) -> f64 {
        self.policy_step(s, rows, &mut losses::NegativeMeanQ, work)
    }

    /// One Adam step of a deterministic actor on `objective` of the first
    /// critic's outputs at (s, μ(s)) and the saturation guard
    /// ([`losses::policy_step`]); returns J.
    pub fn policy_step(
        &mut self,
        s: &[f32],
        rows: usize,
        objective: &mut dyn PolicyObjective,
        work: &mut PolicyWork,
    ) -> f64 {
        let ActorCritic { actor, critic, action, guard, .. } = self;
        let (online, grad) = (&actor.online, &mut actor.grad);
        let loss = losses::policy_step(online, &critic.online, s, rows, action, objective, *guard, work, grad);
        actor.step();
        loss
    }

    /// Keeps ∂J_Q/∂s of every later critic step ([`state_grad`](Self::state_grad)).
    pub fn keep_state_grad(&mut self) {
        self.state_grad.get_or_insert_with(Vec::new);
    }

    /// ∂J_Q/∂s of the last critic step (empty unless kept).
    pub fn state_grad(&self) -> &[f32] {
        self.state_grad.as_deref().unwrap_or(&[])
    }

    /// The actor's and the critics' learning rates of `spec`.
    pub fn retune(&mut self, spec: &RunSpec) {
        self.actor.set_lr(spec.actor_lr);
        self.critic.set_lr(spec.critic_lr);
    }

    /// soft_update of both targets: θ' ← τθ + (1 − τ)θ'.
    pub fn soft_update(&mut self, tau: f64) {
        self.actor.soft_update(tau);
        self.critic.soft_update(tau);
    }
}

/// Both trained networks, actor first.
impl Persist for ActorCritic {
    fn save(&self, w: &mut StateWriter) {
        w.section("actor");
        self.actor.save(w);
        w.section("critic");
        self.critic.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.section("actor")?;
        self.actor.restore(r)?;
        r.section("critic")?;
        self.critic.restore(r)
    }
}
