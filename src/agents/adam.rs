//! Adam — Kingma & Ba 2015, Algorithm 1, with PyTorch's placement of ε and
//! its L2 `weight_decay` (added to the gradient, not AdamW's decoupled decay):
//!
//!   g ← ∇θ + λθ
//!   m ← β₁m + (1 − β₁)g
//!   v ← β₂v + (1 − β₂)g²
//!   θ ← θ − (lr / (1 − β₁ᵗ)) · m / (√v / √(1 − β₂ᵗ) + ε)
//!
//! One fused pass over each parameter tensor's memory, done in Rust: libtorch's
//! Adam issues about eight element-wise ops per tensor (each a dispatcher
//! round trip and a full pass over memory, two of them allocating), which at
//! small batches cost as much as the matmuls. The agents compute their
//! gradients by hand (written-out backward passes, no autograd) and hand them
//! to [`Adam::step_with`] as plain numbers.

use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use tch::{Kind, Tensor};

/// β₁, β₂, ε: PyTorch's defaults (and the study's).
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

/// An Adam optimiser over a fixed set of parameter tensors.
pub struct Adam {
    params: Vec<Moments>,
    /// Learning rate.
    lr: f64,
    /// L2 penalty λ added to the gradient.
    weight_decay: f64,
    /// Steps taken (t).
    step: i32,
}

/// A parameter and its first and second moment estimates m, v.
struct Moments {
    param: Tensor,
    m: Vec<f32>,
    v: Vec<f32>,
}

impl Adam {
    /// Adam over `params`, in this order (the order [`step_with`](Self::step_with) takes gradients in).
    pub fn over(params: Vec<Tensor>, lr: f64, weight_decay: f64) -> Self {
        let params = params
            .into_iter()
            .map(|param| {
                assert!(
                    param.kind() == Kind::Float && param.device() == tch::Device::Cpu && param.is_contiguous(),
                    "Adam updates contiguous CPU f32 parameters"
                );
                let n = param.numel();
                Moments { param, m: vec![0.0; n], v: vec![0.0; n] }
            })
            .collect();
        Adam { params, lr, weight_decay, step: 0 }
    }

    /// One step with the gradients, one per parameter in the order given to
    /// [`over`](Self::over), each with its parameter's values in its (row-major)
    /// order; an empty one leaves its parameter alone, as PyTorch does without a
    /// gradient. They are only read: each update computes fresh gradients.
    pub fn step_with(&mut self, grads: &[Vec<f32>]) {
        assert_eq!(grads.len(), self.params.len(), "one gradient per parameter");
        self.step += 1;
        let bias1 = 1.0 - BETA1.powi(self.step);
        let bias2 = 1.0 - BETA2.powi(self.step);
        let constants = Constants {
            beta1: BETA1 as f32,
            beta2: BETA2 as f32,
            // 1 − β in f64 first: 1 − 0.999f32 is 1.3·10⁻⁵ off in relative terms.
            one_minus_beta1: (1.0 - BETA1) as f32,
            one_minus_beta2: (1.0 - BETA2) as f32,
            step_size: (self.lr / bias1) as f32,
            inv_sqrt_bias2: (1.0 / bias2.sqrt()) as f32,
            eps: EPS as f32,
            weight_decay: self.weight_decay as f32,
        };
        for (Moments { param, m, v }, grad) in self.params.iter_mut().zip(grads) {
            if grad.is_empty() {
                continue;
            }
            let n = m.len();
            assert_eq!(grad.len(), n, "a gradient has its parameter's size");
            // SAFETY: `param` is a contiguous CPU f32 tensor of n elements (checked in
            // `over`), owned by this agent and not in use by anything else while it
            // steps (the networks read their parameters only inside their own calls).
            let theta = unsafe { std::slice::from_raw_parts_mut(param.data_ptr() as *mut f32, n) };
            constants.update(theta, grad, m, v);
        }
    }
}

/// The moments and the step count (the parameters are saved with their networks).
impl Persist for Adam {
    fn save(&self, w: &mut StateWriter) {
        w.section("adam");
        w.u64(self.step as u64);
        for Moments { m, v, .. } in &self.params {
            w.f32s(m);
            w.f32s(v);
        }
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.section("adam")?;
        self.step = i32::try_from(r.u64()?).map_err(|_| Corrupt("Adam step count out of range".into()))?;
        for Moments { m, v, .. } in &mut self.params {
            r.f32s_into("Adam m", m)?;
            r.f32s_into("Adam v", v)?;
        }
        Ok(())
    }
}

/// The per-step scalars of the update, in f32.
struct Constants {
    beta1: f32,
    beta2: f32,
    one_minus_beta1: f32,
    one_minus_beta2: f32,
    step_size: f32,
    inv_sqrt_bias2: f32,
    eps: f32,
    weight_decay: f32,
}

