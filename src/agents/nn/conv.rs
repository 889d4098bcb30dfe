//! A 2-D convolution over NHWC images, computed as one matrix product.
//!
//! im2col gathers each output position's receptive field — `kernel` ×
//! `kernel` pixels × `channels`, zero where it reaches past the image's
//! `padding` — into one row of a patch matrix P (batch·oh·ow × k, k =
//! kernel²·channels, ordered (ky, kx, channel)); the output is then
//! y = f(P·W + b), W k × filters, which is NHWC again (batch·oh·ow rows of
//! `filters`). So every multiply-add is one of [`gemm`]'s: the convolution's
//! bits are the definition's on every path, as the dense layers' are. The
//! backward pass is written out: ∂W = Σₙ Pₙᵀ·gₙ (one product per image n,
//! added in image order: a sum over one image's oh·ow positions stays in
//! cache, where one over the whole batch's would stream), ∂b = Σ_rows g, and
//! ∂x is the col2im of g·Wᵀ (each patch element added back onto the pixel it came
//! from, in one fixed order), times ReLU's mask of the input when the input
//! was a ReLU's output.

use super::buffer::Buffer;
use super::gemm::{gemm, Epilogue};

/// The geometry of one convolution (square kernels, equal strides and
/// paddings along both axes, as DrQ's and SAC-AE's encoders use).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvShape {
    /// Input height in pixels.
    pub height: usize,
    /// Input width in pixels.
    pub width: usize,
    /// Input channels.
    pub channels: usize,
    /// Output channels.
    pub filters: usize,
    /// Kernel side in pixels.
    pub kernel: usize,
    /// Step between output positions, in input pixels.
    pub stride: usize,
    /// Zero pixels around the input on every side.
    pub padding: usize,
}

impl ConvShape {
    /// Output height: ⌊(height + 2·padding − kernel) / stride⌋ + 1.
    pub fn out_height(&self) -> usize {
        (self.height + 2 * self.padding - self.kernel) / self.stride + 1
    }

    /// Output width.
    pub fn out_width(&self) -> usize {
        (self.width + 2 * self.padding - self.kernel) / self.stride + 1
    }

    /// Values per receptive field (a row of P): kernel² · channels.
    pub fn patch_len(&self) -> usize {
        self.kernel * self.kernel * self.channels
    }

    /// Values of one input image.
    pub fn input_len(&self) -> usize {
        self.height * self.width * self.channels
    }

    /// Values of one output image.
    pub fn output_len(&self) -> usize {
        self.out_height() * self.out_width() * self.filters
    }

    /// Whether the kernel fits the padded input and every size is positive.
    pub fn is_valid(&self) -> bool {
        self.channels > 0
            && self.filters > 0
            && self.kernel > 0
            && self.stride > 0
            && self.height + 2 * self.padding >= self.kernel
            && self.width + 2 * self.padding >= self.kernel
    }
}

/// A convolution layer: its shape and where its weight (k × filters) and
/// bias (filters) lie in the network's buffer.
#[derive(Debug, Clone)]
pub struct Conv2d {
    /// The geometry.
    pub shape: ConvShape,
    /// Offset of the weight, k × filters, row (ky, kx, channel).
    pub weight_at: usize,
    /// Offset of the bias.
    pub bias_at: usize,
}

impl Conv2d {
    /// A layer placed at `offset` of its buffer; also the offset after it.
    ///
    /// # Panics
    /// If the shape is not [`ConvShape::is_valid`].
    pub fn at(offset: usize, shape: ConvShape) -> (Self, usize) {
        assert!(shape.is_valid(), "conv2d: a kernel that fits the padded input, and positive sizes: {shape:?}");
        let bias_at = Buffer::next_offset(offset, shape.patch_len() * shape.filters);
        let end = Buffer::next_offset(bias_at, shape.filters);
        (Conv2d { shape, weight_at: offset, bias_at }, end)
    }

