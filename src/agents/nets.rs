//! Networks shared by the agents: multilayer perceptrons whose parameters are
//! drawn from the run's generator (never libtorch's global one), twin
//! critics, target-network soft updates, and helpers.
//!
//! The parameters are libtorch variables (so the reference forms in the unit
//! tests can run autograd through them), but an update evaluates and
//! differentiates the networks on plain row-major `f32` buffers: every matrix
//! product is one BLAS call ([`gemm`], the kernel libtorch itself calls), every
//! bias, ReLU and mask a loop. The backward passes are written out (∂L/∂W = gᵀh,
//! ∂L/∂b = Σ_rows g, g ← (g W) ⊙ 1[h > 0]) and checked against autograd.

use super::blas::gemm;
use crate::checkpoint::{Corrupt, StateReader, StateWriter};
use crate::rng::Rng;
use rand::Rng as _;
use tch::nn::{self, VarStore};
use tch::{Device, Kind, Tensor};

/// The values of a contiguous CPU f32 tensor (a parameter: checked where
/// each is made), read in place.
fn values(t: &Tensor, numel: usize) -> &[f32] {
    // SAFETY: `t` holds `numel` contiguous f32s on the CPU. Parameters are written
    // only by the agent's optimisers and soft updates, between network calls, never
    // while a slice from here is alive (each network call's borrows end with it);
    // other tensors are not written while borrowed here.
    unsafe { std::slice::from_raw_parts(t.data_ptr() as *const f32, numel) }
}

/// A parameter made from `value`, as a variable `name` of `path`.
fn parameter(path: &nn::Path, name: &str, value: &Tensor) -> Tensor {
    let t = path.var_copy(name, value);
    assert!(t.kind() == Kind::Float && t.device() == Device::Cpu && t.is_contiguous(), "contiguous CPU f32 parameters");
    t
}

/// A fully connected layer y = x Wᵀ + b.
#[derive(Debug)]
pub struct Linear {
    /// Weight W, out × in.
    pub weight: Tensor,
    /// Bias b, out.
    pub bias: Tensor,
    inputs: usize,
    outputs: usize,
}

impl Linear {
    /// A layer whose weight and bias are drawn from U(−bound, bound).
    fn new(path: &nn::Path, name: &str, inputs: usize, outputs: usize, bound: f64, rng: &mut Rng) -> Self {
        let mut uniform = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-bound..bound) as f32).collect() };
        let w = Tensor::from_slice(&uniform(inputs * outputs)).view([outputs as i64, inputs as i64]);
        let b = Tensor::from_slice(&uniform(outputs));
        Linear::from(&path.sub(name), &w, &b)
    }

    /// A layer with copies of the given weight (out × in) and bias as variables of `path`.
    fn from(path: &nn::Path, weight: &Tensor, bias: &Tensor) -> Self {
        let (outputs, inputs) = (weight.size()[0] as usize, weight.size()[1] as usize);
        Linear { weight: parameter(path, "weight", weight), bias: parameter(path, "bias", bias), inputs, outputs }
    }

    fn w(&self) -> &[f32] {
        values(&self.weight, self.inputs * self.outputs)
    }

    /// x Wᵀ + b for `rows` rows of x (rows × in), rows × out: b copied into
    /// every row, then one product accumulated onto it (as libtorch's `addmm`).
    fn affine(&self, x: &[f32], rows: usize) -> Vec<f32> {
        let mut y = values(&self.bias, self.outputs).repeat(rows);
        gemm(false, true, (rows, self.outputs, self.inputs), 1.0, x, self.w(), 1.0, &mut y);
        y
    }

    /// ∂L/∂(input) = g W for g = ∂L/∂(output) on `rows` rows.
    fn input_grad(&self, g: &[f32], rows: usize) -> Vec<f32> {
        let mut dx = vec![0.0; rows * self.inputs];
        gemm(false, false, (rows, self.inputs, self.outputs), 1.0, g, self.w(), 0.0, &mut dx);
        dx
    }

    /// [∂L/∂W = gᵀh, ∂L/∂b = Σ_rows g] for g = ∂L/∂(output), input h, on `rows` rows.
    fn param_grads(&self, g: &[f32], h: &[f32], rows: usize) -> [Vec<f32>; 2] {
        let mut dw = vec![0.0; self.outputs * self.inputs];
        gemm(true, false, (self.outputs, self.inputs, rows), 1.0, g, h, 0.0, &mut dw);
        [dw, column_sums(g, rows, self.outputs)]
    }

    /// The layer in libtorch ops, with autograd (the reference the written-out passes are checked against).
    #[cfg(test)]
    pub fn forward(&self, x: &Tensor) -> Tensor {
        x.linear(&self.weight, Some(&self.bias))
    }

    /// [`forward`](Self::forward) with the parameters detached: gradients flow to `x` only.
    #[cfg(test)]
    pub fn forward_frozen(&self, x: &Tensor) -> Tensor {
        x.linear(&self.weight.detach(), Some(&self.bias.detach()))
    }
}

/// Σ over the rows of a rows × cols matrix, per column (from 0, row by row).
fn column_sums(g: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut sums = vec![0.0f32; cols];
    for row in g.chunks_exact(cols).take(rows) {
        sums.iter_mut().zip(row).for_each(|(s, x)| *s += x);
    }
    sums
}

/// The output of `layers` affine maps, `affine(k, h)` for layer k, from input
/// `x`, with a ReLU after every layer but the last (no inputs kept: see [`Trace`]).
fn forward_through(x: &[f32], layers: usize, affine: impl Fn(usize, &[f32]) -> Vec<f32>) -> Vec<f32> {
    (1..layers).fold(affine(0, x), |mut h, k| {
        relu(&mut h);
        affine(k, &h)
    })
}

/// min(x, y) per element, NaN where either is (as libtorch's `minimum`).
fn minimum(x: &[f32], y: &[f32]) -> Vec<f32> {
    x.iter().zip(y).map(|(&x, &y)| if x.is_nan() || y.is_nan() { f32::NAN } else { x.min(y) }).collect()
}

/// max(x, 0) in place.
fn relu(h: &mut [f32]) {
    h.iter_mut().for_each(|v| *v = v.max(0.0));
}