impl Constants {
    /// The element-wise update of one tensor (a loop the compiler vectorises).
    fn update(&self, theta: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        let Constants { beta1, beta2, one_minus_beta1, one_minus_beta2, step_size, inv_sqrt_bias2, eps, weight_decay } =
            *self;
        for (((theta, g), m), v) in theta.iter_mut().zip(g.iter()).zip(m.iter_mut()).zip(v.iter_mut()) {
            let grad = *g + weight_decay * *theta;
            *m = beta1 * *m + one_minus_beta1 * grad;
            *v = beta2 * *v + one_minus_beta2 * grad * grad;
            *theta -= step_size * *m / (v.sqrt() * inv_sqrt_bias2 + eps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agents::nets;
    use tch::nn::{OptimizerConfig, VarStore};

    /// A least-squares problem with two parameter tensors (one of odd size).
    fn problem() -> (VarStore, Tensor, Tensor, Tensor) {
        let vs = nets::var_store();
        let w = vs.root().var_copy("w", &Tensor::from_slice(&[0.5f32, -1.0, 2.0, 0.1, -0.3, 0.7]).view([3, 2]));
        let b = vs.root().var_copy("b", &Tensor::from_slice(&[0.2f32, -0.4, 0.05]));
        let x = Tensor::from_slice(&[1.0f32, 2.0, -1.0, 0.5, 3.0, -2.0, 0.0, 1.0]).view([4, 2]);
        (vs, w, b, x)
    }

    fn loss(w: &Tensor, b: &Tensor, x: &Tensor) -> Tensor {
        (x.linear(w, Some(b)) - 1.0).square().mean(None)
    }

    /// ∇loss for (w, b) by autograd, the variables' `.grad` left untouched.
    fn gradients(w: &Tensor, b: &Tensor, x: &Tensor) -> [Vec<f32>; 2] {
        let (w, b) = (w.detach().set_requires_grad(true), b.detach().set_requires_grad(true));
        loss(&w, &b, x).backward();
        [nets::to_vec(&w.grad()), nets::to_vec(&b.grad())]
    }

    #[test]
    fn matches_libtorch_adam_step_for_step() {
        for weight_decay in [0.0, 0.01] {
            let (_ours_vs, w1, b1, x) = problem();
            let (theirs_vs, w2, b2, _) = problem();
            let mut ours = Adam::over(vec![w1.shallow_clone(), b1.shallow_clone()], 0.05, weight_decay);
            let mut theirs = tch::nn::Adam { wd: weight_decay, ..Default::default() }.build(&theirs_vs, 0.05).unwrap();
            let initial = loss(&w1, &b1, &x).double_value(&[]);
            for step in 1..=50 {
                ours.step_with(&gradients(&w1, &b1, &x));
                theirs.backward_step(&loss(&w2, &b2, &x));
                for (a, b) in [(&w1, &w2), (&b1, &b2)] {
                    let (a, b) = (nets::to_vec(a), nets::to_vec(b));
                    for (p, q) in a.iter().zip(&b) {
                        assert!(
                            (p - q).abs() <= 1e-6 * q.abs().max(1.0),
                            "step {step}, λ {weight_decay}: {a:?} vs {b:?}"
                        );
                    }
                }
            }
            let last = tch::no_grad(|| loss(&w1, &b1, &x).double_value(&[]));
            assert!(last < 0.1 * initial, "Adam descends: {initial} → {last}");
        }
    }

    #[test]
    fn first_step_moves_every_parameter_by_lr_against_its_gradient_sign() {
        // At t = 1, m̂ = g and v̂ = g², so the step is lr · g / (|g| + ε) ≈ lr · sign(g).
        let (_vs, w, b, x) = problem();
        let before: Vec<f32> = nets::to_vec(&w).into_iter().chain(nets::to_vec(&b)).collect();
        let grads = gradients(&w, &b, &x);
        let grad: Vec<f32> = grads.concat();
        let mut adam = Adam::over(vec![w.shallow_clone(), b.shallow_clone()], 0.01, 0.0);
        adam.step_with(&grads);
        let after: Vec<f32> = nets::to_vec(&w).into_iter().chain(nets::to_vec(&b)).collect();
        for ((p0, p1), g) in before.iter().zip(&after).zip(&grad) {
            assert!((p0 - p1 - 0.01 * g.signum()).abs() < 1e-6, "{p0} → {p1} with gradient {g}");
        }
        // An empty gradient leaves its parameter alone.
        let [_, b_grad] = gradients(&w, &b, &x);
        adam.step_with(&[Vec::new(), b_grad]);
        assert_eq!(nets::to_vec(&w), after[..6]);
        assert_ne!(nets::to_vec(&b), after[6..]);
    }
}