    /// The stored weight, k × filters.
    pub fn weight<'a>(&self, theta: &'a [f32]) -> &'a [f32] {
        &theta[self.weight_at..][..self.shape.patch_len() * self.shape.filters]
    }

    /// The bias.
    pub fn bias<'a>(&self, theta: &'a [f32]) -> &'a [f32] {
        &theta[self.bias_at..][..self.shape.filters]
    }

    /// Sets the weight from libtorch's layout (filters × channels × kernel ×
    /// kernel, row-major) and the bias.
    pub fn set_oihw(&self, theta: &mut [f32], w: &[f32], b: &[f32]) {
        let s = self.shape;
        let (k, f) = (s.kernel, s.filters);
        let stored = &mut theta[self.weight_at..][..s.patch_len() * f];
        for o in 0..f {
            for c in 0..s.channels {
                for ky in 0..k {
                    for kx in 0..k {
                        stored[((ky * k + kx) * s.channels + c) * f + o] = w[((o * s.channels + c) * k + ky) * k + kx];
                    }
                }
            }
        }
        theta[self.bias_at..][..f].copy_from_slice(b);
    }

    /// The weight in libtorch's layout (filters × channels × kernel × kernel),
    /// read from a buffer laid out as this layer's parameters (its values or
    /// its gradients).
    pub fn oihw(&self, theta: &[f32]) -> Vec<f32> {
        let s = self.shape;
        let (k, f) = (s.kernel, s.filters);
        let stored = self.weight(theta);
        let mut w = vec![0.0; stored.len()];
        for o in 0..f {
            for c in 0..s.channels {
                for ky in 0..k {
                    for kx in 0..k {
                        w[((o * s.channels + c) * k + ky) * k + kx] = stored[((ky * k + kx) * s.channels + c) * f + o];
                    }
                }
            }
        }
        w
    }

    /// P for `batch` NHWC images `x` (batch × height × width × channels).
    pub fn im2col(&self, x: &[f32], batch: usize, patches: &mut Buffer) {
        let s = self.shape;
        let (oh, ow, kl) = (s.out_height(), s.out_width(), s.patch_len());
        let p = patches.sized(batch * oh * ow * kl);
        let row_len = s.kernel * s.channels;
        for n in 0..batch {
            let image = &x[n * s.input_len()..][..s.input_len()];
            for oy in 0..oh {
                for ox in 0..ow {
                    let patch = &mut p[((n * oh + oy) * ow + ox) * kl..][..kl];
                    for ky in 0..s.kernel {
                        let out = &mut patch[ky * row_len..][..row_len];
                        let iy = (oy * s.stride + ky) as isize - s.padding as isize;
                        if iy < 0 || iy >= s.height as isize {
                            out.fill(0.0);
                            continue;
                        }
                        for kx in 0..s.kernel {
                            let ix = (ox * s.stride + kx) as isize - s.padding as isize;
                            let cell = &mut out[kx * s.channels..][..s.channels];
                            if ix < 0 || ix >= s.width as isize {
                                cell.fill(0.0);
                            } else {
                                let at = (iy as usize * s.width + ix as usize) * s.channels;
                                cell.copy_from_slice(&image[at..][..s.channels]);
                            }
                        }
                    }
                }
            }
        }
    }

    /// y = f(P·W + b) for `batch` images `x` (NHWC), f a ReLU when `relu`;
    /// P is kept in `patches` for the backward pass. y: batch × oh × ow × filters.
    #[allow(clippy::too_many_arguments)]
    pub fn forward(&self, theta: &[f32], x: &[f32], batch: usize, relu: bool, patches: &mut Buffer, y: &mut Buffer) {
        let s = self.shape;
        self.im2col(x, batch, patches);
        let rows = batch * s.out_height() * s.out_width();
        let bias = self.bias(theta);
        let epilogue = if relu { Epilogue::BiasRelu(bias) } else { Epilogue::Bias(bias) };
        let y = y.sized(rows * s.filters);
        gemm(false, false, (rows, s.filters, s.patch_len()), patches, self.weight(theta), epilogue, y);
    }

    /// ∂L/∂W = Σₙ Pₙᵀ·gₙ and ∂L/∂b = Σ_rows g, for g = ∂L/∂y (batch·oh·ow ×
    /// filters, after the activation's derivative), into `grads` at the
    /// parameters' offsets.
    pub fn param_grads(&self, g: &[f32], patches: &[f32], batch: usize, grads: &mut [f32]) {
        let s = self.shape;
        let (positions, f, kl) = (s.out_height() * s.out_width(), s.filters, s.patch_len());
        let rows = batch * positions;
        let dw = &mut grads[self.weight_at..][..kl * f];
        for n in 0..batch {
            let epilogue = if n == 0 { Epilogue::Store } else { Epilogue::Accumulate };
            let (p, g) = (&patches[n * positions * kl..], &g[n * positions * f..]);
            gemm(true, false, (kl, f, positions), p, g, epilogue, dw);
        }
        let db = &mut grads[self.bias_at..][..f];
        db.fill(0.0);
        for row in g.chunks_exact(f).take(rows) {
            db.iter_mut().zip(row).for_each(|(s, x)| *s += x);
        }
    }

    /// ∂L/∂x = col2im(g·Wᵀ) for g = ∂L/∂y, into `dx` (batch × height × width
    /// × channels), masked by ReLU's derivative where `relu_input` gives the
    /// input as a ReLU wrote it (`None`: the network's input); `dpatches` is
    /// the work buffer of g·Wᵀ.
    #[allow(clippy::too_many_arguments)]
    pub fn input_grad(
        &self,
        theta: &[f32],
        g: &[f32],
        batch: usize,
        relu_input: Option<&[f32]>,
        dpatches: &mut Buffer,
        dx: &mut Buffer,
    ) {
        let s = self.shape;
        let (oh, ow, kl) = (s.out_height(), s.out_width(), s.patch_len());
        let rows = batch * oh * ow;
        let dp = dpatches.sized(rows * kl);
        gemm(false, true, (rows, kl, s.filters), g, self.weight(theta), Epilogue::Store, dp);
        let dx = dx.sized(batch * s.input_len());
        dx.fill(0.0);
        // Output positions in order, each patch element in order: one fixed order of additions.
        for n in 0..batch {
            let image = &mut dx[n * s.input_len()..][..s.input_len()];
            for oy in 0..oh {
                for ox in 0..ow {
                    let patch = &dp[((n * oh + oy) * ow + ox) * kl..][..kl];
                    for ky in 0..s.kernel {
                        let iy = (oy * s.stride + ky) as isize - s.padding as isize;
                        if iy < 0 || iy >= s.height as isize {
                            continue;
                        }
                        for kx in 0..s.kernel {
                            let ix = (ox * s.stride + kx) as isize - s.padding as isize;
                            if ix < 0 || ix >= s.width as isize {
                                continue;
                            }
                            let at = (iy as usize * s.width + ix as usize) * s.channels;
                            let from = &patch[(ky * s.kernel + kx) * s.channels..][..s.channels];
                            image[at..at + s.channels].iter_mut().zip(from).for_each(|(d, v)| *d += v);
                        }
                    }
                }
            }
        }
        if let Some(h) = relu_input {
            dx.iter_mut().zip(h).for_each(|(d, &h)| {
                if h <= 0.0 {
                    *d = 0.0;
                }
            });
        }
    }
}
