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

    /// The parameters, in the order [`backward`](Self::backward) returns their gradients.
    pub fn parameters(&self) -> Vec<Tensor> {
        self.layers.iter().flat_map(|l| [l.weight.shallow_clone(), l.bias.shallow_clone()]).collect()
    }

    /// The network's output for a batch.
    pub fn forward(&self, x: &Tensor) -> Tensor {
        self.apply(x, Linear::forward)
    }

    /// [`forward`](Self::forward) without an autograd graph, keeping what
    /// [`backward`](Self::backward) needs.
    pub fn trace(&self, x: &Tensor) -> Trace {
        Trace::record(x.shallow_clone(), self.layers.len(), |k, h| self.layers[k].forward(h))
    }

    /// ∂L/∂θ for every parameter, in [`parameters`](Self::parameters) order,
    /// given g = ∂L/∂(output) of a [`trace`](Self::trace)d pass. For each layer
    /// from the output down, with input h:
    ///   ∂L/∂W = gᵀh,  ∂L/∂b = Σ_rows g,  then g ← (g W) ⊙ 1[h > 0]
    /// These are the libtorch ops autograd runs for `forward`, so the gradients
    /// are the same numbers bit for bit, without autograd's per-node cost and
    /// without accumulating into `.grad` (a unit test compares the two).
    pub fn backward(&self, trace: &Trace, grad_output: &Tensor) -> Vec<Tensor> {
        trace.backward(
            grad_output,
            |g, h| [g.tr().mm(h), g.sum_dim_intlist(&[0i64][..], false, Kind::Float)],
            |k, g| self.input_grad(trace, k, g),
        )
    }

    /// ∂L/∂(network input) given g = ∂L/∂(output) of a [`trace`](Self::trace)d
    /// pass, no weight gradients (the ops autograd runs with the weights detached).
    pub fn backward_input(&self, trace: &Trace, grad_output: &Tensor) -> Tensor {
        trace.backward_input(grad_output, |k, g| self.input_grad(trace, k, g))
    }

    /// ∂L/∂(input of layer k) from g = ∂L/∂(output of layer k): (g Wₖ) ⊙ 1[hₖ > 0].
    fn input_grad(&self, trace: &Trace, k: usize, g: &Tensor) -> Tensor {
        trace.relu_grad(k, g.mm(&self.layers[k].weight))
    }

    /// The output with the parameters detached (see [`Linear::forward_frozen`]).
    pub fn forward_frozen(&self, x: &Tensor) -> Tensor {
        self.apply(x, Linear::forward_frozen)
    }

    fn apply(&self, x: &Tensor, layer_forward: impl Fn(&Linear, &Tensor) -> Tensor) -> Tensor {
        let (last, hidden) = self.layers.split_last().expect("an Mlp has at least one layer");
        let h = hidden.iter().fold(x.shallow_clone(), |h, layer| layer_forward(layer, &h).relu_());
        layer_forward(last, &h)
    }
}

/// A forward pass without autograd, kept for a written-out backward pass.
pub struct Trace {
    /// The input of every layer (after the previous layer's ReLU), input side first.
    inputs: Vec<Tensor>,
    /// The network's output.
    pub output: Tensor,
}

impl Trace {
    /// A forward pass through `layers` affine maps, `affine(k, h)` for layer k,
    /// without autograd: a ReLU after every layer but the last (in place: the
    /// matmul's fresh output is not needed again), each layer's input kept.
    fn record(x: Tensor, layers: usize, affine: impl Fn(usize, &Tensor) -> Tensor) -> Trace {
        tch::no_grad(|| {
            let mut inputs = Vec::with_capacity(layers);
            let mut h = x;
            for k in 0..layers {
                let mut z = affine(k, &h);
                inputs.push(h);
                h = if k + 1 < layers { z.relu_() } else { z };
            }
            Trace { inputs, output: h }
        })
    }

