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
//! squashed Gaussian's derivatives in closed form
//! ([`squashed_gaussian::policy_output_grad`]), and one backward pass through
//! the actor alone. ∇J_Q is written out too ([`Critic::backward`]). Both run
//! on the networks' own buffers; unit tests compare them with autograd of the
//! same expressions. `critics` (default 2) sets the size of the ensemble.
//!
//! [`Critic::backward`]: super::nn::Critic::backward
//! [`Critic::min_q_and_action_grad`]: super::nn::Critic::min_q_and_action_grad
//!
//! Test phases act with the mean action tanh(μ(s)).

use super::actor_critic::{ActorCritic, Shape};
use super::nn::losses::CriticError;
use super::nn::squashed_gaussian::{self, Draws};
use super::nn::{default_bound, Adam, Buffer, MinWork, Pass};
use super::noise;
use super::{ActionBounds, Agent, Update};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::math;
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::{Algorithm, RunSpec};

/// A SAC agent, with fixed or learned temperature.
pub struct Sac {
    pub(super) nets: ActorCritic,
    /// log α: trained by `alpha_opt` with autotune, a constant otherwise.
    log_alpha: f32,
    alpha_opt: Option<Adam>,
    target_entropy: f64,
    act_dim: usize,
    discount: f64,
    tau: f64,
    target_update_interval: usize,
    updates: usize,
    work: Work,
}

/// The buffers of an update, reused from update to update.
#[derive(Default)]
struct Work {
    xi_next: Vec<f32>,
    xi: Vec<f32>,
    /// π's pass on s and s' (rows 0..n, then n..2n).
    pi: Pass,
    next: Draws,
    target: Pass,
    next_q: Vec<f32>,
    y: Vec<f32>,
    critic: Pass,
    error: CriticError,
    draws: Draws,
    min: MinWork,
    min_q: Vec<f32>,
    dq_da: Vec<f32>,
    grad_out: Buffer,
}

impl Sac {
    /// Builds the networks (drawn from `init_rng`) and optimisers of `spec`.
    pub fn new(spec: &RunSpec, obs_dim: usize, bounds: ActionBounds, init_rng: &mut Rng) -> Self {
        let act_dim = bounds.low.len();
        let last = *spec.hidden.last().expect("validated: hidden is not empty");
        let shape = Shape {
            actor_outputs_per_action: 2,
            critics: spec.critics(),
            critic_outputs: 1,
            final_bound: default_bound(last),
            actor_target: false,
            critic_bias: None,
        };
        Sac {
            nets: ActorCritic::new(spec, obs_dim, &bounds, shape, init_rng),
            log_alpha: math::ln(spec.alpha) as f32,
            alpha_opt: (spec.algorithm == Algorithm::SacAutotune).then(|| Adam::new(1, spec.alpha_lr, 0.0)),
            target_entropy: spec.target_entropy.unwrap_or(-(act_dim as f64)),
            act_dim,
            discount: spec.discount,
            tau: spec.soft_target_tau,
            target_update_interval: spec.target_update_interval,
            updates: 0,
            work: Work::default(),
        }
    }

    /// α = exp(log α), as a number (no gradient).
    fn alpha(&self) -> f64 {
        f64::from(math::exp_f32(self.log_alpha))
    }

    /// y = r + γ(1 − d)(min_i Q̄_i(s', a') − α log π(a'|s')) per transition
    /// into the work's `y`, a' ~ π(·|s') with ξ' given, from the actor's
    /// outputs on s' (rows n..2n of the work's π pass).
    fn target(&mut self, batch: &Batch, alpha: f64) {
        let n = batch.len();
        let w = &mut self.work;
        let on_s2 = &w.pi.output()[n * 2 * self.act_dim..];
        w.next.draw(on_s2, &w.xi_next, &self.nets.action);
        self.nets.critic.target().min_q(batch.critic_next_obs(), &w.next.actions, n, &mut w.target, &mut w.next_q);
        w.y.clear();
        w.y.extend((0..n).map(|i| {
            let soft_q = f64::from(w.next_q[i]) - alpha * w.next.log_probs[i];
            let not_done = 1.0 - f64::from(batch.dones[i]);
            (f64::from(batch.rewards[i]) + self.discount * not_done * soft_q) as f32
        }));
    }

