//! A multilayer perceptron (or an ensemble of them with one shape) whose
//! parameters live in one owned buffer, with its forward pass and its
//! written-out backward pass over a reused [`Pass`].
//!
//! For each layer from the output down, with input h and g = ∂L/∂(output):
//! ∂L/∂W = gᵀh, ∂L/∂b = Σ_rows g, then g ← (g W) ⊙ f′ (f the activation).
//! The unit tests check every gradient against libtorch's autograd.

use super::activation::Activation;
use super::buffer::Buffer;
use super::dense::Dense;
use crate::rng::Rng;
use rand::Rng as _;

/// The shape of a network: widths, ensemble size, activation and the init
/// bound of its last layer.
#[derive(Debug, Clone)]
pub struct MlpShape<'a> {
    /// Input width.
    pub inputs: usize,
    /// Hidden widths, input side first (one entry per hidden layer).
    pub hidden: &'a [usize],
    /// Output width.
    pub outputs: usize,
    /// Independent networks of this shape evaluated together (an ensemble; 1: a single network).
    pub members: usize,
    /// After every layer but the last.
    pub activation: Activation,
    /// The last layer is drawn from U(±final_bound); hidden layers from
    /// PyTorch's default U(±1/√fan_in) ([`default_bound`]).
    pub final_bound: f64,
}

/// PyTorch's default init bound for a layer of `fan_in` inputs: 1/√fan_in.
pub fn default_bound(fan_in: usize) -> f64 {
    1.0 / (fan_in as f64).sqrt()
}

/// A network: its layers and its parameters.
#[derive(Debug, Clone)]
pub struct Mlp {
    layers: Vec<Dense>,
    activation: Activation,
    members: usize,
    theta: Buffer,
}

impl Mlp {
    /// A network of `shape` drawn from `rng`: member by member, layer by
    /// layer, each weight (out × in, row-major) then its bias, every value
    /// U(−bound, bound) — the numbers separate `torch.nn.Linear`-shaped
    /// networks drawn one after the other would hold.
    pub fn new(shape: &MlpShape, rng: &mut Rng) -> Self {
        let mut widths = vec![shape.inputs];
        widths.extend_from_slice(shape.hidden);
        widths.push(shape.outputs);
        let mut offset = 0;
        let layers: Vec<Dense> = widths
            .windows(2)
            .map(|w| {
                let (layer, end) = Dense::at(offset, w[0], w[1], shape.members);
                offset = end;
                layer
            })
            .collect();
        let mut theta = Buffer::zeros(offset);
        for c in 0..shape.members {
            for (k, layer) in layers.iter().enumerate() {
                let bound = if k + 1 == layers.len() { shape.final_bound } else { default_bound(layer.inputs) };
                let mut uniform =
                    |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-bound..bound) as f32).collect() };
                let w = uniform(layer.inputs * layer.outputs);
                let b = uniform(layer.outputs);
                layer.set(&mut theta, c, &w, &b);
            }
        }
        Mlp { layers, activation: shape.activation, members: shape.members, theta }
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[Dense] {
        &self.layers
    }

    /// Members of the ensemble.
    pub fn members(&self) -> usize {
        self.members
    }

    /// Input width.
    pub fn inputs(&self) -> usize {
        self.layers[0].inputs
    }

    /// Output width (per member).
    pub fn outputs(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Every parameter, in one buffer.
    pub fn params(&self) -> &[f32] {
        &self.theta
    }

    /// Every parameter, to write (optimiser steps, soft updates, restores).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.theta
    }

    /// The output of the first `members` members on the input of `pass`
    /// ([`Pass::set_input`]), every layer's input kept for a backward pass.
    pub fn forward(&self, pass: &mut Pass, members: usize) {
        assert!(members >= 1 && members <= self.members, "members 1..={}", self.members);
        let last = self.layers.len() - 1;
        if pass.inputs.len() < self.layers.len() {
            pass.inputs.resize_with(self.layers.len(), Buffer::default);
        }
        pass.members = members;
        for (k, layer) in self.layers.iter().enumerate() {
            let (head, tail) = pass.inputs.split_at_mut(k + 1);
            let y = if k < last { &mut tail[0] } else { &mut pass.output };
            let activation = (k < last).then_some(self.activation);
            layer.forward(&self.theta, &head[k], pass.rows, members, activation, y);
        }
    }

    /// ∂L/∂θ into `grads` (laid out as [`params`](Self::params)) for
    /// g = ∂L/∂(output) on the first `rows` rows of a forward `pass` of every
    /// member (rows are independent samples, so a prefix of a pass is the pass
    /// on those rows).
    pub fn backward(&self, pass: &mut Pass, rows: usize, grad_output: &[f32], grads: &mut [f32]) {
        self.backward_through(pass, rows, grad_output, grads, false);
    }

    /// [`backward`](Self::backward), and ∂L/∂(network input) (members × rows ×
    /// inputs) returned: what a layer below the network (an encoder) needs.
    pub fn backward_to_input<'p>(
        &self,
        pass: &'p mut Pass,
        rows: usize,
        grad_output: &[f32],
        grads: &mut [f32],
    ) -> &'p [f32] {
        self.backward_through(pass, rows, grad_output, grads, true);
        &pass.grad
    }

    fn backward_through(&self, pass: &mut Pass, rows: usize, grad_output: &[f32], grads: &mut [f32], input: bool) {
        assert_eq!(pass.members, self.members, "a backward pass through every member");
        assert!(rows == pass.rows || self.members == 1, "a prefix of rows of a single network");
        assert_eq!(grads.len(), self.theta.len(), "a gradient buffer shaped as the parameters");
        pass.grad.clear();
        pass.grad.extend_from_slice(grad_output);
        for k in (0..self.layers.len()).rev() {
            self.layers[k].param_grads(&pass.grad, &pass.inputs[k], rows, grads);
            if k > 0 || input {
                self.input_grad(pass, k, rows);
            }
        }
    }

    /// ∂L/∂(network input) for g = ∂L/∂(output) of a forward `pass` (any
    /// members), no weight gradients.
    pub fn backward_input<'p>(&self, pass: &'p mut Pass, grad_output: &[f32]) -> &'p [f32] {
        pass.grad.clear();
        pass.grad.extend_from_slice(grad_output);
        let rows = pass.rows;
        for k in (0..self.layers.len()).rev() {
            self.input_grad(pass, k, rows);
        }
        &pass.grad
    }

    /// g ← (g Wₖ) ⊙ f′(hₖ) for layer k's input hₖ (no f′ for the network's input).
    fn input_grad(&self, pass: &mut Pass, k: usize, rows: usize) {
        let Pass { inputs, grad, grad_in, members, .. } = pass;
        let activation = (k > 0).then(|| (self.activation, &inputs[k][..]));
        self.layers[k].input_grad(&self.theta, grad, rows, *members, activation, grad_in);
        std::mem::swap(grad, grad_in);
    }
}