    /// The pass of an [`Mlp`] restricted to rows `start..start + len` of its
    /// batch (rows are independent samples, so this is the pass on those rows
    /// alone, up to the matmul's rounding), for a backward pass through them.
    pub fn rows(&self, start: usize, len: usize) -> Trace {
        let rows = |t: &Tensor| t.narrow(0, start as i64, len as i64);
        Trace { inputs: self.inputs.iter().map(rows).collect(), output: rows(&self.output) }
    }

    /// g ⊙ 1[hₖ > 0] for a layer k after a ReLU (its input hₖ is the ReLU's
    /// output: autograd's `threshold_backward`), g itself for the first layer.
    fn relu_grad(&self, k: usize, g: Tensor) -> Tensor {
        if k > 0 {
            self.inputs[k].threshold_backward(&g, 0)
        } else {
            g
        }
    }

    /// The backward pass from the output down: at layer k, with g = ∂L/∂(its
    /// output) and h its input, `param_grads(g, h)` = [∂L/∂W, ∂L/∂b], then
    /// g ← `input_grad(k, g)`. The gradients come back input side first.
    fn backward(
        &self,
        grad_output: &Tensor,
        param_grads: impl Fn(&Tensor, &Tensor) -> [Tensor; 2],
        input_grad: impl Fn(usize, &Tensor) -> Tensor,
    ) -> Vec<Tensor> {
        tch::no_grad(|| {
            let mut grads = Vec::with_capacity(2 * self.inputs.len());
            let mut g = grad_output.shallow_clone();
            for k in (0..self.inputs.len()).rev() {
                let [weight, bias] = param_grads(&g, &self.inputs[k]);
                grads.extend([bias, weight]);
                if k > 0 {
                    g = input_grad(k, &g);
                }
            }
            grads.reverse();
            grads
        })
    }

    /// ∂L/∂(network input): g ← `input_grad(k, g)` from the last layer down.
    fn backward_input(&self, grad_output: &Tensor, input_grad: impl Fn(usize, &Tensor) -> Tensor) -> Tensor {
        tch::no_grad(|| (0..self.inputs.len()).rev().fold(grad_output.shallow_clone(), |g, k| input_grad(k, &g)))
    }
}

/// The Bellman target y = r + γ(1 − d) q̄ per transition, given the target
/// networks' value q̄ of s' (one per transition): in f32, in the order
/// libtorch evaluates `r + (1 − d) · q̄ · γ` (so the same numbers).
pub fn bellman_target(batch: &crate::replay::Batch, next_q: &[f32], discount: f64) -> Vec<f32> {
    let gamma = discount as f32;
    batch.rewards.iter().zip(&batch.dones).zip(next_q).map(|((r, d), q)| r + (1.0 - d) * q * gamma).collect()
}

/// A critic loss J = `scale` · mean(w δ²) over every output of `q` (n × 1, or
/// critics × n × 1 for twin critics), δ = Q − y, with y and the importance
/// weights w per transition (n).
pub struct CriticError {
    /// δ per output, in `q`'s (row-major) order.
    pub td: Vec<f32>,
    /// J, in f64.
    pub loss: f64,
    /// ∂J/∂Q shaped as `q`, rounded as autograd computes it for the loss in
    /// libtorch ops: (w · fl(scale / numel)) · 2δ.
    pub grad: Tensor,
}

impl CriticError {
    /// δ, J and ∂J/∂Q of critic outputs `q` against targets `y`: plain loops on
    /// a few dozen numbers rather than half a dozen libtorch ops.
    pub fn new(q: &Tensor, y: &[f32], w: &[f32], scale: f32) -> Self {
        let n = y.len();
        let td: Vec<f32> = to_vec(q).iter().enumerate().map(|(k, q)| q - y[k % n]).collect();
        let per_entry = scale / td.len() as f32;
        let grad: Vec<f32> = td.iter().enumerate().map(|(k, d)| (w[k % n] * per_entry) * (d * 2.0)).collect();
        let squares = td.iter().enumerate().map(|(k, d)| f64::from(w[k % n]) * f64::from(*d).powi(2));
        let loss = f64::from(scale) * squares.sum::<f64>() / td.len() as f64;
        CriticError { grad: shaped(&grad, &q.size()), td, loss }
    }

