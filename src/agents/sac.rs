//! SAC — Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and
//! Applications" (the version with twin Q networks, no V network, and an
//! optional learned temperature), Algorithm 1.
//!
//! Stochastic actor: (μ, log σ) = f_φ(s), log σ clamped to [−20, 2];
//! ã = tanh(μ + σ ⊙ ξ), ξ ~ N(0, I), scaled to the action bounds
//! (reparameterisation; ξ is drawn from the run's generator);
//! log π(ã|s) = Σ_j [log N(u_j; μ_j, σ_j) − log(scale_j (1 − tanh² u_j))].
//!
//! Per update, on a minibatch (s, a, r, s', d):
//!
//!   y      = r + γ (1 − d) (min_i Q̄_i(s', a') − α log π(a'|s')),  a' ~ π(·|s')
//!   J_Q    = Σ_i ½ · 1/N Σ w (Q_i(s, a) − y)²                        (critic loss)
//!   J_π    = 1/N Σ (α log π(ã|s) − min_i Q_i(s, ã)),  ã ~ π(·|s)     (policy loss)
//!   J(α)   = −1/N Σ log α · (log π(ã|s) + target_entropy)           (autotune only;
//!            the bracket is a constant, and α = exp(log α))
//!   θ̄_i    ← τθ_i + (1 − τ)θ̄_i every `target_update_interval` updates (soft_update)
//!
//! ∇J_π is taken by the chain rule written out ([`Sac::policy_step`]): the
//! critics' gradient with respect to ã (no critic weight gradients), the
//! squashed Gaussian's derivatives in closed form, and one backward pass
//! through the actor alone. ∇J_Q is written out too ([`TwinQ::backward`]).
//! Both run on the networks' plain buffers (see `nets`); unit tests compare
//! them with autograd of the same expressions.
//!
//! Test phases act with the mean action tanh(μ(s)).

use super::adam::Adam;
use super::nets::{self, default_bound, Mlp, SoftUpdate, Trace, TwinQ};
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::{Algorithm, RunSpec};
use tch::nn::VarStore;
use tch::Tensor;

const LOG_STD_MIN: f64 = -20.0;
const LOG_STD_MAX: f64 = 2.0;

/// A SAC agent, with fixed or learned temperature.
pub struct Sac {
    actor: Mlp,
    critic: TwinQ,
    critic_target: TwinQ,
    actor_opt: Adam,
    critic_opt: Adam,
    critic_soft: SoftUpdate,
    /// log α: a variable trained by `alpha_opt` with autotune, a constant otherwise.
    log_alpha: Tensor,
    alpha_opt: Option<Adam>,
    target_entropy: f64,
    stores: [VarStore; 4],
    /// (high − low)/2 and (high + low)/2 per action component.
    scale: Vec<f32>,
    bias: Vec<f32>,
    obs_dim: usize,
    act_dim: usize,
    discount: f64,
    tau: f64,
    target_update_interval: usize,
    updates: usize,
}

/// Component j of one draw ã = scale·tanh(u) + bias, u = μ + σξ, from the
/// actor's outputs (μ, ρ) with σ = exp(clamp(ρ)), in f64.
struct Component {
    /// ρ before the clamp.
    rho: f64,
    /// log σ = clamp(ρ, −20, 2).
    log_std: f64,
    sigma: f64,
    xi: f64,
    u: f64,
    /// tanh u.
    t: f64,
}

/// Squashed-Gaussian draws for a batch: ã scaled to the action bounds (n ×
/// act_dim, row-major) and log π(ã|s) per row.
struct Draws {
    actions: Vec<f32>,
    log_probs: Vec<f64>,
}