/// A multilayer perceptron: ReLU after every layer but the last.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Layers of widths `inputs → hidden… → outputs`. Hidden layers use
    /// PyTorch's default init, U(±1/√fan_in); the last layer U(±`final_bound`)
    /// (3·10⁻³ in DDPG, so initial outputs are near zero).
    pub fn new(
        path: &nn::Path,
        inputs: usize,
        hidden: &[usize],
        outputs: usize,
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        let mut widths = vec![inputs];
        widths.extend_from_slice(hidden);
        widths.push(outputs);
        let last = widths.len() - 2;
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let bound = if i == last { final_bound } else { 1.0 / (w[0] as f64).sqrt() };
                Linear::new(path, &format!("l{i}"), w[0], w[1], bound, rng)
            })
            .collect();
        Mlp { layers }
    }

    /// A copy with the same parameter values, as variables of `path` (a target network).
    pub fn copy_to(&self, path: &nn::Path) -> Mlp {
        let layers = self
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| Linear::from(&path.sub(format!("l{i}")), &l.weight.detach(), &l.bias.detach()))
            .collect();
        Mlp { layers }
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    /// The parameters, in the order [`backward`](Self::backward) returns their gradients.
    pub fn parameters(&self) -> Vec<Tensor> {
        self.layers.iter().flat_map(|l| [l.weight.shallow_clone(), l.bias.shallow_clone()]).collect()
    }

    /// The output for `rows` rows of x (rows × inputs, row-major): rows × outputs.
    pub fn forward(&self, x: &[f32], rows: usize) -> Vec<f32> {
        forward_through(x, self.layers.len(), |k, h| self.layers[k].affine(h, rows))
    }

    /// [`forward`](Self::forward), keeping what [`backward`](Self::backward) needs.
    pub fn trace(&self, x: Vec<f32>, rows: usize) -> Trace {
        Trace::record(x, rows, self.layers.len(), |k, h| self.layers[k].affine(h, rows))
    }

    /// ∂L/∂θ for every parameter, in [`parameters`](Self::parameters) order
    /// (each row-major, shaped as its parameter), given g = ∂L/∂(output) of a
    /// [`trace`](Self::trace)d pass. For each layer from the output down, with
    /// input h: ∂L/∂W = gᵀh, ∂L/∂b = Σ_rows g, then g ← (g W) ⊙ 1[h > 0].
    pub fn backward(&self, trace: &Trace, grad_output: &[f32]) -> Vec<Vec<f32>> {
        let rows = trace.rows;
        trace.backward(
            grad_output,
            |k, g, h| self.layers[k].param_grads(g, h, rows),
            |k, g| self.input_grad(trace, k, g),
        )
    }

    /// ∂L/∂(network input) given g = ∂L/∂(output) of a [`trace`](Self::trace)d
    /// pass, no weight gradients.
    pub fn backward_input(&self, trace: &Trace, grad_output: &[f32]) -> Vec<f32> {
        trace.backward_input(grad_output, |k, g| self.input_grad(trace, k, g))
    }

    /// ∂L/∂(input of layer k) from g = ∂L/∂(output of layer k): (g Wₖ) ⊙ 1[hₖ > 0].
    fn input_grad(&self, trace: &Trace, k: usize, g: &[f32]) -> Vec<f32> {
        let mut dx = self.layers[k].input_grad(g, trace.rows);
        trace.relu_grad(k, &mut dx);
        dx
    }

    /// The network in libtorch ops, with autograd (the tests' reference).
    #[cfg(test)]
    pub fn forward_tensor(&self, x: &Tensor) -> Tensor {
        self.apply(x, Linear::forward)
    }

    /// [`forward_tensor`](Self::forward_tensor) with the parameters detached.
    #[cfg(test)]
    pub fn forward_frozen(&self, x: &Tensor) -> Tensor {
        self.apply(x, Linear::forward_frozen)
    }

    #[cfg(test)]
    fn apply(&self, x: &Tensor, layer_forward: impl Fn(&Linear, &Tensor) -> Tensor) -> Tensor {
        let (last, hidden) = self.layers.split_last().expect("an Mlp has at least one layer");
        let h = hidden.iter().fold(x.shallow_clone(), |h, layer| layer_forward(layer, &h).relu());
        layer_forward(last, &h)
    }
}

/// A forward pass kept for a written-out backward pass. Every buffer is
/// row-major; for [`TwinQ`] each holds the critics' matrices one after the other.
pub struct Trace {
    /// The input of every layer (after the previous layer's ReLU), input side first.
    inputs: Vec<Vec<f32>>,
    /// The network's output.
    pub output: Vec<f32>,
    /// Rows of the batch (per critic).
    rows: usize,
}

impl Trace {
    /// A forward pass through `layers` affine maps, `affine(k, h)` for layer k:
    /// a ReLU after every layer but the last, each layer's input kept.
    fn record(x: Vec<f32>, rows: usize, layers: usize, affine: impl Fn(usize, &[f32]) -> Vec<f32>) -> Trace {
        let mut inputs = Vec::with_capacity(layers);
        let mut h = x;
        for k in 0..layers {
            let mut z = affine(k, &h);
            inputs.push(h);
            if k + 1 < layers {
                relu(&mut z);
            }
            h = z;
        }
        Trace { inputs, output: h, rows }
    }

    /// The pass of an [`Mlp`] restricted to rows `start..start + len` of its
    /// batch (rows are independent samples), for a backward pass through them.
    pub fn rows(&self, start: usize, len: usize) -> Trace {
        let rows = |t: &Vec<f32>| {
            let cols = t.len() / self.rows;
            t[start * cols..(start + len) * cols].to_vec()
        };
        Trace { inputs: self.inputs.iter().map(rows).collect(), output: rows(&self.output), rows: len }
    }

    /// g ⊙ 1[hₖ > 0] in place for a layer k after a ReLU (its input hₖ is the
    /// ReLU's output; autograd's `threshold_backward`), nothing for the first layer.
    fn relu_grad(&self, k: usize, g: &mut [f32]) {
        if k > 0 {
            // A select, not a branch: ReLU units are on and off at random, and a
            // mispredicted branch per element cost more than the products here.
            g.iter_mut().zip(&self.inputs[k]).for_each(|(g, &h)| *g = if h > 0.0 { *g } else { 0.0 });
        }
    }