    /// |δ| averaged over the two critics per transition, for twin critics'
    /// errors (critic 1's n, then critic 2's): what prioritized replay gets.
    pub fn mean_abs_over_twins(&self) -> Vec<f32> {
        let (q1, q2) = self.td.split_at(self.td.len() / 2);
        // (0 + |δ₁| + |δ₂|) · ½, as libtorch's mean over the critics computes it.
        q1.iter().zip(q2).map(|(a, b)| (0.0 + a.abs() + b.abs()) * 0.5).collect()
    }
}

/// The deterministic policy step of DDPG and TD3: J = −1/N Σ Q(s, μ(s)) with
/// μ(s) = tanh(x)·scale + bias for the actor's output x. Returns J and ∇J for
/// the actor's parameters ([`Mlp::parameters`] order), by the chain rule
/// written out: `critic` gives (Q, ∂J/∂μ) for g = ∂J/∂Q = −1/N, then
/// ∂J/∂x = ∂J/∂μ · scale · (1 − tanh² x) and [`Mlp::backward`]. The same
/// libtorch ops autograd runs, so the same numbers (a unit test compares them).
pub fn deterministic_policy_step(
    actor: &Mlp,
    s: &Tensor,
    scale: &Tensor,
    bias: &Tensor,
    critic: impl FnOnce(&Tensor, &Tensor) -> (Tensor, Tensor),
) -> (f64, Vec<Tensor>) {
    let trace = actor.trace(s);
    tch::no_grad(|| {
        let t = trace.output.tanh();
        let mu = &t * scale + bias;
        let n = s.size()[0];
        let (q, dj_dmu) = critic(&mu, &Tensor::full([n, 1], f64::from(-1.0f32 / n as f32), (Kind::Float, Device::Cpu)));
        let dj_dx = Tensor::tanh_backward(&(dj_dmu * scale), &t);
        (-q.mean(None).double_value(&[]), actor.backward(&trace, &dj_dx))
    })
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

    /// [`q`](Self::q) traced for [`backward`](Self::backward) (see [`Mlp::trace`]).
    pub fn trace(&self, s: &Tensor, a: &Tensor) -> Trace {
        self.0.trace(&Tensor::cat(&[s, a], 1))
    }

    /// The parameters, in the order [`backward`](Self::backward) returns their gradients.
    pub fn parameters(&self) -> Vec<Tensor> {
        self.0.parameters()
    }

    /// ∂L/∂θ given g = ∂L/∂Q of a [`trace`](Self::trace)d pass ([`Mlp::backward`]).
    pub fn backward(&self, trace: &Trace, grad_q: &Tensor) -> Vec<Tensor> {
        self.0.backward(trace, grad_q)
    }

    /// Q(s, a), batch × 1, and ∂L/∂a (batch × act_dim) for g = ∂L/∂Q, by the
    /// chain rule written out: the numbers autograd gives back-propagating
    /// [`q_frozen`](Self::q_frozen), without its graph.
    pub fn q_and_action_grad(&self, s: &Tensor, a: &Tensor, grad_q: &Tensor) -> (Tensor, Tensor) {
        let trace = self.trace(s, a);
        let grad_x = self.0.backward_input(&trace, grad_q);
        (trace.output, grad_x.narrow(1, s.size()[1], a.size()[1]))
    }

    /// A copy as variables of `path` (a target network).
    pub fn copy_to(&self, path: &nn::Path) -> QNetwork {
        QNetwork(self.0.copy_to(path))
    }
}

/// Twin critics Q1, Q2 (TD3, SAC) as one network: every layer holds both
/// critics' weights stacked, so one batched matmul (`baddbmm`) evaluates both.
/// At small batches an update pays per libtorch op rather than per FLOP, and
/// this halves the ops of every critic evaluation and its backward pass. The
/// parameters are the same numbers two separate [`QNetwork`]s would draw.
#[derive(Debug)]
pub struct TwinQ {
    layers: Vec<TwinLinear>,
}

