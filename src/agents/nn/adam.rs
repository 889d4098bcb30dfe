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
//! gradients by hand (written-out backward passes, no autograd) into a buffer
//! laid out as the parameters, and [`Adam::step`] loops over the two.

use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};

/// β₁, β₂, ε: PyTorch's defaults (and the study's).
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

/// Adam's state for one parameter buffer: the first and second moment
/// estimates m, v (laid out as the parameters) and the step count.
#[derive(Debug, Clone)]
pub struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    /// Learning rate.
    lr: f64,
    /// L2 penalty λ added to the gradient.
    weight_decay: f64,
    /// Steps taken (t).
    step: i32,
}

impl Adam {
    /// Adam for a buffer of `len` parameters.
    pub fn new(len: usize, lr: f64, weight_decay: f64) -> Self {
        Adam { m: vec![0.0; len], v: vec![0.0; len], lr, weight_decay, step: 0 }
    }

    /// Steps at learning rate `lr` from now on (the moments are kept).
    pub fn set_lr(&mut self, lr: f64) {
        self.lr = lr;
    }

    /// One step of the parameters `theta` with their gradient `grad` (the same
    /// layout), one pass over the buffers.
    pub fn step(&mut self, theta: &mut [f32], grad: &[f32]) {
        assert!(theta.len() == self.m.len() && grad.len() == self.m.len(), "Adam steps the buffer it was made for");
        self.step += 1;
        let bias1 = 1.0 - crate::math::powi(BETA1, self.step);
        let bias2 = 1.0 - crate::math::powi(BETA2, self.step);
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
        constants.update(theta, grad, &mut self.m, &mut self.v);
    }
}

/// The moments and the step count (the parameters are saved with their networks).
impl Persist for Adam {
    fn save(&self, w: &mut StateWriter) {
        w.section("adam");
        w.u64(self.step as u64);
        w.f32s(&self.m);
        w.f32s(&self.v);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.section("adam")?;
        self.step = i32::try_from(r.u64()?).map_err(|_| Corrupt("Adam step count out of range".into()))?;
        r.f32s_into("Adam m", &mut self.m)?;
        r.f32s_into("Adam v", &mut self.v)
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
    /// The element-wise update of one tensor: the loop below, compiled for
    /// 256-bit vectors where the CPU has them (AVX), else for SSE2. The same
    /// correctly rounded operations either way (no fused multiply-add), so the
    /// same bits.
    fn update(&self, theta: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked on the line above).
            return unsafe { self.update_avx(theta, g, m, v) };
        }
        self.update_portable(theta, g, m, v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn update_avx(&self, theta: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
        self.update_portable(theta, g, m, v)
    }

    #[inline(always)]
    fn update_portable(&self, theta: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32]) {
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
    use crate::agents::nn::reference::to_vec;
    use tch::nn::{OptimizerConfig, VarStore};
    use tch::Tensor;

    /// A least-squares problem with two parameter tensors (one of odd size).
    fn problem() -> (VarStore, Tensor, Tensor, Tensor) {
        let vs = VarStore::new(tch::Device::Cpu);
        let w = vs.root().var_copy("w", &Tensor::from_slice(&[0.5f32, -1.0, 2.0, 0.1, -0.3, 0.7]).view([3, 2]));
        let b = vs.root().var_copy("b", &Tensor::from_slice(&[0.2f32, -0.4, 0.05]));
        let x = Tensor::from_slice(&[1.0f32, 2.0, -1.0, 0.5, 3.0, -2.0, 0.0, 1.0]).view([4, 2]);
        (vs, w, b, x)
    }

    fn loss(w: &Tensor, b: &Tensor, x: &Tensor) -> Tensor {
        (x.linear(w, Some(b)) - 1.0).square().mean(None)
    }

    /// ∇loss for (w, b) by autograd at the parameters `theta` (w then b), in one buffer.
    fn gradient(theta: &[f32], x: &Tensor) -> Vec<f32> {
        let w = Tensor::from_slice(&theta[..6]).view([3, 2]).set_requires_grad(true);
        let b = Tensor::from_slice(&theta[6..]).set_requires_grad(true);
        loss(&w, &b, x).backward();
        [to_vec(&w.grad()), to_vec(&b.grad())].concat()
    }

    #[test]
    fn matches_libtorch_adam_step_for_step() {
        for weight_decay in [0.0, 0.01] {
            let (theirs_vs, w, b, x) = problem();
            let mut theta = [to_vec(&w), to_vec(&b)].concat();
            let mut ours = Adam::new(theta.len(), 0.05, weight_decay);
            let mut theirs = tch::nn::Adam { wd: weight_decay, ..Default::default() }.build(&theirs_vs, 0.05).unwrap();
            let initial = loss(&w, &b, &x).double_value(&[]);
            for step in 1..=50 {
                let grad = gradient(&theta, &x);
                ours.step(&mut theta, &grad);
                theirs.backward_step(&loss(&w, &b, &x));
                let expected = [to_vec(&w), to_vec(&b)].concat();
                for (p, q) in theta.iter().zip(&expected) {
                    assert!(
                        (p - q).abs() <= 1e-6 * q.abs().max(1.0),
                        "step {step}, λ {weight_decay}: {theta:?} vs {expected:?}"
                    );
                }
            }
            let last = tch::no_grad(|| loss(&w, &b, &x).double_value(&[]));
            assert!(last < 0.1 * initial, "Adam descends: {initial} → {last}");
        }
    }

    #[test]
    fn first_step_moves_every_parameter_by_lr_against_its_gradient_sign() {
        // At t = 1, m̂ = g and v̂ = g², so the step is lr · g / (|g| + ε) ≈ lr · sign(g).
        let (_vs, w, b, x) = problem();
        let mut theta = [to_vec(&w), to_vec(&b)].concat();
        let before = theta.clone();
        let grad = gradient(&theta, &x);
        Adam::new(theta.len(), 0.01, 0.0).step(&mut theta, &grad);
        for ((p0, p1), g) in before.iter().zip(&theta).zip(&grad) {
            assert!((p0 - p1 - 0.01 * g.signum()).abs() < 1e-6, "{p0} → {p1} with gradient {g}");
        }
    }
}
