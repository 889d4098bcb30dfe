//! Networks shared by the agents: multilayer perceptrons whose parameters are
//! drawn from the run's generator (never libtorch's global one), target-network
//! soft updates, and tensor helpers.

use crate::rng::Rng;
use rand::Rng as _;
use tch::nn::{self, VarStore};
use tch::{Device, Kind, Tensor};

/// A fully connected layer y = x Wᵀ + b.
#[derive(Debug)]
pub struct Linear {
    /// Weight W, out × in.
    pub weight: Tensor,
    /// Bias b, out.
    pub bias: Tensor,
}

impl Linear {
    /// A layer whose weight and bias are drawn from U(−bound, bound).
    fn new(path: &nn::Path, name: &str, inputs: usize, outputs: usize, bound: f64, rng: &mut Rng) -> Self {
        let mut uniform = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-bound..bound) as f32).collect() };
        let w = Tensor::from_slice(&uniform(inputs * outputs)).view([outputs as i64, inputs as i64]);
        let b = Tensor::from_slice(&uniform(outputs));
        let layer = path.sub(name);
        Linear { weight: layer.var_copy("weight", &w), bias: layer.var_copy("bias", &b) }
    }

    /// Applies the layer to a batch (rows are samples).
    pub fn forward(&self, x: &Tensor) -> Tensor {
        x.linear(&self.weight, Some(&self.bias))
    }

    /// [`forward`](Self::forward) with the parameters detached: gradients flow to
    /// `x` only, and no weight gradient is computed.
    pub fn forward_frozen(&self, x: &Tensor) -> Tensor {
        x.linear(&self.weight.detach(), Some(&self.bias.detach()))
    }
}

/// A multilayer perceptron: ReLU after every layer but the last.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Layers of widths `inputs → hidden… → outputs`. Hidden layers use
    /// PyTorch's default init, U(±1/√fan_in); the last layer U(±`final_bound`)
    /// (3·10⁻³ in DDPG, so initial outputs are near zero).
    pub fn new(
        path: &nn::Path,
        inputs: usize,
        hidden: &[usize],
        outputs: usize,
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        let mut widths = vec![inputs];
        widths.extend_from_slice(hidden);
        widths.push(outputs);
        let last = widths.len() - 2;
        let layers = widths
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let bound = if i == last { final_bound } else { 1.0 / (w[0] as f64).sqrt() };
                Linear::new(path, &format!("l{i}"), w[0], w[1], bound, rng)
            })
            .collect();
        Mlp { layers }
    }

    /// A copy with the same parameter values, as variables of `path` (a target network).
    pub fn copy_to(&self, path: &nn::Path) -> Mlp {
        let layers = self
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let layer = path.sub(format!("l{i}"));
                Linear {
                    weight: layer.var_copy("weight", &l.weight.detach()),
                    bias: layer.var_copy("bias", &l.bias.detach()),
                }
            })
            .collect();
        Mlp { layers }
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    /// The network's output for a batch.
    pub fn forward(&self, x: &Tensor) -> Tensor {
        self.apply(x, Linear::forward)
    }

    /// The output with the parameters detached (see [`Linear::forward_frozen`]).
    pub fn forward_frozen(&self, x: &Tensor) -> Tensor {
        self.apply(x, Linear::forward_frozen)
    }

    fn apply(&self, x: &Tensor, layer_forward: impl Fn(&Linear, &Tensor) -> Tensor) -> Tensor {
        let (last, hidden) = self.layers.split_last().expect("an Mlp has at least one layer");
        let h = hidden.iter().fold(x.shallow_clone(), |h, layer| layer_forward(layer, &h).relu());
        layer_forward(last, &h)
    }
}

/// tanh(x) scaled to the action bounds: tanh(x)·scale + bias.
pub fn squash(x: &Tensor, scale: &Tensor, bias: &Tensor) -> Tensor {
    x.tanh() * scale + bias
}