/// One layer of both critics: h_i ← h_i W_iᵀ + b_i for i = 1, 2.
#[derive(Debug)]
pub struct TwinLinear {
    /// W₁ᵀ and W₂ᵀ stacked, 2 × in × out.
    pub weight: Tensor,
    /// b₁ and b₂ stacked, 2 × 1 × out.
    pub bias: Tensor,
}

impl TwinQ {
    /// Both critics, drawn one after the other from `rng` (each as [`QNetwork::new`] draws).
    pub fn new(
        path: &nn::Path,
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        let scratch = var_store();
        let q1 = QNetwork::new(&scratch.root().sub("q1"), obs_dim, act_dim, hidden, final_bound, rng);
        let q2 = QNetwork::new(&scratch.root().sub("q2"), obs_dim, act_dim, hidden, final_bound, rng);
        let layers =
            q1.0.layers()
                .iter()
                .zip(q2.0.layers())
                .enumerate()
                .map(|(i, (l1, l2))| {
                    let weight = Tensor::stack(&[l1.weight.detach().tr(), l2.weight.detach().tr()], 0).contiguous();
                    let bias = Tensor::stack(&[l1.bias.detach(), l2.bias.detach()], 0).unsqueeze(1);
                    TwinLinear::new(&path.sub(format!("l{i}")), &weight, &bias)
                })
                .collect();
        TwinQ { layers }
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[TwinLinear] {
        &self.layers
    }

    /// The parameters, in the order [`backward`](Self::backward) returns their gradients.
    pub fn parameters(&self) -> Vec<Tensor> {
        self.layers.iter().flat_map(|l| [l.weight.shallow_clone(), l.bias.shallow_clone()]).collect()
    }

    /// (Q1(s, a), Q2(s, a)) stacked, 2 × batch × 1.
    pub fn q(&self, s: &Tensor, a: &Tensor) -> Tensor {
        self.apply(s, a, |t| t.shallow_clone())
    }

    /// [`q`](Self::q) without an autograd graph, kept for [`backward`](Self::backward).
    pub fn trace(&self, s: &Tensor, a: &Tensor) -> Trace {
        let x = Tensor::cat(&[s, a], 1).expand([2, -1, -1], false);
        Trace::record(x, self.layers.len(), |k, h| self.layers[k].bias.baddbmm(h, &self.layers[k].weight, 1, 1))
    }

    /// ∂L/∂θ of both critics, in [`parameters`](Self::parameters) order, given
    /// g = ∂L/∂(Q1, Q2) (2 × batch × 1) of a [`trace`](Self::trace)d pass: per
    /// layer, ∂L/∂Wᵀ = hᵀg, ∂L/∂b = Σ_rows g, g ← (g W) ⊙ 1[h > 0], as batched
    /// matmuls over the two critics. The ops autograd runs for [`q`](Self::q),
    /// so the same numbers bit for bit (see [`Mlp::backward`]).
    pub fn backward(&self, trace: &Trace, grad_q: &Tensor) -> Vec<Tensor> {
        trace.backward(
            grad_q,
            |g, h| [h.transpose(1, 2).bmm(g), g.sum_dim_intlist(&[1i64][..], true, Kind::Float)],
            |k, g| self.input_grad(trace, k, g),
        )
    }

    /// ∂L/∂(input of layer k) from g = ∂L/∂(output of layer k): (g Wₖ) ⊙ 1[hₖ > 0].
    fn input_grad(&self, trace: &Trace, k: usize, g: &Tensor) -> Tensor {
        trace.relu_grad(k, g.bmm(&self.layers[k].weight.transpose(1, 2)))
    }

    /// min(Q1(s, a), Q2(s, a)), batch × 1.
    pub fn min_q(&self, s: &Tensor, a: &Tensor) -> Tensor {
        let q = self.q(s, a);
        q.select(0, 0).minimum(&q.select(0, 1))
    }

    /// [`min_q`](Self::min_q) as a function of `a` only: the critics' weights
    /// are detached (see [`QNetwork::q_frozen`]).
    pub fn min_q_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        let q = self.apply(s, a, Tensor::detach);
        q.select(0, 0).minimum(&q.select(0, 1))
    }

