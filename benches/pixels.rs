//! `cargo xtask bench`, pixel section: rendering, and the pixel encoder's
//! forward and backward pass on rlsweep's products against the same network
//! on libtorch's CPU convolutions (oneDNN), alternated in one run, one thread
//! each. Printed as Markdown rows for BENCHMARKS.md.

use rand::Rng as _;
use rlsweep::agents::nn::{Encoder, EncoderPass, EncoderShape};
use rlsweep::envs::pixels::{PixelEnv, PixelSettings};
use rlsweep::envs::render::Frame;
use rlsweep::envs::{self, Env as _, EnvId};
use rlsweep::rng;
use rlsweep_testkit::timing::best_times;
use std::hint::black_box;
use tch::{Kind, Tensor};

/// Repetitions per measurement; the fastest one is reported.
const REPS: usize = 5;

/// Pictures drawn per second, and agent steps per second of the frame stack
/// (3 RGB frames, action repeat 2) with the pictures, at 64 and 84 pixels.
fn render() {
    const STEPS: usize = 2_000;
    println!("| render | env | size | pictures/s | stacked agent steps/s (3 frames, repeat 2) | env steps/s |");
    println!("|---|---|---|---|---|---|");
    for id in [EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
        for size in [64, 84] {
            let mut env = envs::make(id, id.default_max_episode_steps());
            let mut frame = Frame::new(size, size);
            let mut r = rng::seeded(0);
            env.reset(&mut r);
            let (draw, _) = best_times(
                REPS,
                || {
                    for i in 0..STEPS {
                        env.step(&[((i % 41) as f32 / 20.0 - 1.0) * env.action_high()[0]]);
                        black_box(frame.render(env.as_ref()));
                    }
                },
                || {},
            );
            let settings = PixelSettings { size, frames: 3, grayscale: false, action_repeat: 2 };
            let mut pixels = PixelEnv::new(envs::make(id, id.default_max_episode_steps()), settings);
            let mut obs = vec![0u8; size * size * settings.channels()];
            let mut env_steps = 0;
            let (stacked, _) = best_times(
                REPS,
                || {
                    pixels.reset(&mut r);
                    env_steps = 0;
                    for i in 0..STEPS {
                        let s = pixels.step(&[((i % 41) as f32 / 20.0 - 1.0)]);
                        env_steps += s.env_steps;
                        pixels.observation(&mut obs);
                        if s.terminated || s.truncated {
                            pixels.reset(&mut r);
                        }
                    }
                },
                || {},
            );
            println!(
                "| render | {id} | {size} | {:.0} | {:.0} | {:.0} |",
                STEPS as f64 / draw,
                STEPS as f64 / stacked,
                env_steps as f64 / stacked
            );
        }
    }
}

/// The encoder in libtorch: the same parameters as leaves.
struct TorchEncoder {
    convs: Vec<(Tensor, Tensor, i64)>,
    head: (Tensor, Tensor),
    norm: (Tensor, Tensor),
    features: i64,
}

impl TorchEncoder {
    fn of(enc: &Encoder) -> Self {
        let theta = enc.params();
        let leaf = |v: Vec<f32>, dims: &[i64]| Tensor::from_slice(&v).view(dims).set_requires_grad(true);
        let convs = enc
            .convs()
            .iter()
            .map(|c| {
                let s = c.shape;
                let dims = [s.filters as i64, s.channels as i64, s.kernel as i64, s.kernel as i64];
                (leaf(c.oihw(theta), &dims), leaf(c.bias(theta).to_vec(), &[s.filters as i64]), s.stride as i64)
            })
            .collect();
        let h = enc.head();
        let head = (
            leaf(h.weight_out_in(theta, 0), &[h.outputs as i64, h.inputs as i64]),
            leaf(h.bias(theta, 0).to_vec(), &[h.outputs as i64]),
        );
        let n = enc.norm();
        let f = n.features;
        let norm =
            (leaf(theta[n.gamma_at..][..f].to_vec(), &[f as i64]), leaf(theta[n.beta_at..][..f].to_vec(), &[f as i64]));
        TorchEncoder { convs, head, norm, features: f as i64 }
    }

    /// Forward on NCHW images, then backward of Σ features ⊙ g.
    fn forward_backward(&self, x: &Tensor, g: &Tensor) {
        let mut h = x.shallow_clone();
        for (w, b, stride) in &self.convs {
            h = h.conv2d(w, Some(b), [*stride; 2], [0, 0], [1, 1], 1).relu();
        }
        let flat = h.flatten(1, -1);
        let y = flat.linear(&self.head.0, Some(&self.head.1)).layer_norm(
            [self.features],
            Some(&self.norm.0),
            Some(&self.norm.1),
            1e-5,
            false,
        );
        (y.tanh() * g).sum(Kind::Float).backward();
    }
}

/// One forward and one backward pass of the default encoder (3 × 32 filters
/// of 3 × 3 at strides 2, 2, 1, 50 features) on 3 stacked RGB frames.
fn encoder() {
    rlsweep::runtime::flush_denormals();
    tch::set_num_threads(1);
    const PASSES: usize = 10;
    println!("| encoder | size | batch | rlsweep passes/s | libtorch passes/s | ÷ libtorch |");
    println!("|---|---|---|---|---|---|");
    for size in [64, 84] {
        let shape = EncoderShape::drq(size, size, 9);
        let enc = Encoder::new(&shape, &mut rng::seeded(0));
        let torch = TorchEncoder::of(&enc);
        for batch in [32, 128] {
            let mut r = rng::seeded(1);
            let x: Vec<f32> = (0..batch * enc.input_len()).map(|_| r.random_range(0.0..1.0)).collect();
            let g: Vec<f32> = (0..batch * shape.features).map(|_| r.random_range(-1.0..1.0)).collect();
            let mut pass = EncoderPass::default();
            pass.input_mut(x.len(), batch).copy_from_slice(&x);
            let mut grads = vec![0.0; enc.params().len()];
            let xt = Tensor::from_slice(&x)
                .view([batch as i64, size as i64, size as i64, 9])
                .permute([0, 3, 1, 2])
                .contiguous();
            let gt = Tensor::from_slice(&g).view([batch as i64, shape.features as i64]);
            let (ours, theirs) = best_times(
                REPS,
                || {
                    for _ in 0..PASSES {
                        enc.forward(&mut pass);
                        enc.backward(&mut pass, &g, &mut grads);
                    }
                    black_box(&grads);
                },
                || {
                    for _ in 0..PASSES {
                        torch.forward_backward(&xt, &gt);
                    }
                },
            );
            let (a, b) = (PASSES as f64 / ours, PASSES as f64 / theirs);
            println!("| encoder | {size} | {batch} | {a:.1} | {b:.1} | {:.2}× |", a / b);
        }
    }
}

fn main() {
    rlsweep::runtime::init();
    let only = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let benches: [(&str, fn()); 2] = [("render", render), ("encoder", encoder)];
    for (name, bench) in benches {
        if only.as_deref().is_none_or(|o| name.contains(o)) {
            bench();
        }
    }
}