/// PyTorch's default init bound for a layer of `fan_in` inputs: 1/√fan_in.
pub fn default_bound(fan_in: usize) -> f64 {
    1.0 / (fan_in as f64).sqrt()
}

/// A critic Q(s, a): an MLP on the concatenation [s, a], one output.
#[derive(Debug)]
pub struct QNetwork(pub Mlp);

impl QNetwork {
    /// A critic for `obs_dim` + `act_dim` inputs; last layer U(±`final_bound`).
    pub fn new(
        path: &nn::Path,
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        QNetwork(Mlp::new(path, obs_dim + act_dim, hidden, 1, final_bound, rng))
    }

    /// Q(s, a), batch × 1.
    pub fn q(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.0.forward(&Tensor::cat(&[s, a], 1))
    }

    /// Q(s, a) as a function of `a` only, for a policy loss: the critic's
    /// weights are detached, so its backward computes no weight gradients the
    /// actor's optimiser would throw away (the actor's gradient is the same).
    pub fn q_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.0.forward_frozen(&Tensor::cat(&[s, a], 1))
    }

    /// A copy as variables of `path` (a target network).
    pub fn copy_to(&self, path: &nn::Path) -> QNetwork {
        QNetwork(self.0.copy_to(path))
    }
}

/// Twin critics Q1, Q2 (TD3, SAC), in one variable store: one optimiser trains both.
#[derive(Debug)]
pub struct TwinQ {
    /// First critic.
    pub q1: QNetwork,
    /// Second critic.
    pub q2: QNetwork,
}

impl TwinQ {
    /// Both critics, drawn one after the other from `rng`.
    pub fn new(
        path: &nn::Path,
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        let q1 = QNetwork::new(&path.sub("q1"), obs_dim, act_dim, hidden, final_bound, rng);
        let q2 = QNetwork::new(&path.sub("q2"), obs_dim, act_dim, hidden, final_bound, rng);
        TwinQ { q1, q2 }
    }

    /// min(Q1(s, a), Q2(s, a)), batch × 1.
    pub fn min_q(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.q1.q(s, a).minimum(&self.q2.q(s, a))
    }

    /// [`min_q`](Self::min_q) with the critics' weights detached (see [`QNetwork::q_frozen`]).
    pub fn min_q_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.q1.q_frozen(s, a).minimum(&self.q2.q_frozen(s, a))
    }

    /// A copy as variables of `path` (the target critics).
    pub fn copy_to(&self, path: &nn::Path) -> TwinQ {
        TwinQ { q1: self.q1.copy_to(&path.sub("q1")), q2: self.q2.copy_to(&path.sub("q2")) }
    }
}

/// A target network's parameters paired with the online network's.
pub struct SoftUpdate {
    pairs: Vec<(Tensor, Tensor)>,
}

impl SoftUpdate {
    /// Pairs every variable of `target` with the same-named one of `online`.
    pub fn new(target: &VarStore, online: &VarStore) -> Self {
        let online = online.variables();
        let mut pairs: Vec<(String, Tensor, Tensor)> = target
            .variables()
            .into_iter()
            .map(|(name, t)| {
                let o = online[&name].shallow_clone();
                (name, t, o)
            })
            .collect();
        pairs.sort_by(|a, b| a.0.cmp(&b.0));
        SoftUpdate { pairs: pairs.into_iter().map(|(_, t, o)| (t, o)).collect() }
    }