    /// min(Q1(s, a), Q2(s, a)) per row (n), and its gradient with respect to
    /// `a` (n × act_dim, row-major), by the chain rule written out (no autograd
    /// graph, no weight gradients): g ← (g Wₗ) ⊙ 1[hₗ > 0] from the output
    /// down, where hₗ is layer l's input. At a tie each critic gets half, as
    /// libtorch's `minimum` does. The same numbers as back-propagating
    /// [`min_q_frozen`](Self::min_q_frozen); the per-row choice of critic and
    /// the sum over the two are plain loops (on n numbers: cheaper than the
    /// dozen libtorch ops they would be).
    pub fn min_q_and_action_grad(&self, s: &Tensor, a: &Tensor) -> (Vec<f32>, Vec<f32>) {
        let trace = self.trace(s, a);
        let q = to_vec(&trace.output);
        let n = q.len() / 2;
        let (q1, q2) = q.split_at(n);
        // ∂min/∂Q1 per row (1, ½ at a tie, 0), then ∂min/∂Q2 = 1 − that.
        let first: Vec<f32> = q1
            .iter()
            .zip(q2)
            .map(|(x, y)| {
                if x < y {
                    1.0
                } else if x == y {
                    0.5
                } else {
                    0.0
                }
            })
            .collect();
        let g: Vec<f32> = first.iter().copied().chain(first.iter().map(|f| -f + 1.0)).collect();
        let g =
            tch::no_grad(|| trace.backward_input(&shaped(&g, &[2, n as i64, 1]), |k, g| self.input_grad(&trace, k, g)));
        let g = to_vec(&g);
        let (obs_dim, act_dim) = (s.size()[1] as usize, a.size()[1] as usize);
        let inputs = obs_dim + act_dim;
        // Σ over the two critics (from 0, as libtorch's sum adds), action columns only.
        let grad_a = (0..n * act_dim)
            .map(|k| {
                let (i, j) = (k / act_dim, obs_dim + k % act_dim);
                0.0 + g[i * inputs + j] + g[n * inputs + i * inputs + j]
            })
            .collect();
        let min_q =
            q1.iter().zip(q2).map(|(&x, &y)| if x.is_nan() || y.is_nan() { f32::NAN } else { x.min(y) }).collect();
        (min_q, grad_a)
    }

    /// Q1(s, a), batch × 1, and ∂L/∂a for g = ∂L/∂Q1 (TD3's policy loss), by
    /// the chain rule written out: the numbers autograd gives back-propagating
    /// [`q1_frozen`](Self::q1_frozen), without its graph.
    pub fn q1_and_action_grad(&self, s: &Tensor, a: &Tensor, grad_q: &Tensor) -> (Tensor, Tensor) {
        let first = |t: &Tensor| t.select(0, 0);
        let weight = |k: usize| first(&self.layers[k].weight);
        let x = Tensor::cat(&[s, a], 1);
        let trace = Trace::record(x, self.layers.len(), |k, h| first(&self.layers[k].bias).addmm(h, &weight(k)));
        let g = trace.backward_input(grad_q, |k, g| trace.relu_grad(k, g.mm(&weight(k).tr())));
        (trace.output, g.narrow(1, s.size()[1], a.size()[1]))
    }

    /// Q1(s, a) alone with its weights detached (TD3's policy loss), batch × 1.
    pub fn q1_frozen(&self, s: &Tensor, a: &Tensor) -> Tensor {
        let (last, hidden) = self.layers.split_last().expect("a critic has at least one layer");
        let first = |t: &Tensor| t.select(0, 0).detach();
        let x = Tensor::cat(&[s, a], 1);
        let h = hidden.iter().fold(x, |h, l| first(&l.bias).addmm(&h, &first(&l.weight)).relu());
        first(&last.bias).addmm(&h, &first(&last.weight))
    }

    /// The stacked critics on [s, a], each parameter passed through `param` first.
    fn apply(&self, s: &Tensor, a: &Tensor, param: impl Fn(&Tensor) -> Tensor) -> Tensor {
        let (last, hidden) = self.layers.split_last().expect("a critic has at least one layer");
        let x = Tensor::cat(&[s, a], 1).expand([2, -1, -1], false);
        let layer = |l: &TwinLinear, h: &Tensor| param(&l.bias).baddbmm(h, &param(&l.weight), 1, 1);
        let h = hidden.iter().fold(x, |h, l| layer(l, &h).relu_());
        layer(last, &h)
    }

