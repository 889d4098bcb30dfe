//! The networks in libtorch ops, with autograd: the independent reference the
//! written-out passes and gradients are checked against (tests only).

use super::critic::Critic;
use super::dense::Dense;
use super::encoder::Encoder;
use super::losses::ActionScale;
use super::mlp::Mlp;
use super::squashed_gaussian::{LOG_STD_MAX, LOG_STD_MIN};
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
        Self::with(net, |_, t| t.set_requires_grad(trainable))
    }

    /// The parameters of `net` as variables of `path`, for libtorch's optimisers.
    pub fn in_store(net: &Mlp, path: &tch::nn::Path) -> Self {
        Self::with(net, |name, t| path.var_copy(&name, &t))
    }

    /// The parameters of `net`, each made a tensor by `leaf` (given a name).
    fn with(net: &Mlp, mut leaf: impl FnMut(String, Tensor) -> Tensor) -> Self {
        let theta = net.params();
        let params = (0..net.members())
            .map(|c| {
                net.layers()
                    .iter()
                    .enumerate()
                    .map(|(k, l)| {
                        let w = leaf(format!("m{c}l{k}w"), matrix(&l.weight_out_in(theta, c), l.outputs));
                        let b = leaf(format!("m{c}l{k}b"), Tensor::from_slice(l.bias(theta, c)));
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
        self.laid_out(Tensor::grad)
    }

    /// The parameters' values, laid out as the network's buffer.
    pub fn values(&self) -> Vec<f32> {
        self.laid_out(Tensor::shallow_clone)
    }

    fn laid_out(&self, of: impl Fn(&Tensor) -> Tensor) -> Vec<f32> {
        let mut out = vec![0.0; self.len];
        for (c, member) in self.params.iter().enumerate() {
            for (l, (w, b)) in self.layers.iter().zip(member) {
                l.set(&mut out, c, &to_vec(&of(w)), &to_vec(&of(b)));
            }
        }
        out
    }

    /// θ ← τ·θ_online + (1 − τ)·θ in place: a target network's Polyak step.
    pub fn follow(&self, online: &TorchMlp, tau: f64) {
        let pairs = self.params.iter().flatten().zip(online.params.iter().flatten());
        follow(pairs.flat_map(|((w, b), (ow, ob))| [(w, ow), (b, ob)]), tau);
    }
}

/// θ ← τ·θ_online + (1 − τ)·θ for each (θ, θ_online), without autograd.
fn follow<'a>(pairs: impl Iterator<Item = (&'a Tensor, &'a Tensor)>, tau: f64) {
    tch::no_grad(|| {
        for (t, o) in pairs {
            let mut t = t.shallow_clone();
            t.copy_(&(o * tau + &t * (1.0 - tau)));
        }
    });
}

/// A sampled action and its log-probability.
pub struct Sample {
    /// ã scaled to the action bounds, batch × act_dim.
    pub action: Tensor,
    /// log π(ã|s), batch × 1.
    pub log_prob: Tensor,
}

/// ã = scale·tanh(μ + σ ⊙ ξ) + bias from a squashed-Gaussian actor's outputs
/// (μ then log σ per row, log σ clamped), with its log-probability, in
/// libtorch ops (autograd goes through it).
pub fn squashed_sample(out: &Tensor, xi: &Tensor, action: &ActionScale) -> Sample {
    let k = out.size()[1] / 2;
    let (mean, log_std) = (out.narrow(1, 0, k), out.narrow(1, k, k).clamp(LOG_STD_MIN, LOG_STD_MAX));
    let u = &mean + log_std.exp() * xi;
    let scale = row(&action.action_scale);
    Sample {
        action: u.tanh() * &scale + row(&action.action_bias),
        log_prob: squashed_log_prob(xi, &log_std, &u, &scale.log()),
    }
}

/// log π(a|s) of a = scale·tanh(u) + bias, u = μ + σ ⊙ ξ, summed over the
/// action dimensions (batch × 1): the Gaussian log-density of u,
/// −½ξ² − log σ − ½ log 2π, minus log|da/du| = log scale + log(1 − tanh² u),
/// with log(1 − tanh² u) = 2(log 2 − u − softplus(−2u)) for numerical stability.
pub fn squashed_log_prob(xi: &Tensor, log_std: &Tensor, u: &Tensor, log_scale: &Tensor) -> Tensor {
    let gaussian = xi.square() * -0.5 - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
    let log_det = log_scale + (-(u * -2.0).softplus() - u + std::f64::consts::LN_2) * 2.0;
    (gaussian - log_det).sum_dim_intlist(&[-1i64][..], true, Kind::Float)
}

/// A [`Critic`] in libtorch ops.
pub struct TorchCritic(pub TorchMlp);

impl TorchCritic {
    /// See [`TorchMlp::of`].
    pub fn of(critic: &Critic, trainable: bool) -> Self {
        TorchCritic(TorchMlp::of(critic.net(), trainable))
    }

    /// See [`TorchMlp::in_store`].
    pub fn in_store(critic: &Critic, path: &tch::nn::Path) -> Self {
        TorchCritic(TorchMlp::in_store(critic.net(), path))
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

/// An [`Encoder`] in libtorch ops: `conv2d` and ReLU per convolution, the
/// activations flattened in the encoder's NHWC order, then `linear`,
/// `layer_norm` and `tanh`.
pub struct TorchEncoder {
    /// (W as OIHW, b) per convolution, input side first.
    convs: Vec<(Tensor, Tensor)>,
    head: (Tensor, Tensor),
    /// γ and β of the layer norm.
    norm: (Tensor, Tensor),
    encoder: Encoder,
}

impl TorchEncoder {
    /// See [`TorchMlp::of`].
    pub fn of(encoder: &Encoder, trainable: bool) -> Self {
        Self::with(encoder, |_, t| t.set_requires_grad(trainable))
    }

    /// See [`TorchMlp::in_store`].
    pub fn in_store(encoder: &Encoder, path: &tch::nn::Path) -> Self {
        Self::with(encoder, |name, t| path.var_copy(&name, &t))
    }

    fn with(encoder: &Encoder, mut leaf: impl FnMut(String, Tensor) -> Tensor) -> Self {
        let theta = encoder.params();
        let convs = (encoder.convs().iter().enumerate())
            .map(|(k, c)| {
                let s = c.shape;
                let dims = [s.filters as i64, s.channels as i64, s.kernel as i64, s.kernel as i64];
                let w = leaf(format!("conv{k}w"), Tensor::from_slice(&c.oihw(theta)).view(dims));
                (w, leaf(format!("conv{k}b"), Tensor::from_slice(c.bias(theta))))
            })
            .collect();
        let h = encoder.head();
        let head = (
            leaf("headw".into(), matrix(&h.weight_out_in(theta, 0), h.outputs)),
            leaf("headb".into(), Tensor::from_slice(h.bias(theta, 0))),
        );
        let (norm, n) = (encoder.norm(), encoder.norm().features);
        let gamma = leaf("gamma".into(), Tensor::from_slice(&theta[norm.gamma_at..][..n]));
        let norm = (gamma, leaf("beta".into(), Tensor::from_slice(&theta[norm.beta_at..][..n])));
        TorchEncoder { convs, head, norm, encoder: encoder.clone() }
    }

    /// The features of `x` (batch × channels × height × width).
    pub fn forward(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        for ((w, b), c) in self.convs.iter().zip(self.encoder.convs()) {
            let (stride, padding) = (c.shape.stride as i64, c.shape.padding as i64);
            h = h.conv2d(w, Some(b), [stride; 2], [padding; 2], [1, 1], 1).relu();
        }
        let flat = h.permute([0, 2, 3, 1]).contiguous().flatten(1, -1);
        let features = self.encoder.norm().features as i64;
        let (gamma, beta) = &self.norm;
        flat.linear(&self.head.0, Some(&self.head.1))
            .layer_norm([features], Some(gamma), Some(beta), f64::from(super::layer_norm::EPS), false)
            .tanh()
    }

    /// The gradients autograd left in the leaves, laid out as [`Encoder::params`].
    pub fn grads(&self) -> Vec<f32> {
        self.laid_out(Tensor::grad)
    }

    /// The parameters' values, laid out as [`Encoder::params`].
    pub fn values(&self) -> Vec<f32> {
        self.laid_out(Tensor::shallow_clone)
    }

    fn laid_out(&self, of: impl Fn(&Tensor) -> Tensor) -> Vec<f32> {
        let mut out = vec![0.0; self.encoder.params().len()];
        for ((w, b), c) in self.convs.iter().zip(self.encoder.convs()) {
            c.set_oihw(&mut out, &to_vec(&of(w)), &to_vec(&of(b)));
        }
        self.encoder.head().set(&mut out, 0, &to_vec(&of(&self.head.0)), &to_vec(&of(&self.head.1)));
        let (norm, n) = (self.encoder.norm(), self.encoder.norm().features);
        out[norm.gamma_at..][..n].copy_from_slice(&to_vec(&of(&self.norm.0)));
        out[norm.beta_at..][..n].copy_from_slice(&to_vec(&of(&self.norm.1)));
        out
    }

    /// θ ← τ·θ_online + (1 − τ)·θ in place: a target encoder's Polyak step.
    pub fn follow(&self, online: &TorchEncoder, tau: f64) {
        let mine = self.convs.iter().chain([&self.head, &self.norm]).flat_map(|(w, b)| [w, b]);
        let theirs = online.convs.iter().chain([&online.head, &online.norm]).flat_map(|(w, b)| [w, b]);
        follow(mine.zip(theirs), tau);
    }
}