    /// The backward pass from the output down: at layer k, with g = ∂L/∂(its
    /// output) and h its input, `param_grads(k, g, h)` = [∂L/∂W, ∂L/∂b], then
    /// g ← `input_grad(k, g)`. The gradients come back input side first.
    fn backward(
        &self,
        grad_output: &[f32],
        param_grads: impl Fn(usize, &[f32], &[f32]) -> [Vec<f32>; 2],
        input_grad: impl Fn(usize, &[f32]) -> Vec<f32>,
    ) -> Vec<Vec<f32>> {
        let mut grads = Vec::with_capacity(2 * self.inputs.len());
        let mut g = grad_output.to_vec();
        for k in (0..self.inputs.len()).rev() {
            let [weight, bias] = param_grads(k, &g, &self.inputs[k]);
            grads.extend([bias, weight]);
            if k > 0 {
                g = input_grad(k, &g);
            }
        }
        grads.reverse();
        grads
    }

    /// ∂L/∂(network input): g ← `input_grad(k, g)` from the last layer down.
    fn backward_input(&self, grad_output: &[f32], input_grad: impl Fn(usize, &[f32]) -> Vec<f32>) -> Vec<f32> {
        (0..self.inputs.len()).rev().fold(grad_output.to_vec(), |g, k| input_grad(k, &g))
    }
}

/// The Bellman target y = r + γ(1 − d) q̄ per transition, given the target
/// networks' value q̄ of s' (one per transition): in f32, in the order
/// libtorch evaluates `r + (1 − d) · q̄ · γ` (so the same numbers).
pub fn bellman_target(batch: &crate::replay::Batch, next_q: &[f32], discount: f64) -> Vec<f32> {
    let gamma = discount as f32;
    batch.rewards.iter().zip(&batch.dones).zip(next_q).map(|((r, d), q)| r + (1.0 - d) * q * gamma).collect()
}

/// A critic loss J = `scale` · mean(w δ²) over every output of `q` (n, or
/// critics × n for twin critics), δ = Q − y, with y and the importance
/// weights w per transition (n).
pub struct CriticError {
    /// δ per output, in `q`'s order.
    pub td: Vec<f32>,
    /// J, in f64.
    pub loss: f64,
    /// ∂J/∂Q per output, rounded as autograd computes it for the loss in
    /// libtorch ops: (w · fl(scale / numel)) · 2δ.
    pub grad: Vec<f32>,
}

impl CriticError {
    /// δ, J and ∂J/∂Q of critic outputs `q` against targets `y`.
    pub fn new(q: &[f32], y: &[f32], w: &[f32], scale: f32) -> Self {
        let n = y.len();
        let td: Vec<f32> = q.iter().enumerate().map(|(k, q)| q - y[k % n]).collect();
        let per_entry = scale / td.len() as f32;
        let grad = td.iter().enumerate().map(|(k, d)| (w[k % n] * per_entry) * (d * 2.0)).collect();
        let squares = td.iter().enumerate().map(|(k, d)| f64::from(w[k % n]) * f64::from(*d).powi(2));
        let loss = f64::from(scale) * squares.sum::<f64>() / td.len() as f64;
        CriticError { grad, td, loss }
    }

    /// |δ| averaged over the two critics per transition, for twin critics'
    /// errors (critic 1's n, then critic 2's): what prioritized replay gets.
    pub fn mean_abs_over_twins(&self) -> Vec<f32> {
        let (q1, q2) = self.td.split_at(self.td.len() / 2);
        // (0 + |δ₁| + |δ₂|) · ½, as libtorch's mean over the critics computes it.
        q1.iter().zip(q2).map(|(a, b)| (0.0 + a.abs() + b.abs()) * 0.5).collect()
    }
}

/// The deterministic policy step of DDPG and TD3 on `rows` observations `s`:
/// J = −1/N Σ Q(s, μ(s)) with μ(s) = tanh(x)·scale + bias for the actor's
/// output x. Returns J and ∇J for the actor's parameters ([`Mlp::parameters`]
/// order), by the chain rule written out: `critic(μ, g)` gives (Q, ∂J/∂μ) for
/// g = ∂J/∂Q = −1/N per row, then ∂J/∂x = ∂J/∂μ · scale · (1 − tanh² x) and
/// [`Mlp::backward`]. A unit test compares it with autograd.
pub fn deterministic_policy_step(
    actor: &Mlp,
    s: &[f32],
    rows: usize,
    scale: &[f32],
    bias: &[f32],
    critic: impl FnOnce(&[f32], &[f32]) -> (Vec<f32>, Vec<f32>),
) -> (f64, Vec<Vec<f32>>) {
    let trace = actor.trace(s.to_vec(), rows);
    let t: Vec<f32> = trace.output.iter().map(|x| x.tanh()).collect();
    let k = scale.len();
    let mu: Vec<f32> = t.iter().enumerate().map(|(i, t)| t * scale[i % k] + bias[i % k]).collect();
    let (q, dj_dmu) = critic(&mu, &vec![-1.0 / rows as f32; rows]);
    let dj_dx: Vec<f32> =
        dj_dmu.iter().zip(&t).enumerate().map(|(i, (d, t))| (d * scale[i % k]) * (1.0 - t * t)).collect();
    (-q.iter().map(|&q| f64::from(q)).sum::<f64>() / rows as f64, actor.backward(&trace, &dj_dx))
}

/// tanh(x)·scale + bias per component (`scale` and `bias` per action
/// dimension, x row-major): a network output squashed into the action bounds.
pub fn squash(x: &[f32], scale: &[f32], bias: &[f32]) -> Vec<f32> {
    let k = scale.len();
    x.iter().enumerate().map(|(i, x)| x.tanh() * scale[i % k] + bias[i % k]).collect()
}

/// PyTorch's default init bound for a layer of `fan_in` inputs: 1/√fan_in.
pub fn default_bound(fan_in: usize) -> f64 {
    1.0 / (fan_in as f64).sqrt()
}

/// The rows [s_i, a_i] of `rows` observations and actions (row-major), repeated `copies` times.
fn state_actions(s: &[f32], a: &[f32], rows: usize, copies: usize) -> Vec<f32> {
    let (obs_dim, act_dim) = (s.len() / rows, a.len() / rows);
    let mut x = Vec::with_capacity(copies * rows * (obs_dim + act_dim));
    for _ in 0..copies {
        for (s, a) in s.chunks_exact(obs_dim).zip(a.chunks_exact(act_dim)) {
            x.extend_from_slice(s);
            x.extend_from_slice(a);
        }
    }
    x
}

/// The action columns of ∂L/∂[s, a] (rows × (obs_dim + act_dim)).
fn action_columns(grad_x: &[f32], rows: usize, act_dim: usize) -> Vec<f32> {
    let inputs = grad_x.len() / rows;
    grad_x.chunks_exact(inputs).flat_map(|row| row[inputs - act_dim..].iter().copied()).collect()
}