    /// A copy as variables of `path` (the target critics).
    pub fn copy_to(&self, path: &nn::Path) -> TwinQ {
        let layers = self
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| TwinLinear::new(&path.sub(format!("l{i}")), &l.weight.detach(), &l.bias.detach()))
            .collect();
        TwinQ { layers }
    }
}

impl TwinLinear {
    fn new(path: &nn::Path, weight: &Tensor, bias: &Tensor) -> Self {
        TwinLinear { weight: path.var_copy("weight", weight), bias: path.var_copy("bias", bias) }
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
        for (name, t, o) in &pairs {
            assert!(
                o.numel() == t.numel() && [t, o].iter().all(|t| t.kind() == Kind::Float && t.is_contiguous()),
                "soft update of `{name}`: equally shaped contiguous f32 parameters"
            );
        }
        SoftUpdate { pairs: pairs.into_iter().map(|(_, t, o)| (t, o)).collect() }
    }

    /// θ' ← τθ + (1 − τ)θ' for every pair (as libtorch's `lerp_` computes it:
    /// θ' + τ(θ − θ') for τ < ½), one pass in Rust: a libtorch op per tensor costs more
    /// in dispatch than the arithmetic at these sizes.
    pub fn apply(&mut self, tau: f64) {
        let tau = tau as f32;
        for (target, online) in &self.pairs {
            let n = target.numel();
            // SAFETY: both are contiguous CPU f32 tensors of n elements (checked in
            // `new`; variables are updated in place, never re-laid out), distinct
            // variables of two stores owned by one agent, and not read by anything
            // while the agent updates itself.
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
    matrix(&standard_normal_values(rows * cols, rng), rows)
}

/// `n` standard normal draws from `rng`, the same numbers [`standard_normal`] puts in a matrix.
pub fn standard_normal_values(n: usize, rng: &mut Rng) -> Vec<f32> {
    (0..n).map(|_| rng.sample::<f32, _>(rand_distr::StandardNormal)).collect()
}

/// The network inputs of a replay batch as tensors, one row per transition:
/// s, a, s' (rewards, terminal flags and importance weights are used as numbers).
pub struct BatchTensors {
    /// Observations s, n × obs_dim.
    pub s: Tensor,
    /// Actions a, n × act_dim.
    pub a: Tensor,
    /// Next observations s', n × obs_dim.
    pub s2: Tensor,
}

impl BatchTensors {
    /// Copies a batch into tensors.
    pub fn new(batch: &crate::replay::Batch) -> Self {
        let n = batch.len();
        BatchTensors { s: matrix(&batch.obs, n), a: matrix(&batch.actions, n), s2: matrix(&batch.next_obs, n) }
    }
}

/// A CPU f32 matrix of `rows` rows from row-major data.
pub fn matrix(data: &[f32], rows: usize) -> Tensor {
    let cols = if rows == 0 { 0 } else { data.len() / rows };
    shaped(data, &[rows as i64, cols as i64])
}

/// A CPU f32 tensor of the given shape from row-major data: one libtorch call
/// (a slice then a `view` would be two, and an update makes a dozen of these).
pub fn shaped(data: &[f32], size: &[i64]) -> Tensor {
    assert_eq!(size.iter().product::<i64>(), data.len() as i64, "the shape holds the data");
    // SAFETY: the bytes of initialised f32s, read while `data` is borrowed (libtorch copies them).
    let bytes = unsafe { std::slice::from_raw_parts(data.as_ptr().cast::<u8>(), std::mem::size_of_val(data)) };
    Tensor::from_data_size(bytes, size, Kind::Float)
}

/// A CPU f32 row vector of constants, broadcastable over a batch.
pub fn row(values: &[f32]) -> Tensor {
    Tensor::from_slice(values).view([1, values.len() as i64])
}

/// Copies a tensor's values out (flattened, row-major).
pub fn to_vec(t: &Tensor) -> Vec<f32> {
    let n = t.numel();
    if n > 0 && t.kind() == Kind::Float && t.device() == Device::Cpu && t.is_contiguous() {
        // SAFETY: a contiguous CPU f32 tensor holds its n values from `data_ptr` on, and
        // nothing writes to it while `t` is borrowed here. (No libtorch op is dispatched:
        // the general path below costs four.)
        return unsafe { std::slice::from_raw_parts(t.data_ptr() as *const f32, n) }.to_vec();
    }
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
    fn twin_critics_are_two_critics_evaluated_at_once() {
        let vs = var_store();
        let (mut rng_twin, mut rng_single) = (crate::rng::seeded(3), crate::rng::seeded(3));
        let twin = TwinQ::new(&vs.root(), 3, 1, &[16, 8], 0.1, &mut rng_twin);
        let single = var_store();
        let q1 = QNetwork::new(&single.root().sub("q1"), 3, 1, &[16, 8], 0.1, &mut rng_single);
        let q2 = QNetwork::new(&single.root().sub("q2"), 3, 1, &[16, 8], 0.1, &mut rng_single);
        let s = standard_normal(5, 3, &mut rng_single);
        let a = standard_normal(5, 1, &mut rng_single).set_requires_grad(true);
        let close = |x: &Tensor, y: &Tensor| {
            let (x, y) = (to_vec(x), to_vec(y));
            x.len() == y.len() && x.iter().zip(&y).all(|(p, q)| (p - q).abs() < 1e-5)
        };
        let q = twin.q(&s, &a);
        assert!(close(&q.select(0, 0), &q1.q(&s, &a)) && close(&q.select(0, 1), &q2.q(&s, &a)));
        assert!(close(&twin.min_q(&s, &a), &q1.q(&s, &a).minimum(&q2.q(&s, &a))));
        assert!(close(&twin.q1_frozen(&s, &a), &q1.q(&s, &a)));
        // The frozen forms give the action its gradient and the weights none.
        twin.min_q_frozen(&s, &a).sum(Kind::Float).backward();
        twin.q1_frozen(&s, &a).sum(Kind::Float).backward();
        assert!(a.grad().defined());
        assert!(vs.trainable_variables().iter().all(|v| !v.grad().defined()), "no critic weight gradient");
        // The written-out action gradient is autograd's.
        let a2 = a.detach().set_requires_grad(true);
        twin.min_q_frozen(&s, &a2).sum(Kind::Float).backward();
        let (min, grad) = twin.min_q_and_action_grad(&s, &a);
        assert_eq!(min, to_vec(&twin.min_q(&s, &a)));
        assert_eq!(grad, to_vec(&a2.grad()), "the action gradient is autograd's, bit for bit");
    }

    /// The gradients autograd leaves in `params`' `.grad`, then cleared.
    fn autograd_grads(params: &[Tensor]) -> Vec<Vec<f32>> {
        let grads = params.iter().map(|p| to_vec(&p.grad())).collect();
        for p in params {
            let _ = p.grad().zero_();
        }
        grads
    }

    #[test]
    fn written_out_critic_gradients_are_autograds_bit_for_bit() {
        let mut rng = crate::rng::seeded(4);
        let (s, a) = (standard_normal(7, 3, &mut rng), standard_normal(7, 1, &mut rng));
        let y = standard_normal(7, 1, &mut rng);
        let weights = [0.5f32, 1.0, 0.25, 2.0, 1.0, 0.75, 1.5];
        let w = Tensor::from_slice(&weights).view([7, 1]);
        // The written-out δ, J and ∂J/∂Q against the libtorch expression of the loss.
        let error = |q: &Tensor, scale: f32| {
            let e = CriticError::new(q, &to_vec(&y), &weights, scale);
            assert_eq!(e.td, to_vec(&(q - &y)), "δ = Q − y");
            let loss = ((&w * (q - &y).square()).mean(None) * f64::from(scale)).double_value(&[]);
            assert!((e.loss - loss).abs() < 1e-6 * loss.abs().max(1.0), "J {} vs {loss}", e.loss);
            e.grad
        };
        // The critic losses of DDPG (scale 1, one critic), SAC (1) and TD3 (2, twin critics).
        let vs = var_store();
        let single = QNetwork::new(&vs.root(), 3, 1, &[16, 8], 0.1, &mut rng);
        (&w * (single.q(&s, &a) - &y).square()).mean(None).backward();
        let expected = autograd_grads(&single.parameters());
        let trace = single.trace(&s, &a);
        let got = single.backward(&trace, &error(&trace.output, 1.0));
        assert_eq!(got.iter().map(to_vec).collect::<Vec<_>>(), expected, "one critic");
        assert!(got.iter().zip(single.parameters()).all(|(g, p)| g.size() == p.size()));
        for scale in [1.0f32, 2.0] {
            let vs = var_store();
            let twin = TwinQ::new(&vs.root(), 3, 1, &[16, 8], 0.1, &mut rng);
            ((&w * (twin.q(&s, &a) - &y).square()).mean(None) * f64::from(scale)).backward();
            let expected = autograd_grads(&twin.parameters());
            let trace = twin.trace(&s, &a);
            let got = twin.backward(&trace, &error(&trace.output, scale));
            assert_eq!(got.iter().map(to_vec).collect::<Vec<_>>(), expected, "twin critics, scale {scale}");
            assert!(got.iter().zip(twin.parameters()).all(|(g, p)| g.size() == p.size()));
        }
    }

    #[test]
    fn written_out_mlp_gradients_are_autograds_bit_for_bit() {
        let mut rng = crate::rng::seeded(5);
        let vs = var_store();
        let mlp = Mlp::new(&vs.root(), 3, &[16, 8], 2, 0.1, &mut rng);
        let (x, g) = (standard_normal(6, 3, &mut rng), standard_normal(6, 2, &mut rng));
        (mlp.forward(&x) * &g).sum(Kind::Float).backward();
        let expected = autograd_grads(&mlp.parameters());
        let trace = mlp.trace(&x);
        assert_eq!(to_vec(&trace.output), to_vec(&mlp.forward(&x)));
        assert_eq!(mlp.backward(&trace, &g).iter().map(to_vec).collect::<Vec<_>>(), expected);
    }

    #[test]
    fn written_out_deterministic_policy_gradients_are_autograds_bit_for_bit() {
        let mut rng = crate::rng::seeded(6);
        let s = standard_normal(7, 3, &mut rng);
        let (scale, bias) = (row(&[2.0]), row(&[0.5]));
        let vs = var_store();
        let actor = Mlp::new(&vs.root().sub("actor"), 3, &[16, 8], 1, 0.5, &mut rng);
        let critic = QNetwork::new(&vs.root().sub("q"), 3, 1, &[16, 8], 0.5, &mut rng);
        let twin = TwinQ::new(&vs.root().sub("twin"), 3, 1, &[16, 8], 0.5, &mut rng);
        let mu = || squash(&actor.forward(&s), &scale, &bias);
        let check = |loss: Tensor, (got_loss, got): (f64, Vec<Tensor>), what: &str| {
            loss.backward();
            let expected = autograd_grads(&actor.parameters());
            assert_eq!(got_loss, loss.double_value(&[]), "{what}");
            assert_eq!(got.iter().map(to_vec).collect::<Vec<_>>(), expected, "{what}");
            assert!(expected.iter().flatten().any(|&g| g != 0.0), "{what}: a gradient to compare");
        };
        check(
            -critic.q_frozen(&s, &mu()).mean(None),
            deterministic_policy_step(&actor, &s, &scale, &bias, |mu, g| critic.q_and_action_grad(&s, mu, g)),
            "DDPG: −mean Q(s, μ(s))",
        );
        check(
            -twin.q1_frozen(&s, &mu()).mean(None),
            deterministic_policy_step(&actor, &s, &scale, &bias, |pi, g| twin.q1_and_action_grad(&s, pi, g)),
            "TD3: −mean Q1(s, π(s))",
        );
    }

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