    /// The policy step on observations `s` (the first n rows of the work's π
    /// pass) with ξ: writes ∇J_π into the actor's gradient and returns J_π =
    /// 1/N Σ (α log π(ã|s) − min_i Q_i(s, ã)); log π(ã|s) stays in the
    /// work's `draws`. ∂min Q/∂ã comes from [`Critic::min_q_and_action_grad`],
    /// ∂J/∂(μ, ρ) from [`squashed_gaussian::policy_output_grad`], then one
    /// backward pass through the actor.
    fn policy_step(&mut self, s: &[f32], alpha: f64) -> f64 {
        let n = s.len() / self.nets.obs_dim;
        let ActorCritic { actor, critic, action, .. } = &mut self.nets;
        let w = &mut self.work;
        let out = &w.pi.output()[..n * 2 * self.act_dim];
        w.draws.draw(out, &w.xi, action);
        critic.online.min_q_and_action_grad(
            s,
            &w.draws.actions,
            n,
            &mut w.critic,
            &mut w.min,
            &mut w.min_q,
            &mut w.dq_da,
        );
        squashed_gaussian::policy_output_grad(out, &w.xi, &w.dq_da, alpha, action, &mut w.grad_out);
        actor.online.backward(&mut w.pi, n, &w.grad_out, &mut actor.grad);
        w.draws.log_probs.iter().zip(&w.min_q).map(|(l, q)| alpha * l - f64::from(*q)).sum::<f64>() / n as f64
    }
}

/// J(α) = −mean(log α · (log π + target_entropy)), the bracket held constant
/// (the autograd form [`alpha_grad`] is checked against).
#[cfg(test)]
fn alpha_loss(log_alpha: &tch::Tensor, log_prob: &tch::Tensor, target_entropy: f64) -> tch::Tensor {
    -(log_alpha * (log_prob.detach() + target_entropy)).mean(None)
}

/// ∂J(α)/∂log α = Σ −1/N (log π + target_entropy), in f32 as autograd
/// computes it for [`alpha_loss`].
fn alpha_grad(log_probs: &[f64], target_entropy: f64) -> f32 {
    let per_sample = -1.0f32 / log_probs.len() as f32;
    log_probs.iter().map(|&l| per_sample * (l as f32 + target_entropy as f32)).fold(0.0, |s, x| s + x)
}

/// Networks, target critics and log α, the optimisers, the update count (the
/// target interval's phase).
impl Persist for Sac {
    fn save(&self, w: &mut StateWriter) {
        self.nets.save(w);
        w.section("sac");
        w.f32s(&[self.log_alpha]);
        if let Some(opt) = &self.alpha_opt {
            opt.save(w);
        }
        w.u64(self.updates as u64);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.nets.restore(r)?;
        r.section("sac")?;
        let mut log_alpha = [0.0f32];
        r.f32s_into("log α", &mut log_alpha)?;
        self.log_alpha = log_alpha[0];
        if let Some(opt) = &mut self.alpha_opt {
            opt.restore(r)?;
        }
        self.updates = r.usize()?;
        Ok(())
    }
}