    /// θ' ← τθ + (1 − τ)θ' for every pair (as libtorch's `lerp_` computes it:
    /// θ' + τ(θ − θ') for τ < ½), one pass in Rust: a libtorch op per tensor costs more
    /// in dispatch than the arithmetic at these sizes.
    pub fn apply(&mut self, tau: f64) {
        let tau = tau as f32;
        for (target, online) in &self.pairs {
            let n = target.numel();
            assert!(
                online.numel() == n && [target, online].iter().all(|t| t.kind() == Kind::Float && t.is_contiguous()),
                "soft update of equally shaped contiguous f32 parameters"
            );
            // SAFETY: both are contiguous CPU f32 tensors of n elements (checked
            // above), distinct variables of two stores owned by one agent, and not
            // read by anything while the agent updates itself.
            let (target, online) = unsafe {
                (
                    std::slice::from_raw_parts_mut(target.data_ptr() as *mut f32, n),
                    std::slice::from_raw_parts(online.data_ptr() as *const f32, n),
                )
            };
            if tau < 0.5 {
                for (t, &o) in target.iter_mut().zip(online) {
                    *t += tau * (o - *t);
                }
            } else {
                // libtorch's other branch: exact at τ = 1 (a hard copy).
                for (t, &o) in target.iter_mut().zip(online) {
                    *t = o - (o - *t) * (1.0 - tau);
                }
            }
        }
    }
}

/// A matrix of `rows` × `cols` standard normal draws from `rng` (the run's, never libtorch's).
pub fn standard_normal(rows: usize, cols: usize, rng: &mut Rng) -> Tensor {
    let data: Vec<f32> = (0..rows * cols).map(|_| rng.sample::<f32, _>(rand_distr::StandardNormal)).collect();
    Tensor::from_slice(&data).view([rows as i64, cols as i64])
}

/// A replay batch as tensors, one row per transition: s, a, r, s', d (1 =
/// terminal) and the importance weights w.
pub struct BatchTensors {
    /// Observations s, n × obs_dim.
    pub s: Tensor,
    /// Actions a, n × act_dim.
    pub a: Tensor,
    /// Rewards r, n × 1.
    pub r: Tensor,
    /// Next observations s', n × obs_dim.
    pub s2: Tensor,
    /// Terminal flags d, n × 1.
    pub d: Tensor,
    /// Importance weights w, n × 1.
    pub w: Tensor,
}

impl BatchTensors {
    /// Copies a batch into tensors.
    pub fn new(batch: &crate::replay::Batch) -> Self {
        let n = batch.len();
        BatchTensors {
            s: matrix(&batch.obs, n),
            a: matrix(&batch.actions, n),
            r: matrix(&batch.rewards, n),
            s2: matrix(&batch.next_obs, n),
            d: matrix(&batch.dones, n),
            w: matrix(&batch.weights, n),
        }
    }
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

/// Copies a tensor's values out (flattened).
pub fn to_vec(t: &Tensor) -> Vec<f32> {
    Vec::<f32>::try_from(t.to_kind(Kind::Float).flatten(0, -1)).expect("a float tensor converts to Vec<f32>")
}

/// A fresh variable store on the CPU.
pub fn var_store() -> VarStore {
    VarStore::new(Device::Cpu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soft_update_is_tau_online_plus_one_minus_tau_target() {
        let (online_vs, target_vs) = (var_store(), var_store());
        let online = online_vs.root().var_copy("w", &Tensor::from_slice(&[3.0f32, -1.0]));
        let target = target_vs.root().var_copy("w", &Tensor::from_slice(&[1.0f32, 1.0]));
        let mut soft = SoftUpdate::new(&target_vs, &online_vs);
        soft.apply(0.1);
        // 0.1·3 + 0.9·1 = 1.2;  0.1·(−1) + 0.9·1 = 0.8
        let v = to_vec(&target);
        assert!((v[0] - 1.2).abs() < 1e-6 && (v[1] - 0.8).abs() < 1e-6, "{v:?}");
        soft.apply(0.1);
        // 0.1·3 + 0.9·1.2 = 1.38;  0.1·(−1) + 0.9·0.8 = 0.62
        let v = to_vec(&target);
        assert!((v[0] - 1.38).abs() < 1e-6 && (v[1] - 0.62).abs() < 1e-6, "{v:?}");
        assert_eq!(to_vec(&online), [3.0, -1.0], "the online network is untouched");
        soft.apply(1.0);
        assert_eq!(to_vec(&target), [3.0, -1.0], "τ = 1 is a hard copy");
    }
}