impl Sac {
    /// Builds the networks (drawn from `init_rng`) and optimisers of `spec`.
    pub fn new(
        spec: &RunSpec,
        obs_dim: usize,
        bounds: ActionBounds,
        init_rng: &mut Rng,
    ) -> Result<Self, tch::TchError> {
        let act_dim = bounds.low.len();
        let (actor_vs, critic_vs, alpha_vs) = (nets::var_store(), nets::var_store(), nets::var_store());
        let mut critic_target_vs = nets::var_store();
        let last = *spec.hidden.last().expect("validated: hidden is not empty");
        let actor = Mlp::new(&actor_vs.root(), obs_dim, &spec.hidden, 2 * act_dim, default_bound(last), init_rng);
        let critic = TwinQ::new(&critic_vs.root(), obs_dim, act_dim, &spec.hidden, default_bound(last), init_rng);
        let critic_target = critic.copy_to(&critic_target_vs.root());
        critic_target_vs.freeze();
        let log_alpha = alpha_vs.root().var_copy("log_alpha", &Tensor::from_slice(&[spec.alpha.ln() as f32]));
        let alpha_opt = match spec.algorithm {
            Algorithm::SacAutotune => Some(Adam::over(vec![log_alpha.shallow_clone()], spec.alpha_lr, 0.0)),
            _ => None,
        };
        Ok(Sac {
            actor_opt: Adam::over(actor.parameters(), spec.actor_lr, spec.weight_decay),
            critic_opt: Adam::over(critic.parameters(), spec.critic_lr, spec.weight_decay),
            critic_soft: SoftUpdate::new(&critic_target_vs, &critic_vs),
            actor,
            critic,
            critic_target,
            log_alpha,
            alpha_opt,
            target_entropy: spec.target_entropy.unwrap_or(-(act_dim as f64)),
            stores: [actor_vs, critic_vs, critic_target_vs, alpha_vs],
            bias: bounds.bias(),
            scale: bounds.scale(),
            obs_dim,
            act_dim,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            target_update_interval: spec.target_update_interval,
            updates: 0,
        })
    }

    /// α = exp(log α), as a number (no gradient).
    fn alpha(&self) -> f64 {
        f64::from(nets::to_vec(&self.log_alpha)[0].exp())
    }

    /// (μ, log σ) of π(·|s) in libtorch ops (the tests' reference), log σ clamped to [−20, 2].
    #[cfg(test)]
    fn mean_log_std(&self, s: &Tensor) -> (Tensor, Tensor) {
        let out = self.actor.forward_tensor(s);
        let mean = out.narrow(1, 0, self.act_dim as i64);
        let log_std = out.narrow(1, self.act_dim as i64, self.act_dim as i64).clamp(LOG_STD_MIN, LOG_STD_MAX);
        (mean, log_std)
    }

    /// Component j of row i of the draws from the actor's outputs `out` (n × 2·act_dim,
    /// row-major: μ then ρ) with standard normal ξ (n × act_dim).
    fn component(&self, out: &[f32], xi: &[f32], i: usize, j: usize) -> Component {
        let k = self.act_dim;
        let (mu, rho, xi) =
            (f64::from(out[i * 2 * k + j]), f64::from(out[i * 2 * k + k + j]), f64::from(xi[i * k + j]));
        let log_std = rho.clamp(LOG_STD_MIN, LOG_STD_MAX);
        let sigma = log_std.exp();
        let u = mu + sigma * xi;
        Component { rho, log_std, sigma, xi, u, t: u.tanh() }
    }