/// A critic Q(s, a): an MLP on the concatenation [s, a], one output.
#[derive(Debug)]
pub struct QNetwork(pub Mlp);

impl QNetwork {
    /// A critic for `obs_dim` + `act_dim` inputs; last layer U(±`final_bound`).
    pub fn new(
        path: &nn::Path,
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        QNetwork(Mlp::new(path, obs_dim + act_dim, hidden, 1, final_bound, rng))
    }

    /// Q(s, a) for `rows` rows of s and a.
    pub fn q(&self, s: &[f32], a: &[f32], rows: usize) -> Vec<f32> {
        self.0.forward(&state_actions(s, a, rows, 1), rows)
    }

    /// [`q`](Self::q) traced for [`backward`](Self::backward) (see [`Mlp::trace`]).
    pub fn trace(&self, s: &[f32], a: &[f32], rows: usize) -> Trace {
        self.0.trace(state_actions(s, a, rows, 1), rows)
    }

    /// The parameters, in the order [`backward`](Self::backward) returns their gradients.
    pub fn parameters(&self) -> Vec<Tensor> {
        self.0.parameters()
    }

    /// ∂L/∂θ given g = ∂L/∂Q of a [`trace`](Self::trace)d pass ([`Mlp::backward`]).
    pub fn backward(&self, trace: &Trace, grad_q: &[f32]) -> Vec<Vec<f32>> {
        self.0.backward(trace, grad_q)
    }

    /// Q(s, a) and ∂L/∂a (rows × act_dim) for g = ∂L/∂Q, by the chain rule
    /// written out, no weight gradients: what autograd gives back-propagating
    /// [`q_frozen`](Self::q_frozen).
    pub fn q_and_action_grad(&self, s: &[f32], a: &[f32], rows: usize, grad_q: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let trace = self.trace(s, a, rows);
        let grad_x = self.0.backward_input(&trace, grad_q);
        (trace.output, action_columns(&grad_x, rows, a.len() / rows))
    }

    /// A copy as variables of `path` (a target network).
    pub fn copy_to(&self, path: &nn::Path) -> QNetwork {
        QNetwork(self.0.copy_to(path))
    }

    /// Q(s, a) in libtorch ops, with autograd (the tests' reference), batch × 1.
    #[cfg(test)]
    pub fn q_tensor(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.0.forward_tensor(&Tensor::cat(&[s, a], 1))
    }

    /// [`q_tensor`](Self::q_tensor) as a function of `a` only (the critic's weights detached).
    #[cfg(test)]
    pub fn q_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.0.forward_frozen(&Tensor::cat(&[s, a], 1))
    }
}

/// Twin critics Q1, Q2 (TD3, SAC) as one network: every layer holds both
/// critics' weights stacked, so their passes share the buffers and loops. The
/// parameters are the same numbers two separate [`QNetwork`]s would draw.
#[derive(Debug)]
pub struct TwinQ {
    layers: Vec<TwinLinear>,
}

/// One layer of both critics: h_i ← h_i W_iᵀ + b_i for i = 1, 2.
#[derive(Debug)]
pub struct TwinLinear {
    /// W₁ᵀ and W₂ᵀ stacked, 2 × in × out.
    pub weight: Tensor,
    /// b₁ and b₂ stacked, 2 × 1 × out.
    pub bias: Tensor,
    inputs: usize,
    outputs: usize,
}

impl TwinLinear {
    fn new(path: &nn::Path, weight: &Tensor, bias: &Tensor) -> Self {
        let (inputs, outputs) = (weight.size()[1] as usize, weight.size()[2] as usize);
        TwinLinear { weight: parameter(path, "weight", weight), bias: parameter(path, "bias", bias), inputs, outputs }
    }

    /// Wᵢᵀ of critic i (in × out).
    fn w(&self, i: usize) -> &[f32] {
        let size = self.inputs * self.outputs;
        &values(&self.weight, 2 * size)[i * size..(i + 1) * size]
    }

    /// hᵢ Wᵢᵀ + bᵢ for the first `critics` critics, h holding their inputs
    /// (critics × rows × in) and the result their outputs (critics × rows × out).
    fn affine(&self, h: &[f32], rows: usize, critics: usize) -> Vec<f32> {
        let (i, o) = (self.inputs, self.outputs);
        let bias = values(&self.bias, 2 * o);
        let mut y = Vec::with_capacity(critics * rows * o);
        for c in 0..critics {
            for _ in 0..rows {
                y.extend_from_slice(&bias[c * o..(c + 1) * o]);
            }
        }
        for (c, y) in y.chunks_exact_mut(rows * o).enumerate() {
            gemm(false, false, (rows, o, i), 1.0, &h[c * rows * i..], self.w(c), 1.0, y);
        }
        y
    }

    /// ∂L/∂hᵢ = gᵢ Wᵢ for every critic of g (critics × rows × out).
    fn input_grad(&self, g: &[f32], rows: usize) -> Vec<f32> {
        let (i, o) = (self.inputs, self.outputs);
        let mut dx = vec![0.0; g.len() / o * i];
        for (c, dx) in dx.chunks_exact_mut(rows * i).enumerate() {
            gemm(false, true, (rows, i, o), 1.0, &g[c * rows * o..], self.w(c), 0.0, dx);
        }
        dx
    }

    /// [∂L/∂Wᵢᵀ = hᵢᵀgᵢ, ∂L/∂bᵢ = Σ_rows gᵢ] for both critics, stacked as the parameters.
    fn param_grads(&self, g: &[f32], h: &[f32], rows: usize) -> [Vec<f32>; 2] {
        let (i, o) = (self.inputs, self.outputs);
        let mut dw = vec![0.0; 2 * i * o];
        for (c, dw) in dw.chunks_exact_mut(i * o).enumerate() {
            gemm(true, false, (i, o, rows), 1.0, &h[c * rows * i..], &g[c * rows * o..], 0.0, dw);
        }
        let db = g.chunks_exact(rows * o).flat_map(|g| column_sums(g, rows, o)).collect();
        [dw, db]
    }
}