/// A forward pass kept for its backward pass, and the backward pass's
/// scratch: buffers reused from update to update (they grow to the largest
/// batch seen, then nothing is allocated), aligned as [`Buffer`] says why.
/// Row-major; an ensemble's buffers hold the members' matrices one after the
/// other.
#[derive(Debug, Default)]
pub struct Pass {
    /// The input of every layer (after the previous layer's activation).
    inputs: Vec<Buffer>,
    /// The network's output.
    output: Buffer,
    rows: usize,
    members: usize,
    grad: Buffer,
    grad_in: Buffer,
}

impl Pass {
    /// Sets the input: `rows` rows of x (for an ensemble, every member's rows).
    pub fn set_input(&mut self, x: &[f32], rows: usize) {
        let input = self.input_buffer(rows);
        input.extend_from_slice(x);
    }

    /// Sets the input: the rows of x, then the rows of `more` (`rows` in all).
    pub fn set_input_concat(&mut self, x: &[f32], more: &[f32], rows: usize) {
        let input = self.input_buffer(rows);
        input.extend_from_slice(x);
        input.extend_from_slice(more);
    }

    /// Sets the input to the rows [s_i, a_i] of `rows` observations and
    /// actions (row-major), repeated for `copies` members.
    pub fn set_state_actions(&mut self, s: &[f32], a: &[f32], rows: usize, copies: usize) {
        let (obs_dim, act_dim) = (s.len() / rows, a.len() / rows);
        let input = self.input_buffer(rows);
        let width = obs_dim + act_dim;
        let rows_of = input.sized(copies * rows * width);
        // Element by element: a few floats per row, where a copy call costs more than the copy.
        for (i, row) in rows_of.chunks_exact_mut(width).enumerate() {
            let i = i % rows;
            for (x, &v) in row.iter_mut().zip(s[i * obs_dim..][..obs_dim].iter().chain(&a[i * act_dim..][..act_dim])) {
                *x = v;
            }
        }
    }

    fn input_buffer(&mut self, rows: usize) -> &mut Buffer {
        if self.inputs.is_empty() {
            self.inputs.push(Buffer::default());
        }
        self.rows = rows;
        let input = &mut self.inputs[0];
        input.clear();
        input
    }

    /// The output of the last forward pass (members × rows × outputs).
    pub fn output(&self) -> &[f32] {
        &self.output
    }

    /// Rows of the last pass (per member).
    pub fn rows(&self) -> usize {
        self.rows
    }
}
