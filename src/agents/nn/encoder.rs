//! The pixel encoder of SAC-AE and DrQ: convolutions with a ReLU after each,
//! then the head — a linear layer onto `features` values, LayerNorm, tanh.
//! Its parameters live in one owned buffer (for one optimiser and one soft
//! update); a forward pass keeps in an [`EncoderPass`] what the written-out
//! backward pass needs, so an update allocates nothing once warm.
//!
//! Images are NHWC, their values in [0, 1] (uint8 pixels / 255); the head
//! reads the last convolution's output flattened in (row, column, channel)
//! order — libtorch's NCHW flatten is (channel, row, column): the same
//! function up to the order of the head's input weights.

use super::buffer::Buffer;
use super::conv::{Conv2d, ConvShape};
use super::dense::Dense;
use super::layer_norm::{LayerNorm, NormPass};
use super::mlp::default_bound;
use crate::math;
use crate::rng::Rng;
use rand::Rng as _;

/// One convolution of an encoder: filters, kernel side, stride (no padding,
/// as DrQ's and SAC-AE's encoders).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvLayer {
    /// Output channels.
    pub filters: usize,
    /// Kernel side in pixels.
    pub kernel: usize,
    /// Stride in pixels.
    pub stride: usize,
}

/// The shape of an encoder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EncoderShape {
    /// Image height in pixels.
    pub height: usize,
    /// Image width in pixels.
    pub width: usize,
    /// Image channels (3 per stacked RGB frame, 1 per grey one).
    pub channels: usize,
    /// The convolutions, input side first.
    pub convs: Vec<ConvLayer>,
    /// Output width of the head.
    pub features: usize,
}

impl EncoderShape {
    /// The default for an image of `channels` (3 per stacked RGB frame): 32
    /// filters of 3 × 3 at strides 2, 2, 1 and 50 features. SAC-AE's and DrQ's
    /// 84 × 84 encoders have four layers at strides 2, 1, 1, 1; a second stride
    /// of 2 keeps a 64 × 64 image's products small on a CPU.
    pub fn drq(height: usize, width: usize, channels: usize) -> Self {
        let conv = |stride| ConvLayer { filters: 32, kernel: 3, stride };
        EncoderShape { height, width, channels, convs: vec![conv(2), conv(2), conv(1)], features: 50 }
    }

    /// Each convolution's geometry, or why the image is too small for them.
    pub fn conv_shapes(&self) -> Result<Vec<ConvShape>, String> {
        let (mut h, mut w, mut c) = (self.height, self.width, self.channels);
        let mut shapes = Vec::with_capacity(self.convs.len());
        for (i, l) in self.convs.iter().enumerate() {
            let s = ConvShape {
                height: h,
                width: w,
                channels: c,
                filters: l.filters,
                kernel: l.kernel,
                stride: l.stride,
                padding: 0,
            };
            if !s.is_valid() {
                return Err(format!(
                    "convolution {} ({} filters, kernel {}, stride {}) does not fit its {h} × {w} × {c} input",
                    i + 1,
                    l.filters,
                    l.kernel,
                    l.stride
                ));
            }
            (h, w, c) = (s.out_height(), s.out_width(), s.filters);
            shapes.push(s);
        }
        Ok(shapes)
    }
}

/// What one forward pass keeps for the backward pass, and the backward
/// pass's work buffers.
#[derive(Debug, Default, Clone)]
pub struct EncoderPass {
    batch: usize,
    input: Buffer,
    patches: Vec<Buffer>,
    activations: Vec<Buffer>,
    head: Buffer,
    norm: NormPass,
    normed: Buffer,
    features: Buffer,
    g: Buffer,
    g_below: Buffer,
    dpatches: Buffer,
}

impl EncoderPass {
    /// The input images to write: `batch` × height × width × channels values in [0, 1].
    pub fn input_mut(&mut self, len: usize, batch: usize) -> &mut [f32] {
        self.batch = batch;
        self.input.sized(len)
    }

    /// The input images.
    pub fn input(&self) -> &[f32] {
        &self.input
    }

    /// The features of the last forward pass, batch × features.
    pub fn features(&self) -> &[f32] {
        &self.features
    }
}

/// An encoder: its layers and its parameters.
#[derive(Debug, Clone)]
pub struct Encoder {
    shape: EncoderShape,
    convs: Vec<Conv2d>,
    head: Dense,
    norm: LayerNorm,
    theta: Buffer,
}

