//! The losses the agents minimise and their gradients, written out: the
//! Bellman target, the critic loss, the deterministic policy step and the
//! squashing of a network output into the action bounds.

use super::critic::Critic;
use super::mlp::{Mlp, Pass};
use crate::math;
use crate::replay::Batch;

/// tanh(x)·action_scale + action_bias per action dimension: a network output
/// squashed into the action bounds; or, for an actor trained with inverted
/// gradients (`linear`), x·action_scale + action_bias, clipped to the bounds
/// where it acts.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionScale {
    /// (high − low) / 2 per action dimension.
    pub action_scale: Vec<f32>,
    /// (high + low) / 2 per action dimension.
    pub action_bias: Vec<f32>,
    /// A linear output layer kept in the bounds by inverted gradients, not tanh.
    pub linear: bool,
}

impl ActionScale {
    /// Action dimensions.
    pub fn dims(&self) -> usize {
        self.action_scale.len()
    }

    /// tanh(x)·action_scale + action_bias per component of `x` (row-major),
    /// into `out`; linear: x·action_scale + action_bias clipped to the bounds.
    pub fn squash(&self, x: &[f32], out: &mut Vec<f32>) {
        let k = self.dims();
        out.clear();
        out.extend(x.iter().enumerate().map(|(i, &x)| {
            let (scale, bias) = (self.action_scale[i % k], self.action_bias[i % k]);
            if self.linear {
                (x * scale + bias).clamp(bias - scale, bias + scale)
            } else {
                math::tanh_f32(x) * scale + bias
            }
        }));
    }

    /// Hausknecht & Stone's (2016) inverted gradient of ∂J/∂a = `grad` at an
    /// unclipped action `a` of dimension `i`: scaled by (high − a)/(high − low)
    /// where descending J raises a (`grad` < 0), by (a − low)/(high − low)
    /// where it lowers a, so steps shrink toward a bound and reverse past it.
    pub fn inverted(&self, i: usize, a: f32, grad: f32) -> f32 {
        let (scale, bias) = (self.action_scale[i], self.action_bias[i]);
        let room = if grad < 0.0 { bias + scale - a } else { a - (bias - scale) };
        grad * (room / (2.0 * scale))
    }
}

/// The Bellman target y = r + γ(1 − d) q̄ per transition into `y`, given the
/// target networks' value q̄ of s' (one per transition): in f32, in the order
/// libtorch evaluates `r + (1 − d) · q̄ · γ` (so the same numbers).
pub fn bellman_target(batch: &Batch, next_q: &[f32], discount: f64, y: &mut Vec<f32>) {
    let gamma = discount as f32;
    y.clear();
    y.extend(batch.rewards.iter().zip(&batch.dones).zip(next_q).map(|((r, d), q)| r + (1.0 - d) * q * gamma));
}

/// The critic loss J = `coefficient` · Σ_c 1/N Σ_i w_i δ_ci² of an ensemble's
/// outputs Q (members × N), δ = Q − y, with targets y and importance weights
/// w per transition: `coefficient` 1 is TD3's sum of the members' mean
/// squared errors (and DDPG's one), ½ is SAC's ½ Σ_c MSE_c.
#[derive(Debug, Default)]
pub struct CriticError {
    /// δ per output, in Q's order.
    pub td: Vec<f32>,
    /// J, in f64.
    pub loss: f64,
    /// ∂J/∂Q per output, rounded as autograd computes it for the loss in
    /// libtorch ops, as a mean over all of Q: (w · fl(c·members / numel)) · 2δ.
    pub grad: Vec<f32>,
}

impl CriticError {
    /// δ, J and ∂J/∂Q of critic outputs `q` against targets `y`.
    pub fn compute(&mut self, q: &[f32], y: &[f32], w: &[f32], coefficient: f32) {
        let n = y.len();
        let members = q.len() / n;
        // Σ_c mean_i is `members` times the mean over all of Q.
        let scale = coefficient * members as f32;
        self.td.clear();
        self.td.extend(q.iter().enumerate().map(|(k, q)| q - y[k % n]));
        let per_entry = scale / self.td.len() as f32;
        self.grad.clear();
        self.grad.extend(self.td.iter().enumerate().map(|(k, d)| (w[k % n] * per_entry) * (d * 2.0)));
        let squares = self.td.iter().enumerate().map(|(k, d)| f64::from(w[k % n]) * f64::from(*d).powi(2));
        self.loss = f64::from(scale) * squares.sum::<f64>() / self.td.len() as f64;
    }

    /// |δ| averaged over the members per transition into `out`: what
    /// prioritized replay gets.
    pub fn mean_abs_over_members(&self, transitions: usize, out: &mut Vec<f32>) {
        let members = self.td.len() / transitions;
        out.clear();
        out.extend((0..transitions).map(|i| {
            // (0 + |δ₁| + |δ₂| + …) / N, as libtorch's mean over the members computes it.
            (0..members).fold(0.0f32, |s, c| s + self.td[c * transitions + i].abs()) / members as f32
        }));
    }
}

/// Buffers of [`deterministic_policy_step`], reused from update to update.
#[derive(Debug, Default)]
pub struct PolicyWork {
    /// The actor's pass on s.
    pub actor: Pass,
    /// The critic's pass on (s, μ(s)).
    pub critic: Pass,
    t: Vec<f32>,
    mu: Vec<f32>,
    grad_q: Vec<f32>,
    grad_mu: Vec<f32>,
    grad_x: Vec<f32>,
}

