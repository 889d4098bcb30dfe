//! Test helpers shared by the agents' unit tests: networks read out as f64 and
//! run by hand, independently of libtorch, and a fixed hand-made batch.

use super::nets::{self, Mlp, TwinQ};
use crate::replay::Batch;

/// An MLP's layers as f64: (weight rows, bias) per layer.
pub type Layers = Vec<(Vec<Vec<f64>>, Vec<f64>)>;

/// Reads an MLP's parameters.
pub fn layers(net: &Mlp) -> Layers {
    net.layers().iter().map(|l| layer(&l.weight, &l.bias)).collect()
}

/// Critic `i` (0 or 1) of twin critics, as [`layers`] reads an MLP.
pub fn twin_layers(twin: &TwinQ, i: i64) -> Layers {
    twin.layers().iter().map(|l| layer(&l.weight.select(0, i).tr(), &l.bias.select(0, i))).collect()
}

/// One layer's (weight rows, bias) from its out × in weight and its bias.
fn layer(weight: &tch::Tensor, bias: &tch::Tensor) -> (Vec<Vec<f64>>, Vec<f64>) {
    let (out, inp) = (weight.size()[0] as usize, weight.size()[1] as usize);
    let w: Vec<f64> = nets::to_vec(weight).into_iter().map(f64::from).collect();
    let rows = (0..out).map(|o| w[o * inp..(o + 1) * inp].to_vec()).collect();
    (rows, nets::to_vec(bias).into_iter().map(f64::from).collect())
}

/// W_L(…relu(W_1 x + b_1)…) + b_L in f64.
pub fn forward(layers: &Layers, x: &[f64]) -> Vec<f64> {
    let mut h = x.to_vec();
    for (i, (w, b)) in layers.iter().enumerate() {
        h = w.iter().zip(b).map(|(row, bias)| row.iter().zip(&h).map(|(a, b)| a * b).sum::<f64>() + bias).collect();
        if i + 1 < layers.len() {
            h.iter_mut().for_each(|v| *v = v.max(0.0));
        }
    }
    h
}

/// Three Pendulum-shaped transitions (obs 3, action 1 in [−2, 2]), one terminal,
/// with unequal importance weights.
pub fn fixed_batch() -> Batch {
    Batch {
        obs: vec![0.1, -0.2, 0.3, 0.9, 0.4, -1.5, -0.7, 0.7, 2.0],
        actions: vec![0.5, -1.5, 1.9],
        rewards: vec![-1.0, -3.5, -0.25],
        next_obs: vec![0.2, -0.1, 0.5, 0.8, 0.6, -1.0, -0.6, 0.8, 1.5],
        dones: vec![0.0, 1.0, 0.0],
        weights: vec![1.0, 0.5, 0.25],
        indices: vec![0, 1, 2],
    }
}

/// Row `i` of a row-major f32 matrix with `cols` columns, as f64.
pub fn row(data: &[f32], cols: usize, i: usize) -> Vec<f64> {
    data[cols * i..cols * (i + 1)].iter().map(|&x| f64::from(x)).collect()
}
