//! Layer normalisation over each row's features, as `torch.nn.LayerNorm(n)`:
//! y = (x − μ) / √(σ² + ε) · γ + β, μ and σ² the row's mean and biased
//! variance, γ and β of n values in the network's buffer. Every sum is a
//! plain loop in index order, so the bits do not depend on the CPU. The
//! backward pass is written out:
//! ∂x = r · (g·γ − mean(g·γ) − x̂ · mean(g·γ ⊙ x̂)), r = 1/√(σ² + ε),
//! ∂γ = Σ_rows g ⊙ x̂, ∂β = Σ_rows g.

use super::buffer::Buffer;

/// libtorch's default ε.
pub const EPS: f32 = 1e-5;

/// A layer norm's width and where γ and β lie in the network's buffer.
#[derive(Debug, Clone)]
pub struct LayerNorm {
    /// Features per row.
    pub features: usize,
    /// Offset of γ (initialised to 1).
    pub gamma_at: usize,
    /// Offset of β (initialised to 0).
    pub beta_at: usize,
}

/// What the backward pass needs of a forward pass: x̂ and r per row.
#[derive(Debug, Default, Clone)]
pub struct NormPass {
    /// x̂ = (x − μ)·r, rows × features.
    pub normalised: Buffer,
    /// r = 1/√(σ² + ε), one per row.
    pub inv_std: Buffer,
}

impl LayerNorm {
    /// A layer placed at `offset` of its buffer; also the offset after it.
    pub fn at(offset: usize, features: usize) -> (Self, usize) {
        let beta_at = Buffer::next_offset(offset, features);
        let end = Buffer::next_offset(beta_at, features);
        (LayerNorm { features, gamma_at: offset, beta_at }, end)
    }

    /// γ = 1, β = 0, as libtorch initialises them.
    pub fn init(&self, theta: &mut [f32]) {
        theta[self.gamma_at..][..self.features].fill(1.0);
        theta[self.beta_at..][..self.features].fill(0.0);
    }

    /// y for `rows` rows of x; x̂ and r kept in `pass`.
    pub fn forward(&self, theta: &[f32], x: &[f32], rows: usize, pass: &mut NormPass, y: &mut Buffer) {
        let n = self.features;
        let gamma = &theta[self.gamma_at..][..n];
        let beta = &theta[self.beta_at..][..n];
        let xh = pass.normalised.sized(rows * n);
        let inv = pass.inv_std.sized(rows);
        let y = y.sized(rows * n);
        for r in 0..rows {
            let x = &x[r * n..][..n];
            let mean = x.iter().fold(0.0f32, |s, &v| s + v) / n as f32;
            let var = x.iter().fold(0.0f32, |s, &v| s + (v - mean) * (v - mean)) / n as f32;
            let rstd = 1.0 / (var + EPS).sqrt();
            inv[r] = rstd;
            let (xh, y) = (&mut xh[r * n..][..n], &mut y[r * n..][..n]);
            for j in 0..n {
                xh[j] = (x[j] - mean) * rstd;
                y[j] = xh[j] * gamma[j] + beta[j];
            }
        }
    }

    /// ∂L/∂x into `dx` for g = ∂L/∂y, and ∂γ, ∂β into `grads` at their offsets.
    pub fn backward(&self, theta: &[f32], g: &[f32], rows: usize, pass: &NormPass, dx: &mut Buffer, grads: &mut [f32]) {
        let n = self.features;
        let gamma = &theta[self.gamma_at..][..n];
        let dx = dx.sized(rows * n);
        let (dg, db) = {
            let (head, tail) = grads.split_at_mut(self.beta_at);
            (&mut head[self.gamma_at..][..n], &mut tail[..n])
        };
        dg.fill(0.0);
        db.fill(0.0);
        for r in 0..rows {
            let (g, xh) = (&g[r * n..][..n], &pass.normalised[r * n..][..n]);
            let (mut mean_d, mut mean_dx) = (0.0f32, 0.0f32);
            for j in 0..n {
                let d = g[j] * gamma[j];
                mean_d += d;
                mean_dx += d * xh[j];
                dg[j] += g[j] * xh[j];
                db[j] += g[j];
            }
            mean_d /= n as f32;
            mean_dx /= n as f32;
            let rstd = pass.inv_std[r];
            let dx = &mut dx[r * n..][..n];
            for j in 0..n {
                dx[j] = rstd * (g[j] * gamma[j] - mean_d - xh[j] * mean_dx);
            }
        }
    }
}