    /// ã ~ π(·|s) by reparameterisation, for every row of the actor's outputs
    /// `out` with the given standard normal ξ, and log π(ã|s) =
    /// Σ_j −½ξ² − log σ − ½ log 2π − log scale − log(1 − tanh² u), the last as
    /// 2(log 2 − u − softplus(−2u)) for numerical stability. Element-wise work
    /// on a batch × act_dim matrix: a plain loop, not two dozen libtorch ops.
    fn draw(&self, out: &[f32], xi: &[f32]) -> Draws {
        let (k, n) = (self.act_dim, xi.len() / self.act_dim);
        let mut actions = vec![0.0f32; n * k];
        let mut log_probs = vec![0.0f64; n];
        for i in 0..n {
            for j in 0..k {
                let Component { log_std, xi, u, t, .. } = self.component(out, xi, i, j);
                let scale = f64::from(self.scale[j]);
                actions[i * k + j] = (scale * t + f64::from(self.bias[j])) as f32;
                log_probs[i] += -0.5 * xi * xi
                    - log_std
                    - 0.5 * (2.0 * std::f64::consts::PI).ln()
                    - scale.ln()
                    - 2.0 * (std::f64::consts::LN_2 - u - softplus(-2.0 * u));
            }
        }
        Draws { actions, log_probs }
    }

    /// y = r + γ(1 − d)(min_i Q̄_i(s', a') − α log π(a'|s')) per transition,
    /// a' ~ π(·|s') with ξ given, from the actor's outputs on s'.
    fn target(&self, batch: &Batch, outputs: &[f32], xi: &[f32], alpha: f64) -> Vec<f32> {
        let next = self.draw(outputs, xi);
        let n = batch.len();
        let min_q = self.critic_target.min_q(&batch.next_obs, &next.actions, n);
        (0..n)
            .map(|i| {
                let soft_q = f64::from(min_q[i]) - alpha * next.log_probs[i];
                let not_done = 1.0 - f64::from(batch.dones[i]);
                (f64::from(batch.rewards[i]) + self.discount * not_done * soft_q) as f32
            })
            .collect()
    }

    /// The policy step's loss J_π on observations `s` with standard normal ξ
    /// (n × act_dim, row-major), and its gradient ∇J_π with respect to the
    /// actor's parameters. By the chain rule, with
    /// ã = scale·tanh(u) + bias, u = μ + σξ, σ = exp(clamp(ρ)) for the actor's outputs (μ, ρ):
    ///   ∂J/∂u = 1/N (α ∂log π/∂u − ∂min Q/∂ã · scale (1 − tanh² u)),  ∂log π/∂u = 2 tanh u
    ///   ∂J/∂μ = ∂J/∂u,   ∂J/∂ρ = 1/N (−α) + ∂J/∂u · σξ   (0 where the clamp is active)
    /// ∂min Q/∂ã comes from [`TwinQ::min_q_and_action_grad`]; ∂J/∂(outputs)
    /// goes back through the actor alone ([`Mlp::backward`]) from `trace`, the
    /// actor's pass on `s`.
    fn policy_step(&self, s: &[f32], trace: &Trace, xi: &[f32], alpha: f64) -> PolicyStep {
        let out = &trace.output;
        let (k, n) = (self.act_dim, xi.len() / self.act_dim);
        let Draws { actions, log_probs } = self.draw(out, xi);
        let (min_q, dq_da) = self.critic.min_q_and_action_grad(s, &actions, n);
        let mut grad = vec![0.0f32; n * 2 * k];
        for i in 0..n {
            for j in 0..k {
                let Component { rho, sigma, xi, t, .. } = self.component(out, xi, i, j);
                let da_du = f64::from(self.scale[j]) * (1.0 - t * t);
                let dj_du = (alpha * 2.0 * t - f64::from(dq_da[i * k + j]) * da_du) / n as f64;
                grad[i * 2 * k + j] = dj_du as f32;
                let clamped = !(LOG_STD_MIN..=LOG_STD_MAX).contains(&rho);
                grad[i * 2 * k + k + j] = if clamped { 0.0 } else { (-alpha / n as f64 + dj_du * sigma * xi) as f32 };
            }
        }
        let loss = log_probs.iter().zip(&min_q).map(|(l, q)| alpha * l - f64::from(*q)).sum::<f64>() / n as f64;
        PolicyStep { grads: self.actor.backward(trace, &grad), loss, log_probs }
    }
}

