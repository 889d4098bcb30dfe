//! The convolution and the layer norm against libtorch's `conv2d` and
//! `layer_norm` with autograd, on random shapes, strides and paddings; and
//! every product path against the scalar definition, bit for bit.

use super::gemm::{set_thread_kernel, Kernel};
use super::reference::{standard_normal_values, to_vec, TorchEncoder};
use super::*;
use tch::Tensor;

/// |x − y| ≤ tol · max(|y|, 1) element-wise, with something nonzero to compare.
fn assert_close(x: &[f32], y: &[f32], tol: f32, what: &str) {
    assert_eq!(x.len(), y.len(), "{what}: lengths");
    assert!(y.iter().any(|&v| v != 0.0), "{what}: all zeros");
    for (k, (a, b)) in x.iter().zip(y).enumerate() {
        assert!((a - b).abs() <= tol * b.abs().max(1.0), "{what}[{k}]: {a} vs {b}");
    }
}

/// NHWC values as an NCHW libtorch tensor.
fn nchw(x: &[f32], batch: usize, s: &ConvShape) -> Tensor {
    Tensor::from_slice(x).view([batch as i64, s.height as i64, s.width as i64, s.channels as i64]).permute([0, 3, 1, 2])
}

/// An NCHW tensor's values as NHWC.
fn nhwc(t: &Tensor) -> Vec<f32> {
    to_vec(&t.permute([0, 2, 3, 1]).contiguous())
}

/// A layer with random parameters, and its buffer.
fn layer(shape: ConvShape, seed: u64) -> (Conv2d, Vec<f32>) {
    let (conv, len) = Conv2d::at(0, shape);
    let mut rng = crate::rng::seeded(seed);
    let mut theta = vec![0.0; len];
    let w = standard_normal_values(shape.patch_len() * shape.filters, &mut rng);
    let b = standard_normal_values(shape.filters, &mut rng);
    let scale = 1.0 / (shape.patch_len() as f32).sqrt();
    conv.set_oihw(&mut theta, &w.iter().map(|v| v * scale).collect::<Vec<_>>(), &b);
    (conv, theta)
}

/// A batch size and a geometry.
#[allow(clippy::too_many_arguments)]
const fn case(
    batch: usize,
    height: usize,
    width: usize,
    channels: usize,
    filters: usize,
    kernel: usize,
    stride: usize,
    padding: usize,
) -> (usize, ConvShape) {
    (batch, ConvShape { height, width, channels, filters, kernel, stride, padding })
}

/// Odd and even sizes, strides 1–3, paddings 0–2, kernels 1–5, one channel to nine.
const SHAPES: [(usize, ConvShape); 6] = [
    case(2, 9, 9, 3, 4, 3, 2, 0),
    case(3, 8, 11, 2, 5, 3, 1, 1),
    case(1, 7, 6, 4, 3, 2, 2, 1),
    case(2, 12, 12, 9, 8, 3, 2, 0),
    case(2, 5, 5, 1, 2, 5, 1, 2),
    case(4, 6, 9, 3, 6, 1, 3, 0),
];

fn shapes() -> impl Iterator<Item = (usize, ConvShape)> {
    SHAPES.into_iter()
}

#[test]
fn a_convolution_and_its_gradients_are_libtorchs() {
    for (case, (batch, s)) in shapes().enumerate() {
        let (conv, theta) = layer(s, case as u64);
        let mut rng = crate::rng::seeded(100 + case as u64);
        // The input is a ReLU's output (z → relu(z) → conv → relu), so the mask of
        // the input gradient is checked too.
        let z = standard_normal_values(batch * s.input_len(), &mut rng);
        let x: Vec<f32> = z.iter().map(|&v| v.max(0.0)).collect();
        let r = standard_normal_values(batch * s.output_len(), &mut rng);
        let (mut patches, mut y) = (Buffer::default(), Buffer::default());
        conv.forward(&theta, &x, batch, true, &mut patches, &mut y);

        let zt = nchw(&z, batch, &s).detach().set_requires_grad(true);
        let wt = Tensor::from_slice(&conv.oihw(&theta))
            .view([s.filters as i64, s.channels as i64, s.kernel as i64, s.kernel as i64])
            .set_requires_grad(true);
        let bt = Tensor::from_slice(conv.bias(&theta)).set_requires_grad(true);
        let (stride, pad) = ([s.stride as i64; 2], [s.padding as i64; 2]);
        let yt = zt.relu().conv2d(&wt, Some(&bt), stride, pad, [1, 1], 1).relu();
        assert_close(&y[..batch * s.output_len()], &nhwc(&yt), 1e-5, &format!("case {case}: forward"));
        let rt =
            Tensor::from_slice(&r).view([batch as i64, s.out_height() as i64, s.out_width() as i64, s.filters as i64]);
        (yt * rt.permute([0, 3, 1, 2])).sum(tch::Kind::Float).backward();

        // ∂L/∂(pre-activation) = r where the output is positive.
        let g: Vec<f32> = r.iter().zip(y.iter()).map(|(&r, &y)| if y > 0.0 { r } else { 0.0 }).collect();
        let mut grads = vec![0.0; theta.len()];
        conv.param_grads(&g, &patches, batch, &mut grads);
        let (mut dpatches, mut dx) = (Buffer::default(), Buffer::default());
        conv.input_grad(&theta, &g, batch, Some(&x), &mut dpatches, &mut dx);
        assert_close(&conv.oihw(&grads), &to_vec(&wt.grad()), 1e-5, &format!("case {case}: ∂W"));
        assert_close(conv.bias(&grads), &to_vec(&bt.grad()), 1e-5, &format!("case {case}: ∂b"));
        assert_close(&dx[..batch * s.input_len()], &nhwc(&zt.grad()), 1e-5, &format!("case {case}: ∂x"));
    }
}