impl TwinQ {
    /// Both critics, drawn one after the other from `rng` (each as [`QNetwork::new`] draws).
    pub fn new(
        path: &nn::Path,
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        let scratch = var_store();
        let q1 = QNetwork::new(&scratch.root().sub("q1"), obs_dim, act_dim, hidden, final_bound, rng);
        let q2 = QNetwork::new(&scratch.root().sub("q2"), obs_dim, act_dim, hidden, final_bound, rng);
        let layers =
            q1.0.layers()
                .iter()
                .zip(q2.0.layers())
                .enumerate()
                .map(|(i, (l1, l2))| {
                    let weight = Tensor::stack(&[l1.weight.detach().tr(), l2.weight.detach().tr()], 0).contiguous();
                    let bias = Tensor::stack(&[l1.bias.detach(), l2.bias.detach()], 0).unsqueeze(1);
                    TwinLinear::new(&path.sub(format!("l{i}")), &weight, &bias)
                })
                .collect();
        TwinQ { layers }
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[TwinLinear] {
        &self.layers
    }

    /// The parameters, in the order [`backward`](Self::backward) returns their gradients.
    pub fn parameters(&self) -> Vec<Tensor> {
        self.layers.iter().flat_map(|l| [l.weight.shallow_clone(), l.bias.shallow_clone()]).collect()
    }

    /// The pass of the first `critics` critics (1: Q1 alone) on `rows` rows of
    /// s and a, kept for a backward pass; the output holds Q1's rows, then Q2's.
    fn trace_critics(&self, s: &[f32], a: &[f32], rows: usize, critics: usize) -> Trace {
        let x = state_actions(s, a, rows, critics);
        Trace::record(x, rows, self.layers.len(), |k, h| self.layers[k].affine(h, rows, critics))
    }

    /// (Q1(s, a), Q2(s, a)) for `rows` rows, traced for [`backward`](Self::backward).
    pub fn trace(&self, s: &[f32], a: &[f32], rows: usize) -> Trace {
        self.trace_critics(s, a, rows, 2)
    }

    /// ∂L/∂θ of both critics, in [`parameters`](Self::parameters) order, given
    /// g = ∂L/∂(Q1, Q2) (Q1's rows, then Q2's) of a [`trace`](Self::trace)d
    /// pass: per layer and critic, ∂L/∂Wᵀ = hᵀg, ∂L/∂b = Σ_rows g, g ← (g W) ⊙ 1[h > 0].
    pub fn backward(&self, trace: &Trace, grad_q: &[f32]) -> Vec<Vec<f32>> {
        let rows = trace.rows;
        trace.backward(grad_q, |k, g, h| self.layers[k].param_grads(g, h, rows), |k, g| self.input_grad(trace, k, g))
    }

    /// ∂L/∂(input of layer k) from g = ∂L/∂(output of layer k): (g Wₖ) ⊙ 1[hₖ > 0].
    fn input_grad(&self, trace: &Trace, k: usize, g: &[f32]) -> Vec<f32> {
        let mut dx = self.layers[k].input_grad(g, trace.rows);
        trace.relu_grad(k, &mut dx);
        dx
    }

    /// min(Q1(s, a), Q2(s, a)) per row (NaN if either is, as libtorch's `minimum`).
    pub fn min_q(&self, s: &[f32], a: &[f32], rows: usize) -> Vec<f32> {
        let x = state_actions(s, a, rows, 2);
        let q = forward_through(&x, self.layers.len(), |k, h| self.layers[k].affine(h, rows, 2));
        let (q1, q2) = q.split_at(rows);
        minimum(q1, q2)
    }

    /// min(Q1(s, a), Q2(s, a)) per row, and its gradient with respect to `a`
    /// (rows × act_dim), by the chain rule written out (no weight gradients):
    /// g ← (g Wₗ) ⊙ 1[hₗ > 0] from the output down, where hₗ is layer l's
    /// input. At a tie each critic gets half, as libtorch's `minimum` does. A
    /// unit test compares it with autograd through [`min_q_frozen`](Self::min_q_frozen).
    pub fn min_q_and_action_grad(&self, s: &[f32], a: &[f32], rows: usize) -> (Vec<f32>, Vec<f32>) {
        let trace = self.trace(s, a, rows);
        let (q1, q2) = trace.output.split_at(rows);
        // ∂min/∂Q1 per row (1, ½ at a tie, 0), then ∂min/∂Q2 = 1 − that.
        let first: Vec<f32> = q1
            .iter()
            .zip(q2)
            .map(|(x, y)| {
                if x < y {
                    1.0
                } else if x == y {
                    0.5
                } else {
                    0.0
                }
            })
            .collect();
        let g: Vec<f32> = first.iter().copied().chain(first.iter().map(|f| -f + 1.0)).collect();
        let g = trace.backward_input(&g, |k, g| self.input_grad(&trace, k, g));
        let act_dim = a.len() / rows;
        // Σ over the two critics (from 0, as libtorch's sum adds), action columns only.
        let (g1, g2) = g.split_at(g.len() / 2);
        let grad_a = action_columns(g1, rows, act_dim)
            .iter()
            .zip(action_columns(g2, rows, act_dim))
            .map(|(x, y)| 0.0 + x + y)
            .collect();
        (minimum(q1, q2), grad_a)
    }

    /// Q1(s, a) per row and ∂L/∂a (rows × act_dim) for g = ∂L/∂Q1 (TD3's
    /// policy loss), by the chain rule written out, Q2 not evaluated.
    pub fn q1_and_action_grad(&self, s: &[f32], a: &[f32], rows: usize, grad_q: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let trace = self.trace_critics(s, a, rows, 1);
        let g = trace.backward_input(grad_q, |k, g| self.input_grad(&trace, k, g));
        (trace.output, action_columns(&g, rows, a.len() / rows))
    }

    /// A copy as variables of `path` (the target critics).
    pub fn copy_to(&self, path: &nn::Path) -> TwinQ {
        let layers = self
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| TwinLinear::new(&path.sub(format!("l{i}")), &l.weight.detach(), &l.bias.detach()))
            .collect();
        TwinQ { layers }
    }

    /// (Q1(s, a), Q2(s, a)) stacked, 2 × batch × 1, in libtorch ops with autograd (the tests' reference).
    #[cfg(test)]
    pub fn q_tensor(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.apply(s, a, |t| t.shallow_clone())
    }

