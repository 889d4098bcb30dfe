//! A fully connected layer of an ensemble: `members` independent maps
//! y_c = f(h_c W_cᵀ + b_c) over their own rows, their parameters at offsets of
//! the network's buffer. One member is one `torch.nn.Linear` (its weight
//! stored transposed); several are the stacked critics of TD3 and SAC (one
//! loop over the members, one product each). The activation f (and in the
//! backward pass its derivative) is applied as each product is stored.

use super::activation::Activation;
use super::buffer::Buffer;
use super::gemm::{gemm, Epilogue};

/// One layer's shape and where its parameters lie in the network's buffer.
///
/// A member's weight is stored in × out (Wᵀ of `torch.nn.Linear`'s out × in
/// W), so that the forward product x·Wᵀ and the weight gradient hᵀg read
/// and write it along its rows.
#[derive(Debug, Clone)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Members of the ensemble.
    pub members: usize,
    /// Offset of member 0's weight; member c's follows at c · in · out.
    pub weight_at: usize,
    /// Offset of member 0's bias; member c's at c · out.
    pub bias_at: usize,
}

impl Dense {
    /// A layer placed at `offset` of its buffer; also the offset after it.
    pub fn at(offset: usize, inputs: usize, outputs: usize, members: usize) -> (Self, usize) {
        let bias_at = Buffer::next_offset(offset, members * inputs * outputs);
        let end = Buffer::next_offset(bias_at, members * outputs);
        (Dense { inputs, outputs, members, weight_at: offset, bias_at }, end)
    }

    /// Member c's stored weight, in × out.
    pub fn weight<'a>(&self, theta: &'a [f32], c: usize) -> &'a [f32] {
        let size = self.inputs * self.outputs;
        &theta[self.weight_at + c * size..][..size]
    }

    /// Member c's bias.
    pub fn bias<'a>(&self, theta: &'a [f32], c: usize) -> &'a [f32] {
        &theta[self.bias_at + c * self.outputs..][..self.outputs]
    }

    /// Sets member c's weight from W (out × in, row-major, as
    /// `torch.nn.Linear` holds it) and its bias.
    pub fn set(&self, theta: &mut [f32], c: usize, w: &[f32], b: &[f32]) {
        let (i, o) = (self.inputs, self.outputs);
        let stored = &mut theta[self.weight_at + c * i * o..][..i * o];
        (0..o).for_each(|r| (0..i).for_each(|col| stored[col * o + r] = w[r * i + col]));
        theta[self.bias_at + c * o..][..o].copy_from_slice(b);
    }

    /// Member c's W, out × in (for reading; the stored form is [`weight`](Self::weight)).
    pub fn weight_out_in(&self, theta: &[f32], c: usize) -> Vec<f32> {
        let (i, o, w) = (self.inputs, self.outputs, self.weight(theta, c));
        (0..o * i).map(|k| w[(k % i) * o + k / i]).collect()
    }

    /// y_c = f(h_c W_cᵀ + b_c) for the first `members` members, `rows` rows
    /// each (h: members × rows × in, y: members × rows × out); no f for `None`.
    #[allow(clippy::too_many_arguments)]
    pub fn forward(
        &self,
        theta: &[f32],
        h: &[f32],
        rows: usize,
        members: usize,
        activation: Option<Activation>,
        y: &mut Buffer,
    ) {
        let (i, o) = (self.inputs, self.outputs);
        let y = y.sized(members * rows * o);
        for (c, y) in y.chunks_exact_mut(rows * o).enumerate() {
            let bias = self.bias(theta, c);
            let epilogue = match activation {
                Some(Activation::Relu) => Epilogue::BiasRelu(bias),
                None => Epilogue::Bias(bias),
            };
            gemm(false, false, (rows, o, i), &h[c * rows * i..], self.weight(theta, c), epilogue, y);
        }
    }

    /// ∂L/∂h_c = (g_c W_c) ⊙ f′ for g = ∂L/∂y (members × rows × out) into
    /// `dx`, f′ from the activation's outputs `h` (this layer's input, as the
    /// forward pass kept it; `None`: no activation, as at a network's input).
    #[allow(clippy::too_many_arguments)]
    pub fn input_grad(
        &self,
        theta: &[f32],
        g: &[f32],
        rows: usize,
        members: usize,
        activation: Option<(Activation, &[f32])>,
        dx: &mut Buffer,
    ) {
        let (i, o) = (self.inputs, self.outputs);
        let dx = dx.sized(members * rows * i);
        for (c, dx) in dx.chunks_exact_mut(rows * i).enumerate() {
            let epilogue = match activation {
                Some((Activation::Relu, h)) => Epilogue::ReluMask(&h[c * rows * i..][..rows * i]),
                None => Epilogue::Store,
            };
            gemm(false, true, (rows, i, o), &g[c * rows * o..], self.weight(theta, c), epilogue, dx);
        }
    }

    /// ∂L/∂W_c = h_cᵀ g_c (stored as the weight is, in × out) and ∂L/∂b_c =
    /// Σ_rows g_c for every member, written into `grads` at the parameters' offsets.
    pub fn param_grads(&self, g: &[f32], h: &[f32], rows: usize, grads: &mut [f32]) {
        let (i, o) = (self.inputs, self.outputs);
        for c in 0..self.members {
            let (g, h) = (&g[c * rows * o..], &h[c * rows * i..]);
            let dw = &mut grads[self.weight_at + c * i * o..][..i * o];
            gemm(true, false, (i, o, rows), h, g, Epilogue::Store, dw);
            // Σ over the rows per column, from 0, row by row.
            let db = &mut grads[self.bias_at + c * o..][..o];
            db.fill(0.0);
            for row in g.chunks_exact(o).take(rows) {
                db.iter_mut().zip(row).for_each(|(s, x)| *s += x);
            }
        }
    }
}
