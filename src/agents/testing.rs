//! Test helpers shared by the agents' unit tests: networks read out as f64 and
//! run by hand, independently of libtorch, and a fixed hand-made batch.

use super::nn::{Critic, Mlp};
use crate::replay::Batch;

/// An MLP's layers as f64: (weight rows, bias) per layer.
pub type Layers = Vec<(Vec<Vec<f64>>, Vec<f64>)>;

/// Reads a network's parameters (member 0 of an ensemble).
pub fn layers(net: &Mlp) -> Layers {
    member_layers(net, 0)
}

/// Critic `c` of an ensemble, as [`layers`] reads a network.
pub fn critic_layers(critic: &Critic, c: usize) -> Layers {
    member_layers(critic.net(), c)
}

fn member_layers(net: &Mlp, c: usize) -> Layers {
    let theta = net.params();
    net.layers()
        .iter()
        .map(|l| {
            let w: Vec<f64> = l.weight_out_in(theta, c).into_iter().map(f64::from).collect();
            let rows = w.chunks_exact(l.inputs).map(<[f64]>::to_vec).collect();
            (rows, l.bias(theta, c).iter().map(|&b| f64::from(b)).collect())
        })
        .collect()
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
        discounts: Vec::new(),
        weights: vec![1.0, 0.5, 0.25],
        indices: vec![0, 1, 2],
        ..Batch::default()
    }
}

/// Row `i` of a row-major f32 matrix with `cols` columns, as f64.
pub fn row(data: &[f32], cols: usize, i: usize) -> Vec<f64> {
    data[cols * i..cols * (i + 1)].iter().map(|&x| f64::from(x)).collect()
}