impl Agent for Sac {
    fn metric_names(&self) -> &'static [&'static str] {
        &["critic_loss", "actor_loss", "alpha", "entropy"]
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
        if let Some(opt) = &mut self.alpha_opt {
            opt.set_lr(spec.alpha_lr);
        }
        // SAC's fixed α is a setting; SAC-autotune's is learnt state.
        if spec.algorithm == Algorithm::Sac {
            self.log_alpha = math::ln(spec.alpha) as f32;
        }
    }

    fn start_episode(&mut self) {}

    fn explore(&mut self, obs: &[f32], _actor: usize, _episode: usize, rng: &mut Rng) -> Vec<f32> {
        let mut xi = Vec::new();
        noise::standard_normal(self.act_dim, rng, &mut xi);
        let mut pass = Pass::default();
        pass.set_input(obs, 1);
        self.nets.actor.online.forward(&mut pass, 1);
        let mut draws = Draws::default();
        draws.draw(pass.output(), &xi, &self.nets.action);
        draws.actions
    }

    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update) {
        let (s, n) = (&batch.obs, batch.len());
        noise::standard_normal(n * self.act_dim, rng, &mut self.work.xi_next);
        noise::standard_normal(n * self.act_dim, rng, &mut self.work.xi);
        let alpha = self.alpha();
        // π on s and on s' in one pass (rows 0..n, then n..2n): the actor does not change
        // before the policy step, and at small batches a layer costs about the same for
        // 2n rows as for n (its weights are read once).
        self.work.pi.set_input_concat(s, &batch.next_obs, 2 * n);
        self.nets.actor.online.forward(&mut self.work.pi, 1);

        // Critics: J_Q = Σ_i ½ mean(w (Q_i(s, a) − y)²).
        self.target(batch, alpha);
        let w = &mut self.work;
        self.nets.critic.fit(batch, &w.y, 0.5, &mut w.critic, &mut w.error, self.nets.state_grad.as_mut());

        // Policy: J_π = mean(α log π(ã|s) − min_i Q_i(s, ã)), through the actor only.
        let pi_loss = self.policy_step(s, alpha);
        self.nets.actor.step();
        let log_probs = &self.work.draws.log_probs;

        // Temperature (autotune): J(α) = −mean(log α (log π + target_entropy)).
        if let Some(opt) = &mut self.alpha_opt {
            let mut log_alpha = [self.log_alpha];
            opt.step(&mut log_alpha, &[alpha_grad(log_probs, self.target_entropy)]);
            self.log_alpha = log_alpha[0];
        }

        self.updates += 1;
        if self.updates % self.target_update_interval == 0 {
            self.nets.critic.soft_update(self.tau);
        }

        let entropy = -log_probs.iter().sum::<f64>() / n as f64;
        self.work.error.mean_abs_over_members(n, &mut out.td_errors);
        out.metrics.clear();
        out.metrics.extend([Some(self.work.error.loss), Some(pi_loss), Some(alpha), Some(entropy)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::nn::reference::{
        matrix, row as tensor_row, squashed_log_prob, squashed_sample, standard_normal_values, to_vec, Sample,
        TorchCritic, TorchMlp,
    };
    use crate::agents::nn::squashed_gaussian::{LOG_STD_MAX, LOG_STD_MIN};
    use crate::agents::testing::{critic_layers, fixed_batch, forward, layers, row, Layers};
    use crate::rng;
    use tch::{Kind, Tensor};

    fn agent(spec: &RunSpec) -> Sac {
        Sac::new(spec, 3, ActionBounds { low: vec![-2.0], high: vec![2.0] }, &mut rng::seeded(1))
    }

    /// ã ~ π(·|s) with the given ξ in libtorch ops (autograd can go through
    /// it): the independent form [`Draws::draw`] and the policy step are checked against.
    fn sample(sac: &Sac, actor: &TorchMlp, s: &Tensor, xi: &Tensor) -> Sample {
        squashed_sample(&actor.forward(s, 0), xi, &sac.nets.action)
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
        let total: f64 = to_vec(&logp).iter().map(|&l| f64::from(l).exp() * h).sum();
        assert!((total - 1.0).abs() < 1e-3, "∫ p(a) da = {total}");
        // And pointwise against the closed form.
        for (k, &l) in to_vec(&logp).iter().enumerate().step_by(9973) {
            let expected = log_prob_by_hand(mean, log_std, f64::from(xi[k]));
            assert!((f64::from(l) - expected).abs() < 1e-3 * expected.abs().max(1.0), "a = {}", a[k]);
        }
    }

    #[test]
    fn draws_are_the_squashed_gaussian_in_tensor_ops() {
        // Bounds [−1, 3] (scale 2, bias 1); the last row's ρ beyond the clamp.
        let spec = RunSpec { hidden: vec![8], ..RunSpec::default() };
        let sac = Sac::new(&spec, 3, ActionBounds { low: vec![-1.0], high: vec![3.0] }, &mut rng::seeded(2));
        let out = [0.3f32, -0.5, -1.2, 0.1, 2.5, 4.0];
        let xi = [0.7f32, -1.1, 0.4];
        let mut draws = Draws::default();
        draws.draw(&out, &xi, &sac.nets.action);
        let (mean, rho) = (Tensor::from_slice(&[0.3f32, -1.2, 2.5]).view([3, 1]), [-0.5f32, 0.1, 4.0]);
        let log_std = Tensor::from_slice(&rho).view([3, 1]).clamp(LOG_STD_MIN, LOG_STD_MAX);
        let xi_t = Tensor::from_slice(&xi).view([3, 1]);
        let u = &mean + log_std.exp() * &xi_t;
        let scale = tensor_row(&sac.nets.action.action_scale);
        let action = to_vec(&(u.tanh() * &scale + tensor_row(&sac.nets.action.action_bias)));
        let log_prob = to_vec(&squashed_log_prob(&xi_t, &log_std, &u, &scale.log()));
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
            let mut sac = agent(&RunSpec { hidden: vec![16, 16], ..RunSpec::default() });
            if let Some(b) = rho_bias {
                let actor = &mut sac.nets.actor.online;
                let rho_bias_at = actor.layers().last().unwrap().bias_at + 1;
                actor.params_mut()[rho_bias_at] = b;
            }
            let batch = fixed_batch();
            let s = matrix(&batch.obs, 3);
            let xi = [0.3f32, -1.2, 2.0];
            let alpha = 0.7;

            // Autograd through the whole expression.
            let torch_actor = TorchMlp::of(&sac.nets.actor.online, true);
            let pi = sample(&sac, &torch_actor, &s, &Tensor::from_slice(&xi).view([3, 1]));
            let critic = TorchCritic::of(&sac.nets.critic.online, false);
            let loss = (&pi.log_prob * alpha - critic.min_q(&s, &pi.action)).mean(None);
            loss.backward();
            let expected = torch_actor.grads();
            sac.work.pi.set_input(&batch.obs, 3);
            sac.nets.actor.online.forward(&mut sac.work.pi, 1);
            sac.work.xi = xi.to_vec();
            let got_loss = sac.policy_step(&batch.obs, alpha);
            assert!((got_loss - loss.double_value(&[])).abs() < 1e-5, "J_π {} vs {}", got_loss, loss.double_value(&[]));
            for (l, e) in sac.work.draws.log_probs.iter().zip(to_vec(&pi.log_prob)) {
                assert!((l - f64::from(e)).abs() < 1e-4, "log π {l} vs {e}");
            }
            let got = &sac.nets.actor.grad;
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
        let xi_next = standard_normal_values(3, &mut draws);
        let xi = standard_normal_values(3, &mut draws);

        let actor = layers(&sac.nets.actor.online);
        let (critic, critic_t) = (&sac.nets.critic.online, sac.nets.critic.target());
        let (q1, q2) = (critic_layers(critic, 0), critic_layers(critic, 1));
        let (q1_t, q2_t) = (critic_layers(critic_t, 0), critic_layers(critic_t, 1));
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
        let log_probs: Vec<f64> = to_vec(&log_prob).into_iter().map(f64::from).collect();
        let written_out = alpha_grad(&log_probs, target_entropy);
        assert!((f64::from(written_out) - grad).abs() < 1e-6, "{written_out} vs {grad}");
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
        let out = forward(&layers(&sac.nets.actor.online), &[0.1, -0.2, 0.3]);
        assert!((f64::from(sac.act(&obs)[0]) - 2.0 * out[0].tanh()).abs() < 1e-5);
    }
}