impl Encoder {
    /// An encoder of `shape`, drawn from `rng` as libtorch's defaults draw
    /// `Conv2d` and `Linear` layers (weights then bias, U(±1/√fan_in)); γ = 1, β = 0.
    ///
    /// # Panics
    /// If the convolutions do not fit the image ([`EncoderShape::conv_shapes`]).
    pub fn new(shape: &EncoderShape, rng: &mut Rng) -> Self {
        let shapes = shape.conv_shapes().unwrap_or_else(|why| panic!("encoder: {why}"));
        let mut offset = 0;
        let convs: Vec<Conv2d> = shapes
            .iter()
            .map(|&s| {
                let (conv, end) = Conv2d::at(offset, s);
                offset = end;
                conv
            })
            .collect();
        let flat = shapes.last().map_or(shape.height * shape.width * shape.channels, ConvShape::output_len);
        let (head, end) = Dense::at(offset, flat, shape.features, 1);
        let (norm, end) = LayerNorm::at(end, shape.features);
        let mut theta = Buffer::zeros(end);
        let mut uniform = |n: usize, fan_in: usize| -> Vec<f32> {
            let bound = default_bound(fan_in);
            (0..n).map(|_| rng.random_range(-bound..bound) as f32).collect()
        };
        for conv in &convs {
            let s = conv.shape;
            let w = uniform(s.patch_len() * s.filters, s.patch_len());
            let b = uniform(s.filters, s.patch_len());
            conv.set_oihw(&mut theta, &w, &b);
        }
        let w = uniform(flat * shape.features, flat);
        let b = uniform(shape.features, flat);
        head.set(&mut theta, 0, &w, &b);
        norm.init(&mut theta);
        Encoder { shape: shape.clone(), convs, head, norm, theta }
    }

    /// The shape.
    pub fn shape(&self) -> &EncoderShape {
        &self.shape
    }

    /// The convolutions, input side first.
    pub fn convs(&self) -> &[Conv2d] {
        &self.convs
    }

    /// The head's linear layer.
    pub fn head(&self) -> &Dense {
        &self.head
    }

    /// The head's layer norm.
    pub fn norm(&self) -> &LayerNorm {
        &self.norm
    }

    /// Values of one input image.
    pub fn input_len(&self) -> usize {
        self.shape.height * self.shape.width * self.shape.channels
    }

    /// Every parameter, in one buffer.
    pub fn params(&self) -> &[f32] {
        &self.theta
    }

    /// Every parameter, to write (optimiser steps, soft updates, restores).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.theta
    }

    /// The features of the images in `pass` ([`EncoderPass::input_mut`]):
    /// tanh(LayerNorm(h W + b)), h the last convolution's output.
    pub fn forward(&self, pass: &mut EncoderPass) {
        let batch = pass.batch;
        let n = self.convs.len();
        pass.patches.resize_with(n, Buffer::default);
        pass.activations.resize_with(n, Buffer::default);
        for (k, conv) in self.convs.iter().enumerate() {
            let (below, above) = pass.activations.split_at_mut(k);
            let x: &[f32] = if k == 0 { &pass.input } else { &below[k - 1] };
            conv.forward(&self.theta, x, batch, true, &mut pass.patches[k], &mut above[0]);
        }
        let flat: &[f32] = if n == 0 { &pass.input } else { &pass.activations[n - 1] };
        self.head.forward(&self.theta, flat, batch, 1, None, &mut pass.head);
        self.norm.forward(&self.theta, &pass.head, batch, &mut pass.norm, &mut pass.normed);
        let f = self.shape.features;
        let out = pass.features.sized(batch * f);
        out.iter_mut().zip(pass.normed.iter()).for_each(|(y, &x)| *y = math::tanh_f32(x));
    }

    /// ∂L/∂θ into `grads` (laid out as [`Encoder::params`]) for `g` = ∂L/∂features
    /// of the last forward pass of `pass`.
    pub fn backward(&self, pass: &mut EncoderPass, g: &[f32], grads: &mut [f32]) {
        let batch = pass.batch;
        let f = self.shape.features;
        // tanh′ = 1 − y².
        let gn = pass.g.sized(batch * f);
        for ((d, &g), &y) in gn.iter_mut().zip(g).zip(pass.features.iter()) {
            *d = g * (1.0 - y * y);
        }
        self.norm.backward(&self.theta, &pass.g, batch, &pass.norm, &mut pass.g_below, grads);
        let n = self.convs.len();
        let flat: &[f32] = if n == 0 { &pass.input } else { &pass.activations[n - 1] };
        self.head.param_grads(&pass.g_below, flat, batch, grads);
        if n == 0 {
            return;
        }
        // Through the head into the last convolution's pre-activation (ReLU's mask).
        let relu = Some((super::Activation::Relu, &pass.activations[n - 1][..]));
        self.head.input_grad(&self.theta, &pass.g_below, batch, 1, relu, &mut pass.g);
        for k in (0..n).rev() {
            let x: &[f32] = if k == 0 { &pass.input } else { &pass.activations[k - 1] };
            self.convs[k].param_grads(&pass.g, &pass.patches[k], batch, grads);
            if k > 0 {
                self.convs[k].input_grad(&self.theta, &pass.g, batch, Some(x), &mut pass.dpatches, &mut pass.g_below);
                std::mem::swap(&mut pass.g, &mut pass.g_below);
            }
        }
    }
}