/// What a deterministic actor maximises of its critic's outputs at (s, μ(s)).
pub trait PolicyObjective {
    /// J of the critic's outputs (rows × outputs) on `rows` rows, with
    /// ∂J/∂(outputs) written into `grad` (laid out as the outputs).
    fn objective(&mut self, outputs: &[f32], rows: usize, grad: &mut Vec<f32>) -> f64;
    /// A bound c on |dQ/da| per action component: the actor's gradient
    /// follows clip(dQ/da, −c, c) (acme's `dqda_clipping`); `None`: unclipped.
    fn dqda_bound(&self) -> Option<f32> {
        None
    }
}

/// DDPG's and TD3's J = −1/N Σ Q_1(s, μ(s)): ∂J/∂Q = −1/N per row.
pub struct NegativeMeanQ;

impl PolicyObjective for NegativeMeanQ {
    fn objective(&mut self, q: &[f32], rows: usize, grad: &mut Vec<f32>) -> f64 {
        grad.clear();
        grad.resize(rows, -1.0 / rows as f32);
        -q.iter().map(|&q| f64::from(q)).sum::<f64>() / rows as f64
    }
}

/// The deterministic policy step of DDPG and TD3 on `rows` observations `s`:
/// J = −1/N Σ Q_1(s, μ(s)) ([`NegativeMeanQ`]), plus the saturation guard
/// of weight `guard`; see [`policy_step`].
#[allow(clippy::too_many_arguments)]
pub fn deterministic_policy_step(
    actor: &Mlp,
    critic: &Critic,
    s: &[f32],
    rows: usize,
    action: &ActionScale,
    guard: f32,
    work: &mut PolicyWork,
    grads: &mut [f32],
) -> f64 {
    policy_step(actor, critic, s, rows, action, &mut NegativeMeanQ, guard, work, grads)
}

/// A deterministic actor's step on `rows` observations `s`: J of the first
/// critic's outputs at (s, μ(s)) ([`PolicyObjective`]), μ(s) =
/// tanh(x)·action_scale + action_bias for the actor's output x, plus the
/// saturation guard λ·1/N Σ_i ‖x_i‖² on the pre-tanh outputs (λ = `guard`;
/// rlkit's `policy_pre_activation_weight`: where tanh saturates its gradient
/// vanishes, this one does not). Writes ∇J for the actor's parameters into
/// `grads` and returns J, by the chain rule written out: ∂J/∂(outputs) from
/// the objective, ∂J/∂μ from the critic ([`Critic::first_action_grad`]),
/// then ∂J/∂x = ∂J/∂μ · action_scale · (1 − tanh² x) + 2λx/N and
/// [`Mlp::backward`]. Unit tests compare it with autograd.
#[allow(clippy::too_many_arguments)]
pub fn policy_step(
    actor: &Mlp,
    critic: &Critic,
    s: &[f32],
    rows: usize,
    action: &ActionScale,
    objective: &mut dyn PolicyObjective,
    guard: f32,
    work: &mut PolicyWork,
    grads: &mut [f32],
) -> f64 {
    work.actor.set_input(s, rows);
    actor.forward(&mut work.actor, 1);
    work.t.clear();
    // t = tanh x, or x itself for a linear actor (whose μ is not clipped here: inverted gradients bound it).
    work.t.extend(work.actor.output().iter().map(|&x| if action.linear { x } else { math::tanh_f32(x) }));
    let k = action.dims();
    work.mu.clear();
    work.mu.extend(work.t.iter().enumerate().map(|(i, t)| t * action.action_scale[i % k] + action.action_bias[i % k]));
    critic.first_q(s, &work.mu, rows, &mut work.critic);
    let mut loss = objective.objective(work.critic.output(), rows, &mut work.grad_q);
    critic.first_action_grad(&mut work.critic, &work.grad_q, &mut work.grad_mu);
    if let Some(c) = objective.dqda_bound() {
        // ∂J/∂μ = −dQ/dμ / N: clipping dQ/dμ to [−c, c] bounds it by c / N.
        let bound = c / rows as f32;
        work.grad_mu.iter_mut().for_each(|g| *g = g.clamp(-bound, bound));
    }
    work.grad_x.clear();
    if action.linear {
        let inverted =
            work.grad_mu.iter().zip(&work.mu).enumerate().map(|(i, (&d, &mu))| action.inverted(i % k, mu, d));
        work.grad_x.extend(inverted.enumerate().map(|(i, d)| d * action.action_scale[i % k]));
    } else {
        work.grad_x.extend(
            work.grad_mu
                .iter()
                .zip(&work.t)
                .enumerate()
                .map(|(i, (d, t))| (d * action.action_scale[i % k]) * (1.0 - t * t)),
        );
    }
    if guard != 0.0 {
        let x = work.actor.output();
        let squares: f64 = x.iter().map(|&x| f64::from(x) * f64::from(x)).sum();
        loss += f64::from(guard) * squares / rows as f64;
        let per_row = 2.0 * guard / rows as f32;
        work.grad_x.iter_mut().zip(x).for_each(|(g, &x)| *g += per_row * x);
    }
    actor.backward(&mut work.actor, rows, &work.grad_x, grads);
    loss
}