    /// min(Q1, Q2) as a function of `a` only (the critics' weights detached), batch × 1.
    #[cfg(test)]
    pub fn min_q_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        let q = self.apply(s, a, Tensor::detach);
        q.select(0, 0).minimum(&q.select(0, 1))
    }

    /// Q1(s, a) alone with its weights detached (TD3's policy loss), batch × 1.
    #[cfg(test)]
    pub fn q1_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.apply(s, a, Tensor::detach).select(0, 0)
    }

    /// The stacked critics on [s, a] in libtorch ops, each parameter passed through `param` first.
    #[cfg(test)]
    fn apply(&self, s: &Tensor, a: &Tensor, param: impl Fn(&Tensor) -> Tensor) -> Tensor {
        let (last, hidden) = self.layers.split_last().expect("a critic has at least one layer");
        let x = Tensor::cat(&[s, a], 1).expand([2, -1, -1], false);
        let layer = |l: &TwinLinear, h: &Tensor| param(&l.bias).baddbmm(h, &param(&l.weight), 1, 1);
        let h = hidden.iter().fold(x, |h, l| layer(l, &h).relu());
        layer(last, &h)
    }
}

/// A target network's parameters paired with the online network's.
pub struct SoftUpdate {
    pairs: Vec<(Tensor, Tensor)>,
}

impl SoftUpdate {
    /// Pairs every variable of `target` with the same-named one of `online`.
    pub fn new(target: &VarStore, online: &VarStore) -> Self {
        let online = online.variables();
        let mut pairs: Vec<(String, Tensor, Tensor)> = target
            .variables()
            .into_iter()
            .map(|(name, t)| {
                let o = online[&name].shallow_clone();
                (name, t, o)
            })
            .collect();
        pairs.sort_by(|a, b| a.0.cmp(&b.0));
        for (name, t, o) in &pairs {
            assert!(
                o.numel() == t.numel() && [t, o].iter().all(|t| t.kind() == Kind::Float && t.is_contiguous()),
                "soft update of `{name}`: equally shaped contiguous f32 parameters"
            );
        }
        SoftUpdate { pairs: pairs.into_iter().map(|(_, t, o)| (t, o)).collect() }
    }

    /// θ' ← τθ + (1 − τ)θ' for every pair (as libtorch's `lerp_` computes it:
    /// θ' + τ(θ − θ') for τ < ½), one pass in Rust: a libtorch op per tensor costs more
    /// in dispatch than the arithmetic at these sizes.
    pub fn apply(&mut self, tau: f64) {
        let tau = tau as f32;
        for (target, online) in &self.pairs {
            let n = target.numel();
            // SAFETY: both are contiguous CPU f32 tensors of n elements (checked in
            // `new`; variables are updated in place, never re-laid out), distinct
            // variables of two stores owned by one agent, and not read by anything
            // while the agent updates itself.
            let (target, online) = unsafe {
                (
                    std::slice::from_raw_parts_mut(target.data_ptr() as *mut f32, n),
                    std::slice::from_raw_parts(online.data_ptr() as *const f32, n),
                )
            };
            if tau < 0.5 {
                for (t, &o) in target.iter_mut().zip(online) {
                    *t += tau * (o - *t);
                }
            } else {
                // libtorch's other branch: exact at τ = 1 (a hard copy).
                for (t, &o) in target.iter_mut().zip(online) {
                    *t = o - (o - *t) * (1.0 - tau);
                }
            }
        }
    }
}

/// `n` standard normal draws from `rng` (the run's, never libtorch's).
pub fn standard_normal_values(n: usize, rng: &mut Rng) -> Vec<f32> {
    (0..n).map(|_| rng.sample::<f32, _>(rand_distr::StandardNormal)).collect()
}

/// A matrix of `rows` × `cols` standard normal draws from `rng` (the numbers of [`standard_normal_values`]).
#[cfg(test)]
pub fn standard_normal(rows: usize, cols: usize, rng: &mut Rng) -> Tensor {
    matrix(&standard_normal_values(rows * cols, rng), rows)
}

/// A CPU f32 matrix of `rows` rows from row-major data.
#[cfg(test)]
pub fn matrix(data: &[f32], rows: usize) -> Tensor {
    let cols = if rows == 0 { 0 } else { data.len() / rows };
    Tensor::from_slice(data).view([rows as i64, cols as i64])
}

/// A CPU f32 row vector of constants, broadcastable over a batch.
#[cfg(test)]
pub fn row(values: &[f32]) -> Tensor {
    Tensor::from_slice(values).view([1, values.len() as i64])
}

/// Copies a tensor's values out (flattened, row-major).
pub fn to_vec(t: &Tensor) -> Vec<f32> {
    let n = t.numel();
    if n > 0 && t.kind() == Kind::Float && t.device() == Device::Cpu && t.is_contiguous() {
        // Without a libtorch op (the general path below costs four).
        return values(t, n).to_vec();
    }
    Vec::<f32>::try_from(t.to_kind(Kind::Float).flatten(0, -1)).expect("a float tensor converts to Vec<f32>")
}

/// Appends every variable of `stores`, store by store, by name.
pub fn save_stores(stores: &[VarStore], w: &mut StateWriter) {
    for (i, store) in stores.iter().enumerate() {
        w.section(&format!("store {i}"));
        for (name, t) in sorted_variables(store) {
            w.section(&name);
            w.f32s(&to_vec(&t));
        }
    }
}

/// Restores what [`save_stores`] wrote into stores of the same shapes.
pub fn restore_stores(stores: &[VarStore], r: &mut StateReader<'_>) -> Result<(), Corrupt> {
    for (i, store) in stores.iter().enumerate() {
        r.section(&format!("store {i}"))?;
        for (name, mut t) in sorted_variables(store) {
            r.section(&name)?;
            let mut values = vec![0.0f32; t.numel()];
            r.f32s_into(&name, &mut values)?;
            tch::no_grad(|| t.copy_(&Tensor::from_slice(&values).view_as(&t)));
        }
    }
    Ok(())
}

fn sorted_variables(store: &VarStore) -> Vec<(String, Tensor)> {
    let mut vars: Vec<(String, Tensor)> = store.variables().into_iter().collect();
    vars.sort_by(|a, b| a.0.cmp(&b.0));
    vars
}