#[test]
fn every_product_path_gives_the_convolutions_bits() {
    let (batch, s) = shapes().nth(3).unwrap();
    let (conv, theta) = layer(s, 7);
    let mut rng = crate::rng::seeded(8);
    let x: Vec<f32> = standard_normal_values(batch * s.input_len(), &mut rng).iter().map(|v| v.max(0.0)).collect();
    let g = standard_normal_values(batch * s.output_len(), &mut rng);
    let run = |kernel: Kernel| {
        set_thread_kernel(Some(kernel));
        let (mut patches, mut y, mut dp, mut dx) =
            (Buffer::default(), Buffer::default(), Buffer::default(), Buffer::default());
        conv.forward(&theta, &x, batch, true, &mut patches, &mut y);
        let mut grads = vec![0.0; theta.len()];
        conv.param_grads(&g, &patches, batch, &mut grads);
        conv.input_grad(&theta, &g, batch, Some(&x), &mut dp, &mut dx);
        set_thread_kernel(None);
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        (bits(&y[..batch * s.output_len()]), bits(&grads), bits(&dx[..batch * s.input_len()]))
    };
    let scalar = run(Kernel::Scalar);
    for kernel in Kernel::all_available() {
        assert!(run(kernel) == scalar, "the {} path differs from the scalar definition", kernel.name());
    }
}

#[test]
fn a_layer_norm_and_its_gradients_are_libtorchs() {
    for (rows, n) in [(3, 50), (5, 7), (1, 64)] {
        let (norm, len) = LayerNorm::at(0, n);
        let mut theta = vec![0.0; len];
        let mut rng = crate::rng::seeded(n as u64);
        let gamma: Vec<f32> = standard_normal_values(n, &mut rng).iter().map(|v| 1.0 + 0.3 * v).collect();
        let beta = standard_normal_values(n, &mut rng);
        theta[norm.gamma_at..][..n].copy_from_slice(&gamma);
        theta[norm.beta_at..][..n].copy_from_slice(&beta);
        let x: Vec<f32> = standard_normal_values(rows * n, &mut rng).iter().map(|v| 3.0 * v + 1.0).collect();
        let g = standard_normal_values(rows * n, &mut rng);
        let (mut pass, mut y) = (NormPass::default(), Buffer::default());
        norm.forward(&theta, &x, rows, &mut pass, &mut y);

        let xt = Tensor::from_slice(&x).view([rows as i64, n as i64]).set_requires_grad(true);
        let gt = Tensor::from_slice(&gamma).set_requires_grad(true);
        let bt = Tensor::from_slice(&beta).set_requires_grad(true);
        let yt = xt.layer_norm([n as i64], Some(&gt), Some(&bt), f64::from(layer_norm::EPS), false);
        assert_close(&y[..rows * n], &to_vec(&yt), 1e-5, "layer norm forward");
        (yt * Tensor::from_slice(&g).view([rows as i64, n as i64])).sum(tch::Kind::Float).backward();

        let mut grads = vec![0.0; len];
        let mut dx = Buffer::default();
        norm.backward(&theta, &g, rows, &pass, &mut dx, &mut grads);
        assert_close(&dx[..rows * n], &to_vec(&xt.grad()), 1e-4, "layer norm ∂x");
        assert_close(&grads[norm.gamma_at..][..n], &to_vec(&gt.grad()), 1e-5, "layer norm ∂γ");
        assert_close(&grads[norm.beta_at..][..n], &to_vec(&bt.grad()), 1e-5, "layer norm ∂β");
    }
}

#[test]
fn the_encoder_and_its_gradients_are_libtorchs() {
    let shape = EncoderShape {
        height: 15,
        width: 13,
        channels: 6,
        convs: vec![ConvLayer { filters: 5, kernel: 3, stride: 2 }, ConvLayer { filters: 4, kernel: 3, stride: 1 }],
        features: 7,
    };
    let enc = Encoder::new(&shape, &mut crate::rng::seeded(11));
    let batch = 3;
    let mut rng = crate::rng::seeded(12);
    let x: Vec<f32> =
        standard_normal_values(batch * enc.input_len(), &mut rng).iter().map(|v| v.abs().min(1.0)).collect();
    let r = standard_normal_values(batch * shape.features, &mut rng);
    let mut pass = EncoderPass::default();
    pass.input_mut(x.len(), batch).copy_from_slice(&x);
    enc.forward(&mut pass);
    let mut grads = vec![0.0; enc.params().len()];
    enc.backward(&mut pass, &r, &mut grads);

    let torch = TorchEncoder::of(&enc, true);
    let y = torch.forward(&nchw(&x, batch, &enc.convs()[0].shape));
    assert_close(pass.features(), &to_vec(&y), 1e-5, "encoder features");
    let n = shape.features as i64;
    (y * Tensor::from_slice(&r).view([batch as i64, n])).sum(tch::Kind::Float).backward();
    // Every parameter: the convolutions', the head's, γ and β.
    assert_close(&grads, &torch.grads(), 1e-4, "encoder ∂θ");
}