/// What [`Sac::policy_step`] computes.
struct PolicyStep {
    /// ∇J_π, one per actor parameter ([`Mlp::parameters`] order).
    grads: Vec<Vec<f32>>,
    /// J_π itself.
    loss: f64,
    /// log π(ã|s) per sample.
    log_probs: Vec<f64>,
}

/// softplus(x) = log(1 + eˣ), without overflow.
fn softplus(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// J(α) = −mean(log α · (log π + target_entropy)), the bracket held constant
/// (the autograd form [`alpha_grad`] is checked against).
#[cfg(test)]
fn alpha_loss(log_alpha: &Tensor, log_prob: &Tensor, target_entropy: f64) -> Tensor {
    -(log_alpha * (log_prob.detach() + target_entropy)).mean(None)
}

/// ∂J(α)/∂log α = Σ −1/N (log π + target_entropy), in f32 as autograd
/// computes it for [`alpha_loss`], shaped as log α (one value).
fn alpha_grad(log_probs: &[f64], target_entropy: f64) -> Vec<f32> {
    let per_sample = -1.0f32 / log_probs.len() as f32;
    vec![log_probs.iter().map(|&l| per_sample * (l as f32 + target_entropy as f32)).fold(0.0, |s, x| s + x)]
}

/// Networks, target critics and log α (all in the stores), the optimisers,
/// the update count (the target interval's phase).
impl Persist for Sac {
    fn save(&self, w: &mut StateWriter) {
        let mut optimisers = vec![&self.actor_opt, &self.critic_opt];
        optimisers.extend(&self.alpha_opt);
        super::save_learned(&self.stores, &optimisers, w);
        w.section("sac");
        w.u64(self.updates as u64);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        let mut optimisers = vec![&mut self.actor_opt, &mut self.critic_opt];
        optimisers.extend(&mut self.alpha_opt);
        super::restore_learned(&self.stores, &mut optimisers, r)?;
        r.section("sac")?;
        self.updates = r.usize()?;
        Ok(())
    }
}

impl Agent for Sac {
    fn metric_names(&self) -> &'static [&'static str] {
        &["critic_loss", "actor_loss", "alpha", "entropy"]
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        let out = self.actor.forward(obs, obs.len() / self.obs_dim);
        let mean: Vec<f32> =
            out.chunks_exact(2 * self.act_dim).flat_map(|row| row[..self.act_dim].iter().copied()).collect();
        nets::squash(&mean, &self.scale, &self.bias)
    }

    fn start_episode(&mut self) {}

    fn explore(&mut self, obs: &[f32], _episode: usize, rng: &mut Rng) -> Vec<f32> {
        let xi = nets::standard_normal_values(self.act_dim, rng);
        self.draw(&self.actor.forward(obs, 1), &xi).actions
    }

    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update) {
        let (s, a, n) = (&batch.obs, &batch.actions, batch.len());
        let xi_next = nets::standard_normal_values(n * self.act_dim, rng);
        let xi = nets::standard_normal_values(n * self.act_dim, rng);
        let alpha = self.alpha();
        // π on s and on s' in one pass (rows 0..n, then n..2n): the actor does not change
        // before the policy step, and at small batches a layer costs about the same for
        // 2n rows as for n (its weights are read once).
        let pi_trace = self.actor.trace([s.as_slice(), &batch.next_obs].concat(), 2 * n);
        let on_s2 = &pi_trace.output[n * 2 * self.act_dim..];

        // Critics: J_Q = Σ_i ½ mean(w (Q_i(s, a) − y)²).
        let y = self.target(batch, on_s2, &xi_next, alpha);
        let q = self.critic.trace(s, a, n);
        // δ holds both critics' n; the mean over it is Σ_i ½ mean_batch.
        let critic = nets::CriticError::new(&q.output, &y, &batch.weights, 1.0);
        self.critic_opt.step_with(&self.critic.backward(&q, &critic.grad));

        // Policy: J_π = mean(α log π(ã|s) − min_i Q_i(s, ã)), through the actor only.
        let pi = self.policy_step(s, &pi_trace.rows(0, n), &xi, alpha);
        self.actor_opt.step_with(&pi.grads);

        // Temperature (autotune): J(α) = −mean(log α (log π + target_entropy)).
        if let Some(opt) = &mut self.alpha_opt {
            opt.step_with(&[alpha_grad(&pi.log_probs, self.target_entropy)]);
        }

        self.updates += 1;
        if self.updates % self.target_update_interval == 0 {
            self.critic_soft.apply(self.tau);
        }

        out.td_errors = critic.mean_abs_over_twins();
        out.metrics =
            vec![Some(critic.loss), Some(pi.loss), Some(alpha), Some(-pi.log_probs.iter().sum::<f64>() / n as f64)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::testing::{fixed_batch, forward, layers, row, twin_layers, Layers};
    use crate::rng;
    use tch::Kind;

    fn agent(spec: &RunSpec) -> Sac {
        Sac::new(spec, 3, ActionBounds { low: vec![-2.0], high: vec![2.0] }, &mut rng::seeded(1)).unwrap()
    }

    /// A sampled action and its log-probability.
    struct Sample {
        /// ã scaled to the action bounds, batch × act_dim.
        action: Tensor,
        /// log π(ã|s), batch × 1.
        log_prob: Tensor,
    }

    /// ã ~ π(·|s) with the given ξ in libtorch ops (autograd can go through
    /// it): the independent form [`Sac::draw`] and the policy step are checked against.
    fn sample(sac: &Sac, s: &Tensor, xi: &Tensor) -> Sample {
        let (mean, log_std) = sac.mean_log_std(s);
        let u = &mean + log_std.exp() * xi;
        Sample {
            action: u.tanh() * nets::row(&sac.scale) + nets::row(&sac.bias),
            log_prob: squashed_log_prob(xi, &log_std, &u, &nets::row(&sac.scale).log()),
        }
    }

    /// log π(a|s) of a = scale·tanh(u) + bias, u = μ + σ ⊙ ξ, summed over the
    /// action dimensions (batch × 1): the Gaussian log-density of u,
    /// −½ξ² − log σ − ½ log 2π, minus log|da/du| = log scale + log(1 − tanh² u),
    /// with log(1 − tanh² u) = 2(log 2 − u − softplus(−2u)) for numerical stability.
    fn squashed_log_prob(xi: &Tensor, log_std: &Tensor, u: &Tensor, log_scale: &Tensor) -> Tensor {
        let gaussian = xi.square() * -0.5 - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
        let log_det = log_scale + (-(u * -2.0).softplus() - u + std::f64::consts::LN_2) * 2.0;
        (gaussian - log_det).sum_dim_intlist(&[-1i64][..], true, Kind::Float)
    }

    /// log π of a = 2·tanh(u) + 0 with u ~ N(μ, σ), by hand in f64.
    fn log_prob_by_hand(mean: f64, log_std: f64, xi: f64) -> f64 {
        let u = mean + log_std.exp() * xi;
        let gaussian = -0.5 * xi * xi - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
        gaussian - (2.0 * (1.0 - u.tanh().powi(2))).ln()
    }

    #[test]
    fn squashed_density_integrates_to_one() {
        // p(a) for a = 2 tanh(u), u ~ N(0.3, 0.8²): integrate over a ∈ (−2, 2) on a fine grid.
        let (mean, log_std) = (0.3f64, 0.8f64.ln());
        let n = 200_000;
        let h = 4.0 / n as f64;
        let a: Vec<f64> = (0..n).map(|k| -2.0 + (k as f64 + 0.5) * h).collect();
        let u: Vec<f32> = a.iter().map(|&a| (a / 2.0).atanh() as f32).collect();
        let xi: Vec<f32> = u.iter().map(|&u| ((f64::from(u) - mean) / log_std.exp()) as f32).collect();
        let rows = n as i64;
        let logp = squashed_log_prob(
            &Tensor::from_slice(&xi).view([rows, 1]),
            &Tensor::full([rows, 1], log_std, (Kind::Float, tch::Device::Cpu)),
            &Tensor::from_slice(&u).view([rows, 1]),
            &Tensor::from_slice(&[2.0f32.ln()]).view([1, 1]),
        );
        let total: f64 = nets::to_vec(&logp).iter().map(|&l| f64::from(l).exp() * h).sum();
        assert!((total - 1.0).abs() < 1e-3, "∫ p(a) da = {total}");
        // And pointwise against the closed form.
        for (k, &l) in nets::to_vec(&logp).iter().enumerate().step_by(9973) {
            let expected = log_prob_by_hand(mean, log_std, f64::from(xi[k]));
            assert!((f64::from(l) - expected).abs() < 1e-3 * expected.abs().max(1.0), "a = {}", a[k]);
        }
    }

    #[test]
    fn draws_are_the_squashed_gaussian_in_tensor_ops() {
        // Bounds [−1, 3] (scale 2, bias 1); the last row's ρ beyond the clamp.
        let spec = RunSpec { hidden: vec![8], ..RunSpec::default() };
        let sac = Sac::new(&spec, 3, ActionBounds { low: vec![-1.0], high: vec![3.0] }, &mut rng::seeded(2)).unwrap();
        let out = [0.3f32, -0.5, -1.2, 0.1, 2.5, 4.0];
        let xi = [0.7f32, -1.1, 0.4];
        let draws = sac.draw(&out, &xi);
        let (mean, rho) = (Tensor::from_slice(&[0.3f32, -1.2, 2.5]).view([3, 1]), [-0.5f32, 0.1, 4.0]);
        let log_std = Tensor::from_slice(&rho).view([3, 1]).clamp(LOG_STD_MIN, LOG_STD_MAX);
        let xi_t = Tensor::from_slice(&xi).view([3, 1]);
        let u = &mean + log_std.exp() * &xi_t;
        let action = nets::to_vec(&(u.tanh() * nets::row(&sac.scale) + nets::row(&sac.bias)));
        let log_prob = nets::to_vec(&squashed_log_prob(&xi_t, &log_std, &u, &nets::row(&sac.scale).log()));
        for i in 0..3 {
            assert!((draws.actions[i] - action[i]).abs() < 1e-6, "ã {} vs {}", draws.actions[i], action[i]);
            assert!(
                (draws.log_probs[i] - f64::from(log_prob[i])).abs() < 1e-5,
                "log π {} vs {}",
                draws.log_probs[i],
                log_prob[i]
            );
            assert!(draws.actions[i] > -1.0 && draws.actions[i] < 3.0);
        }
    }

    #[test]
    fn the_written_out_policy_gradient_is_autograds() {
        // log σ inside its clamp, then pushed beyond it (no gradient to ρ there).
        for rho_bias in [None, Some(5.0)] {
            let sac = agent(&RunSpec { hidden: vec![16, 16], ..RunSpec::default() });
            if let Some(b) = rho_bias {
                tch::no_grad(|| {
                    let _ = sac.actor.layers().last().unwrap().bias.get(1).fill_(b);
                });
            }
            let batch = fixed_batch();
            let s = nets::matrix(&batch.obs, 3);
            let xi = [0.3f32, -1.2, 2.0];
            let alpha = 0.7;

            // Autograd through the whole expression.
            let pi = sample(&sac, &s, &Tensor::from_slice(&xi).view([3, 1]));
            let loss = (&pi.log_prob * alpha - sac.critic.min_q_frozen(&s, &pi.action)).mean(None);
            loss.backward();
            let expected: Vec<f32> = sac.actor.parameters().iter().flat_map(|p| nets::to_vec(&p.grad())).collect();
            let step = sac.policy_step(&batch.obs, &sac.actor.trace(batch.obs.clone(), 3), &xi, alpha);
            assert!(
                (step.loss - loss.double_value(&[])).abs() < 1e-5,
                "J_π {} vs {}",
                step.loss,
                loss.double_value(&[])
            );
            for (l, e) in step.log_probs.iter().zip(nets::to_vec(&pi.log_prob)) {
                assert!((l - f64::from(e)).abs() < 1e-4, "log π {l} vs {e}");
            }
            let got = step.grads.concat();
            let largest = expected.iter().fold(0.0f32, |m, g| m.max(g.abs()));
            assert!(largest > 1e-3, "a gradient to compare");
            for (g, e) in got.iter().zip(&expected) {
                assert!((g - e).abs() <= 1e-5 * largest.max(1.0), "∇J_π {g} vs autograd {e} (ρ bias {rho_bias:?})");
            }
        }
    }

    #[test]
    fn losses_match_the_equations_on_a_hand_made_batch() {
        // lr 0 everywhere: networks and α stay as they were, so they can be read afterwards.
        let spec = RunSpec {
            algorithm: Algorithm::SacAutotune,
            hidden: vec![5, 4],
            actor_lr: 0.0,
            critic_lr: 0.0,
            alpha_lr: 0.0,
            alpha: 0.3,
            discount: 0.95,
            ..RunSpec::default()
        };
        let mut sac = agent(&spec);
        let batch = fixed_batch();
        let mut update = Update::default();
        // The update draws ξ' (next actions) then ξ (policy actions) from this generator.
        sac.update(&batch, &mut rng::seeded(42), &mut update);
        let mut draws = rng::seeded(42);
        let xi_next = nets::standard_normal_values(3, &mut draws);
        let xi = nets::standard_normal_values(3, &mut draws);

        let actor = layers(&sac.actor);
        let (q1, q2) = (twin_layers(&sac.critic, 0), twin_layers(&sac.critic, 1));
        let (q1_t, q2_t) = (twin_layers(&sac.critic_target, 0), twin_layers(&sac.critic_target, 1));
        let q = |net: &Layers, s: &[f64], a: f64| forward(net, &[s[0], s[1], s[2], a])[0];
        // (action, log π) of the policy at s with noise ξ.
        let sample = |s: &[f64], xi: f64| {
            let out = forward(&actor, s);
            let log_std = out[1].clamp(-20.0, 2.0);
            (2.0 * (out[0] + log_std.exp() * xi).tanh(), log_prob_by_hand(out[0], log_std, xi))
        };
        let alpha = 0.3f64;
        let (mut critic_loss, mut actor_loss, mut entropy) = (0.0, 0.0, 0.0);
        for i in 0..3 {
            let (s, s2) = (row(&batch.obs, 3, i), row(&batch.next_obs, 3, i));
            let (a2, logp2) = sample(&s2, f64::from(xi_next[i]));
            let y = f64::from(batch.rewards[i])
                + 0.95 * (1.0 - f64::from(batch.dones[i])) * (q(&q1_t, &s2, a2).min(q(&q2_t, &s2, a2)) - alpha * logp2);
            let a = f64::from(batch.actions[i]);
            let w = f64::from(batch.weights[i]);
            critic_loss += 0.5 * w * (q(&q1, &s, a) - y).powi(2) / 3.0 + 0.5 * w * (q(&q2, &s, a) - y).powi(2) / 3.0;
            let (a_pi, logp) = sample(&s, f64::from(xi[i]));
            actor_loss += (alpha * logp - q(&q1, &s, a_pi).min(q(&q2, &s, a_pi))) / 3.0;
            entropy -= logp / 3.0;
        }
        let got: Vec<f64> = update.metrics.iter().map(|m| m.unwrap()).collect();
        assert!((got[0] - critic_loss).abs() < 1e-4, "critic loss {} vs {critic_loss}", got[0]);
        assert!((got[1] - actor_loss).abs() < 1e-4, "actor loss {} vs {actor_loss}", got[1]);
        assert!((got[2] - alpha).abs() < 1e-6, "α {}", got[2]);
        assert!((got[3] - entropy).abs() < 1e-4, "entropy {} vs {entropy}", got[3]);
    }

    #[test]
    fn alpha_gradient_matches_finite_differences() {
        let log_prob = Tensor::from_slice(&[-0.7f32, 0.4, -2.1, 1.3]).view([4, 1]);
        let target_entropy = -1.0;
        let log_alpha = Tensor::from_slice(&[0.2f32.ln()]).set_requires_grad(true);
        alpha_loss(&log_alpha, &log_prob, target_entropy).backward();
        let grad = log_alpha.grad().double_value(&[0]);
        let h = 1e-3;
        let at = |x: f64| alpha_loss(&Tensor::from_slice(&[x as f32]), &log_prob, target_entropy).double_value(&[]);
        let x = 0.2f64.ln();
        let fd = (at(x + h) - at(x - h)) / (2.0 * h);
        assert!((grad - fd).abs() < 1e-3, "autograd {grad} vs finite difference {fd}");
        // By hand: dJ/dlog α = −mean(log π + target) = −(−0.7 + 0.4 − 2.1 + 1.3)/4 + 1 = 1.275.
        assert!((grad - 1.275).abs() < 1e-5, "{grad}");
        // The written-out gradient the update steps with is autograd's.
        let log_probs: Vec<f64> = nets::to_vec(&log_prob).into_iter().map(f64::from).collect();
        let written_out = alpha_grad(&log_probs, target_entropy);
        assert!((f64::from(written_out[0]) - grad).abs() < 1e-6, "{written_out:?} vs {grad}");
    }

    #[test]
    fn one_autotune_step_moves_entropy_toward_the_target() {
        // If the policy's entropy is above the target, α must fall (less entropy bonus);
        // below the target, α must rise. Same batch, same policy, two targets.
        let batch = fixed_batch();
        for (target_entropy, alpha_should_rise) in [(-10.0, false), (10.0, true)] {
            let spec = RunSpec {
                algorithm: Algorithm::SacAutotune,
                hidden: vec![8],
                alpha_lr: 0.1,
                target_entropy: Some(target_entropy),
                ..RunSpec::default()
            };
            let mut sac = agent(&spec);
            let before = sac.alpha();
            let mut update = Update::default();
            sac.update(&batch, &mut rng::seeded(3), &mut update);
            let entropy = update.metrics[3].unwrap();
            assert!(entropy.is_finite() && entropy > -10.0 && entropy < 10.0, "entropy {entropy} between the targets");
            let after = sac.alpha();
            assert_eq!(
                after > before,
                alpha_should_rise,
                "target {target_entropy}: α {before} → {after}, entropy {entropy}"
            );
        }
    }

    #[test]
    fn fixed_alpha_never_moves_and_tests_act_with_the_mean() {
        let spec = RunSpec { algorithm: Algorithm::Sac, hidden: vec![8], alpha: 0.2, ..RunSpec::default() };
        let mut sac = agent(&spec);
        let batch = fixed_batch();
        let mut update = Update::default();
        for _ in 0..5 {
            sac.update(&batch, &mut rng::seeded(3), &mut update);
        }
        assert!((sac.alpha() - 0.2).abs() < 1e-7);
        let obs = [0.1f32, -0.2, 0.3];
        let out = forward(&layers(&sac.actor), &[0.1, -0.2, 0.3]);
        assert!((f64::from(sac.act(&obs)[0]) - 2.0 * out[0].tanh()).abs() < 1e-5);
    }
}
