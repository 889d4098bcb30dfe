//! SAC's squashed Gaussian policy: from the actor's outputs (μ, ρ) per action
//! dimension, log σ = clamp(ρ, −20, 2), u = μ + σξ with ξ ~ N(0, 1) drawn by
//! the caller (reparameterisation), ã = action_scale·tanh(u) + action_bias, and
//!
//!   log π(ã|s) = Σ_j −½ξ² − log σ − ½ log 2π − log action_scale − log(1 − tanh² u),
//!
//! the last term as 2(log 2 − u − softplus(−2u)) for numerical stability.
//! Element-wise work on a batch × act_dim matrix, in f64: plain loops.

use super::losses::ActionScale;
use crate::math;

/// The clamp of log σ.
pub const LOG_STD_MIN: f64 = -20.0;
/// The clamp of log σ.
pub const LOG_STD_MAX: f64 = 2.0;

/// Component j of one draw, from the actor's outputs (μ, ρ), in f64.
pub struct Component {
    /// ρ before the clamp.
    pub rho: f64,
    /// log σ = clamp(ρ, −20, 2).
    pub log_std: f64,
    /// σ.
    pub sigma: f64,
    /// The standard normal draw ξ.
    pub xi: f64,
    /// u = μ + σξ.
    pub u: f64,
    /// tanh u.
    pub t: f64,
}

impl Component {
    /// Component j of row i from the actor's outputs `out` (n × 2·act_dim,
    /// row-major: μ then ρ) with standard normal ξ (n × act_dim).
    pub fn of(out: &[f32], xi: &[f32], act_dim: usize, i: usize, j: usize) -> Self {
        let k = act_dim;
        let (mu, rho, xi) =
            (f64::from(out[i * 2 * k + j]), f64::from(out[i * 2 * k + k + j]), f64::from(xi[i * k + j]));
        let log_std = rho.clamp(LOG_STD_MIN, LOG_STD_MAX);
        let sigma = math::exp(log_std);
        let u = mu + sigma * xi;
        Component { rho, log_std, sigma, xi, u, t: math::tanh(u) }
    }
}

/// Draws ã and log π(ã|s) for a batch, their buffers reused.
#[derive(Debug, Default)]
pub struct Draws {
    /// ã, n × act_dim, row-major.
    pub actions: Vec<f32>,
    /// log π(ã|s) per row.
    pub log_probs: Vec<f64>,
}

impl Draws {
    /// ã ~ π(·|s) for every row of the actor's outputs `out` with the given ξ.
    pub fn draw(&mut self, out: &[f32], xi: &[f32], action: &ActionScale) {
        let k = action.dims();
        let n = xi.len() / k;
        self.actions.clear();
        self.log_probs.clear();
        for i in 0..n {
            let mut log_prob = 0.0;
            for j in 0..k {
                let Component { log_std, xi, u, t, .. } = Component::of(out, xi, k, i, j);
                let scale = f64::from(action.action_scale[j]);
                self.actions.push((scale * t + f64::from(action.action_bias[j])) as f32);
                log_prob += -0.5 * xi * xi
                    - log_std
                    - 0.5 * math::ln(2.0 * std::f64::consts::PI)
                    - math::ln(scale)
                    - 2.0 * (std::f64::consts::LN_2 - u - math::softplus(-2.0 * u));
            }
            self.log_probs.push(log_prob);
        }
    }
}

/// ∂J_π/∂(μ, ρ) (n × 2·act_dim, the actor's output layout) into `grad` for
/// J_π = 1/N Σ (α log π(ã|s) − min Q(s, ã)), given ∂min Q/∂ã (`dq_da`):
///   ∂J/∂u = 1/N (α ∂log π/∂u − ∂min Q/∂ã · action_scale (1 − tanh² u)),  ∂log π/∂u = 2 tanh u
///   ∂J/∂μ = ∂J/∂u,   ∂J/∂ρ = 1/N (−α) + ∂J/∂u · σξ   (0 where the clamp is active)
pub fn policy_output_grad(
    out: &[f32],
    xi: &[f32],
    dq_da: &[f32],
    alpha: f64,
    action: &ActionScale,
    grad: &mut super::Buffer,
) {
    let k = action.dims();
    let n = xi.len() / k;
    let grad = grad.sized(n * 2 * k);
    for i in 0..n {
        for j in 0..k {
            let Component { rho, sigma, xi, t, .. } = Component::of(out, xi, k, i, j);
            let da_du = f64::from(action.action_scale[j]) * (1.0 - t * t);
            let dj_du = (alpha * 2.0 * t - f64::from(dq_da[i * k + j]) * da_du) / n as f64;
            grad[i * 2 * k + j] = dj_du as f32;
            let clamped = !(LOG_STD_MIN..=LOG_STD_MAX).contains(&rho);
            grad[i * 2 * k + k + j] = if clamped { 0.0 } else { (-alpha / n as f64 + dj_du * sigma * xi) as f32 };
        }
    }
}
