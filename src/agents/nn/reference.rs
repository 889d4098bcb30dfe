//! The networks in libtorch ops, with autograd: the independent reference the
//! written-out passes and gradients are checked against (tests only).

use super::critic::Critic;
use super::dense::Dense;
use super::mlp::Mlp;
use crate::rng::Rng;
use tch::{Kind, Tensor};

/// `n` standard normal draws from `rng`.
pub fn standard_normal_values(n: usize, rng: &mut Rng) -> Vec<f32> {
    let mut v = Vec::new();
    crate::agents::noise::standard_normal(n, rng, &mut v);
    v
}

/// A CPU f32 matrix of `rows` rows from row-major data.
pub fn matrix(data: &[f32], rows: usize) -> Tensor {
    let cols = if rows == 0 { 0 } else { data.len() / rows };
    Tensor::from_slice(data).view([rows as i64, cols as i64])
}

/// A CPU f32 row vector of constants, broadcastable over a batch.
pub fn row(values: &[f32]) -> Tensor {
    Tensor::from_slice(values).view([1, values.len() as i64])
}

/// A tensor's values (flattened, row-major).
pub fn to_vec(t: &Tensor) -> Vec<f32> {
    Vec::<f32>::try_from(t.to_kind(Kind::Float).flatten(0, -1)).expect("a float tensor converts to Vec<f32>")
}

/// An [`Mlp`]'s parameters as libtorch leaves (out × in weights, as
/// `torch.nn.Linear` holds them), each member's layers in order.
pub struct TorchMlp {
    /// (W, b) per member, per layer.
    params: Vec<Vec<(Tensor, Tensor)>>,
    layers: Vec<Dense>,
    len: usize,
}

impl TorchMlp {
    /// The parameters of `net`, requiring gradients when `trainable` (else
    /// constants: the network as a function of its input only).
    pub fn of(net: &Mlp, trainable: bool) -> Self {
        let theta = net.params();
        let params = (0..net.members())
            .map(|c| {
                net.layers()
                    .iter()
                    .map(|l| {
                        let w = matrix(&l.weight_out_in(theta, c), l.outputs).set_requires_grad(trainable);
                        let b = Tensor::from_slice(l.bias(theta, c)).set_requires_grad(trainable);
                        (w, b)
                    })
                    .collect()
            })
            .collect();
        TorchMlp { params, layers: net.layers().to_vec(), len: theta.len() }
    }

    /// Member c on x (batch × inputs): linear layers with a ReLU between.
    pub fn forward(&self, x: &Tensor, c: usize) -> Tensor {
        let (last, hidden) = self.params[c].split_last().expect("a network has a layer");
        let h = hidden.iter().fold(x.shallow_clone(), |h, (w, b)| h.linear(w, Some(b)).relu());
        h.linear(&last.0, Some(&last.1))
    }

    /// The gradients autograd left in the leaves, laid out as the network's
    /// buffer (the layout [`Mlp::backward`] writes).
    pub fn grads(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.len];
        for (c, member) in self.params.iter().enumerate() {
            for (l, (w, b)) in self.layers.iter().zip(member) {
                l.set(&mut out, c, &to_vec(&w.grad()), &to_vec(&b.grad()));
            }
        }
        out
    }
}

/// A [`Critic`] in libtorch ops.
pub struct TorchCritic(pub TorchMlp);

impl TorchCritic {
    /// See [`TorchMlp::of`].
    pub fn of(critic: &Critic, trainable: bool) -> Self {
        TorchCritic(TorchMlp::of(critic.net(), trainable))
    }

    /// Q_c(s, a), batch × 1.
    pub fn q(&self, s: &Tensor, a: &Tensor, c: usize) -> Tensor {
        self.0.forward(&Tensor::cat(&[s, a], 1), c)
    }

    /// Every member's Q stacked, members × batch × 1.
    pub fn q_all(&self, s: &Tensor, a: &Tensor) -> Tensor {
        Tensor::stack(&(0..self.0.params.len()).map(|c| self.q(s, a, c)).collect::<Vec<_>>(), 0)
    }

    /// min_c Q_c(s, a), folded with libtorch's `minimum`, batch × 1.
    pub fn min_q(&self, s: &Tensor, a: &Tensor) -> Tensor {
        (1..self.0.params.len()).fold(self.q(s, a, 0), |m, c| m.minimum(&self.q(s, a, c)))
    }
}