/// A fresh variable store on the CPU.
pub fn var_store() -> VarStore {
    VarStore::new(Device::Cpu)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Element-wise |x − y| ≤ tol · max(|y|, 1).
    fn assert_close(x: &[f32], y: &[f32], tol: f32, what: &str) {
        assert_eq!(x.len(), y.len(), "{what}: lengths");
        for (k, (a, b)) in x.iter().zip(y).enumerate() {
            assert!((a - b).abs() <= tol * b.abs().max(1.0), "{what}[{k}]: {a} vs {b}");
        }
    }

    /// The gradients autograd leaves in `params`' `.grad`, then cleared.
    fn autograd_grads(params: &[Tensor]) -> Vec<Vec<f32>> {
        let grads = params.iter().map(|p| to_vec(&p.grad())).collect();
        for p in params {
            let _ = p.grad().zero_();
        }
        grads
    }

    fn assert_grads_close(got: &[Vec<f32>], expected: &[Vec<f32>], what: &str) {
        assert_eq!(got.len(), expected.len(), "{what}: one gradient per parameter");
        for (i, (g, e)) in got.iter().zip(expected).enumerate() {
            assert_close(g, e, 1e-6, &format!("{what}, parameter {i}"));
        }
        assert!(expected.iter().flatten().any(|&g| g != 0.0), "{what}: a gradient to compare");
    }

    #[test]
    fn forward_passes_are_libtorchs() {
        let mut rng = crate::rng::seeded(2);
        let vs = var_store();
        let mlp = Mlp::new(&vs.root(), 3, &[16, 8], 2, 0.5, &mut rng);
        let x = standard_normal_values(6 * 3, &mut rng);
        // The same products, bias copies and ReLUs as libtorch's `linear`s: the same bits.
        assert_eq!(mlp.forward(&x, 6), to_vec(&mlp.forward_tensor(&matrix(&x, 6))));
        assert_eq!(mlp.trace(x.clone(), 6).output, mlp.forward(&x, 6));
        let rows = mlp.trace(x.clone(), 6).rows(2, 3);
        assert_eq!(rows.output, mlp.forward(&x[6..15], 3), "a trace's rows are the pass on those rows");
    }

    #[test]
    fn twin_critics_are_two_critics_evaluated_at_once() {
        let vs = var_store();
        let (mut rng_twin, mut rng_single) = (crate::rng::seeded(3), crate::rng::seeded(3));
        let twin = TwinQ::new(&vs.root(), 3, 1, &[16, 8], 0.1, &mut rng_twin);
        let single = var_store();
        let q1 = QNetwork::new(&single.root().sub("q1"), 3, 1, &[16, 8], 0.1, &mut rng_single);
        let q2 = QNetwork::new(&single.root().sub("q2"), 3, 1, &[16, 8], 0.1, &mut rng_single);
        let (s, a) = (standard_normal_values(5 * 3, &mut rng_single), standard_normal_values(5, &mut rng_single));
        let trace = twin.trace(&s, &a, 5);
        let (twin_q1, twin_q2) = trace.output.split_at(5);
        assert_close(twin_q1, &q1.q(&s, &a, 5), 1e-5, "Q1");
        assert_close(twin_q2, &q2.q(&s, &a, 5), 1e-5, "Q2");
        let min: Vec<f32> = q1.q(&s, &a, 5).iter().zip(q2.q(&s, &a, 5)).map(|(x, y)| x.min(y)).collect();
        assert_close(&twin.min_q(&s, &a, 5), &min, 1e-5, "min(Q1, Q2)");
        let (q, _) = twin.q1_and_action_grad(&s, &a, 5, &[1.0; 5]);
        assert_eq!(q, twin_q1, "Q1 alone");
        // The libtorch reference forms evaluate the same critics.
        let (ts, ta) = (matrix(&s, 5), matrix(&a, 5));
        assert_close(&to_vec(&twin.q_tensor(&ts, &ta)), &trace.output, 1e-6, "Q1, Q2 in libtorch ops");
        assert_close(&to_vec(&q1.q_tensor(&ts, &ta)), &q1.q(&s, &a, 5), 1e-6, "Q in libtorch ops");
    }

    #[test]
    fn written_out_action_gradients_are_autograds() {
        let mut rng = crate::rng::seeded(7);
        let vs = var_store();
        let twin = TwinQ::new(&vs.root(), 3, 2, &[16, 8], 0.5, &mut rng);
        let (s, a) = (standard_normal_values(6 * 3, &mut rng), standard_normal_values(6 * 2, &mut rng));
        let ts = matrix(&s, 6);
        let ta = || matrix(&a, 6).set_requires_grad(true);
        let a1 = ta();
        twin.min_q_frozen(&ts, &a1).sum(Kind::Float).backward();
        assert!(vs.trainable_variables().iter().all(|v| !v.grad().defined()), "no critic weight gradient");
        let (min, grad) = twin.min_q_and_action_grad(&s, &a, 6);
        assert_close(&min, &to_vec(&twin.min_q_frozen(&ts, &a1)), 1e-6, "min Q");
        assert_close(&grad, &to_vec(&a1.grad()), 1e-6, "∂ min Q / ∂a");
        let g = standard_normal_values(6, &mut rng);
        let a2 = ta();
        (twin.q1_frozen(&ts, &a2) * matrix(&g, 6)).sum(Kind::Float).backward();
        assert_close(&twin.q1_and_action_grad(&s, &a, 6, &g).1, &to_vec(&a2.grad()), 1e-6, "∂Q1/∂a");
        let single = QNetwork::new(&vs.root().sub("q"), 3, 2, &[16, 8], 0.5, &mut rng);
        let a3 = ta();
        (single.q_frozen(&ts, &a3) * matrix(&g, 6)).sum(Kind::Float).backward();
        let (q, grad) = single.q_and_action_grad(&s, &a, 6, &g);
        assert_eq!(q, single.q(&s, &a, 6));
        assert_close(&grad, &to_vec(&a3.grad()), 1e-6, "∂Q/∂a");
    }

    #[test]
    fn a_tie_between_the_critics_splits_the_gradient() {
        // Two critics with the same weights: every row ties, each gets ½, so
        // ∂min/∂a is the one critic's gradient.
        let mut rng = crate::rng::seeded(8);
        let vs = var_store();
        let twin = TwinQ::new(&vs.root(), 3, 1, &[8], 0.5, &mut rng);
        tch::no_grad(|| {
            for l in twin.layers() {
                let first = l.weight.select(0, 0).copy();
                l.weight.select(0, 1).copy_(&first);
                let first = l.bias.select(0, 0).copy();
                l.bias.select(0, 1).copy_(&first);
            }
        });
        let (s, a) = (standard_normal_values(4 * 3, &mut rng), standard_normal_values(4, &mut rng));
        let (_, grad) = twin.min_q_and_action_grad(&s, &a, 4);
        assert_close(&grad, &twin.q1_and_action_grad(&s, &a, 4, &[1.0; 4]).1, 1e-6, "tie");
    }

    #[test]
    fn written_out_critic_gradients_are_autograds() {
        let mut rng = crate::rng::seeded(4);
        let (s, a) = (standard_normal_values(7 * 3, &mut rng), standard_normal_values(7, &mut rng));
        let y = standard_normal_values(7, &mut rng);
        let weights = [0.5f32, 1.0, 0.25, 2.0, 1.0, 0.75, 1.5];
        let (ts, ta, ty, w) = (matrix(&s, 7), matrix(&a, 7), matrix(&y, 7), matrix(&weights, 7));
        // The written-out δ, J and ∂J/∂Q against the libtorch expression of the loss.
        let error = |q: &[f32], scale: f32| {
            let e = CriticError::new(q, &y, &weights, scale);
            let tq = matrix(q, q.len());
            let tq = if q.len() == 7 { tq } else { tq.view([2, 7, 1]) };
            assert_eq!(e.td, to_vec(&(&tq - &ty)), "δ = Q − y");
            let loss = ((&w * (&tq - &ty).square()).mean(None) * f64::from(scale)).double_value(&[]);
            assert!((e.loss - loss).abs() < 1e-6 * loss.abs().max(1.0), "J {} vs {loss}", e.loss);
            e.grad
        };
        // The critic losses of DDPG (scale 1, one critic), SAC (1) and TD3 (2, twin critics).
        let vs = var_store();
        let single = QNetwork::new(&vs.root(), 3, 1, &[16, 8], 0.1, &mut rng);
        (&w * (single.q_tensor(&ts, &ta) - &ty).square()).mean(None).backward();
        let expected = autograd_grads(&single.parameters());
        let trace = single.trace(&s, &a, 7);
        let got = single.backward(&trace, &error(&trace.output, 1.0));
        assert_grads_close(&got, &expected, "one critic");
        for scale in [1.0f32, 2.0] {
            let vs = var_store();
            let twin = TwinQ::new(&vs.root(), 3, 1, &[16, 8], 0.1, &mut rng);
            ((&w * (twin.q_tensor(&ts, &ta) - &ty).square()).mean(None) * f64::from(scale)).backward();
            let expected = autograd_grads(&twin.parameters());
            let trace = twin.trace(&s, &a, 7);
            let got = twin.backward(&trace, &error(&trace.output, scale));
            assert_grads_close(&got, &expected, &format!("twin critics, scale {scale}"));
        }
    }

    #[test]
    fn written_out_mlp_gradients_are_autograds() {
        let mut rng = crate::rng::seeded(5);
        let vs = var_store();
        let mlp = Mlp::new(&vs.root(), 3, &[16, 8], 2, 0.1, &mut rng);
        let (x, g) = (standard_normal_values(6 * 3, &mut rng), standard_normal_values(6 * 2, &mut rng));
        let tx = matrix(&x, 6).set_requires_grad(true);
        (mlp.forward_tensor(&tx) * matrix(&g, 6)).sum(Kind::Float).backward();
        let trace = mlp.trace(x, 6);
        assert_close(&mlp.backward_input(&trace, &g), &to_vec(&tx.grad()), 1e-6, "∂L/∂x");
        assert_grads_close(&mlp.backward(&trace, &g), &autograd_grads(&mlp.parameters()), "MLP");
    }

    #[test]
    fn written_out_deterministic_policy_gradients_are_autograds() {
        let mut rng = crate::rng::seeded(6);
        let s = standard_normal_values(7 * 3, &mut rng);
        let ts = matrix(&s, 7);
        let (scale, bias) = ([2.0f32], [0.5f32]);
        let vs = var_store();
        let actor = Mlp::new(&vs.root().sub("actor"), 3, &[16, 8], 1, 0.5, &mut rng);
        let critic = QNetwork::new(&vs.root().sub("q"), 3, 1, &[16, 8], 0.5, &mut rng);
        let twin = TwinQ::new(&vs.root().sub("twin"), 3, 1, &[16, 8], 0.5, &mut rng);
        let mu = || actor.forward_tensor(&ts).tanh() * row(&scale) + row(&bias);
        let check = |loss: Tensor, (got_loss, got): (f64, Vec<Vec<f32>>), what: &str| {
            loss.backward();
            assert!((got_loss - loss.double_value(&[])).abs() < 1e-6, "{what}: J");
            assert_grads_close(&got, &autograd_grads(&actor.parameters()), what);
        };
        check(
            -critic.q_frozen(&ts, &mu()).mean(None),
            deterministic_policy_step(&actor, &s, 7, &scale, &bias, |mu, g| critic.q_and_action_grad(&s, mu, 7, g)),
            "DDPG: −mean Q(s, μ(s))",
        );
        check(
            -twin.q1_frozen(&ts, &mu()).mean(None),
            deterministic_policy_step(&actor, &s, 7, &scale, &bias, |pi, g| twin.q1_and_action_grad(&s, pi, 7, g)),
            "TD3: −mean Q1(s, π(s))",
        );
        let squashed = squash(&actor.forward(&s, 7), &scale, &bias);
        assert_close(&squashed, &to_vec(&mu()), 1e-6, "μ(s)");
    }

    #[test]
    fn soft_update_is_tau_online_plus_one_minus_tau_target() {
        let (online_vs, target_vs) = (var_store(), var_store());
        let online = online_vs.root().var_copy("w", &Tensor::from_slice(&[3.0f32, -1.0]));
        let target = target_vs.root().var_copy("w", &Tensor::from_slice(&[1.0f32, 1.0]));
        let mut soft = SoftUpdate::new(&target_vs, &online_vs);
        soft.apply(0.1);
        // 0.1·3 + 0.9·1 = 1.2;  0.1·(−1) + 0.9·1 = 0.8
        let v = to_vec(&target);
        assert!((v[0] - 1.2).abs() < 1e-6 && (v[1] - 0.8).abs() < 1e-6, "{v:?}");
        soft.apply(0.1);
        // 0.1·3 + 0.9·1.2 = 1.38;  0.1·(−1) + 0.9·0.8 = 0.62
        let v = to_vec(&target);
        assert!((v[0] - 1.38).abs() < 1e-6 && (v[1] - 0.62).abs() < 1e-6, "{v:?}");
        assert_eq!(to_vec(&online), [3.0, -1.0], "the online network is untouched");
        soft.apply(1.0);
        assert_eq!(to_vec(&target), [3.0, -1.0], "τ = 1 is a hard copy");
    }
}
