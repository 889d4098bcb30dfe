//! A fully connected layer of an ensemble: `members` independent maps
//! y_c = h_c W_cᵀ + b_c over their own rows, their parameters at offsets of
//! the network's buffer. One member is one `torch.nn.Linear`; several are the
//! stacked critics of TD3 and SAC (one loop over the members, one product each).

use super::blas::gemm;
use super::buffer::Buffer;

/// How a member's weight is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// W, out × in, as `torch.nn.Linear` stores it (a single network).
    OutIn,
    /// Wᵀ, in × out, members one after the other, as a batched product
    /// (`baddbmm`) reads it (an ensemble).
    InOut,
}

/// One layer's shape and where its parameters lie in the network's buffer.
#[derive(Debug, Clone)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Members of the ensemble.
    pub members: usize,
    /// Weight storage.
    pub layout: Layout,
    /// Offset of member 0's weight; member c's follows at c · in · out.
    pub weight_at: usize,
    /// Offset of member 0's bias; member c's at c · out.
    pub bias_at: usize,
}

impl Dense {
    /// A layer placed at `offset` of its buffer; also the offset after it.
    pub fn at(offset: usize, inputs: usize, outputs: usize, members: usize, layout: Layout) -> (Self, usize) {
        let bias_at = Buffer::next_offset(offset, members * inputs * outputs);
        let end = Buffer::next_offset(bias_at, members * outputs);
        (Dense { inputs, outputs, members, layout, weight_at: offset, bias_at }, end)
    }

    /// Member c's stored weight (see [`Layout`]).
    pub fn weight<'a>(&self, theta: &'a [f32], c: usize) -> &'a [f32] {
        let size = self.inputs * self.outputs;
        &theta[self.weight_at + c * size..][..size]
    }

    /// Member c's bias.
    pub fn bias<'a>(&self, theta: &'a [f32], c: usize) -> &'a [f32] {
        &theta[self.bias_at + c * self.outputs..][..self.outputs]
    }

    /// Sets member c's weight from W (out × in, row-major) and its bias.
    pub fn set(&self, theta: &mut [f32], c: usize, w: &[f32], b: &[f32]) {
        let (i, o) = (self.inputs, self.outputs);
        let stored = &mut theta[self.weight_at + c * i * o..][..i * o];
        match self.layout {
            Layout::OutIn => stored.copy_from_slice(w),
            Layout::InOut => (0..o).for_each(|r| (0..i).for_each(|col| stored[col * o + r] = w[r * i + col])),
        }
        theta[self.bias_at + c * o..][..o].copy_from_slice(b);
    }

    /// Member c's W, out × in (for reading; the stored form is [`weight`](Self::weight)).
    pub fn weight_out_in(&self, theta: &[f32], c: usize) -> Vec<f32> {
        let (i, o, w) = (self.inputs, self.outputs, self.weight(theta, c));
        match self.layout {
            Layout::OutIn => w.to_vec(),
            Layout::InOut => (0..o * i).map(|k| w[(k % i) * o + k / i]).collect(),
        }
    }

    /// y_c = h_c W_cᵀ + b_c for the first `members` members, `rows` rows
    /// each (h: members × rows × in, y: members × rows × out): b copied into
    /// every row, then one product accumulated onto it (as libtorch's `addmm`).
    pub fn forward(&self, theta: &[f32], h: &[f32], rows: usize, members: usize, y: &mut Buffer) {
        let (i, o) = (self.inputs, self.outputs);
        y.clear();
        for c in 0..members {
            for _ in 0..rows {
                y.extend_from_slice(self.bias(theta, c));
            }
        }
        for (c, y) in y.chunks_exact_mut(rows * o).enumerate() {
            let transposed = self.layout == Layout::OutIn;
            gemm(false, transposed, (rows, o, i), 1.0, &h[c * rows * i..], self.weight(theta, c), 1.0, y);
        }
    }

    /// ∂L/∂h_c = g_c W_c for g = ∂L/∂y (members × rows × out) into `dx`.
    pub fn input_grad(&self, theta: &[f32], g: &[f32], rows: usize, members: usize, dx: &mut Buffer) {
        let (i, o) = (self.inputs, self.outputs);
        let dx = dx.sized(members * rows * i);
        for (c, dx) in dx.chunks_exact_mut(rows * i).enumerate() {
            let transposed = self.layout == Layout::InOut;
            gemm(false, transposed, (rows, i, o), 1.0, &g[c * rows * o..], self.weight(theta, c), 0.0, dx);
        }
    }

    /// ∂L/∂W_c = g_cᵀ h_c (stored as the weight is) and ∂L/∂b_c = Σ_rows g_c
    /// for every member, written into `grads` at the parameters' offsets.
    pub fn param_grads(&self, g: &[f32], h: &[f32], rows: usize, grads: &mut [f32]) {
        let (i, o) = (self.inputs, self.outputs);
        for c in 0..self.members {
            let (g, h) = (&g[c * rows * o..], &h[c * rows * i..]);
            let dw = &mut grads[self.weight_at + c * i * o..][..i * o];
            match self.layout {
                Layout::OutIn => gemm(true, false, (o, i, rows), 1.0, g, h, 0.0, dw),
                Layout::InOut => gemm(true, false, (i, o, rows), 1.0, h, g, 0.0, dw),
            }
            // Σ over the rows per column, from 0, row by row.
            let db = &mut grads[self.bias_at + c * o..][..o];
            db.fill(0.0);
            for row in g.chunks_exact(o).take(rows) {
                db.iter_mut().zip(row).for_each(|(s, x)| *s += x);
            }
        }
    }
}
