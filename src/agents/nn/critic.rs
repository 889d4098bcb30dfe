//! Critics Q_c(s, a), c = 1…N: an ensemble of MLPs on the concatenation
//! [s, a] with one output each (N = 1 for DDPG, 2 for the twin critics of
//! TD3 and SAC, more for REDQ-style ensembles), or one critic with the
//! logits of a value distribution as its outputs (D4PG's).

use super::mlp::{Mlp, MlpShape, Pass};
use super::Activation;
use crate::rng::Rng;

/// An ensemble of critics.
#[derive(Debug, Clone)]
pub struct Critic {
    net: Mlp,
    act_dim: usize,
}

impl Critic {
    /// `members` critics of `obs_dim` + `act_dim` inputs, drawn one after the
    /// other (each as a single critic would draw); last layer U(±`final_bound`).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        members: usize,
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        Self::with_outputs(obs_dim, act_dim, hidden, members, 1, final_bound, rng)
    }

    /// [`new`](Self::new) with `outputs` outputs per member (a value distribution's logits).
    pub fn with_outputs(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        members: usize,
        outputs: usize,
        final_bound: f64,
        rng: &mut Rng,
    ) -> Self {
        let shape =
            MlpShape { inputs: obs_dim + act_dim, hidden, outputs, members, activation: Activation::Relu, final_bound };
        Critic { net: Mlp::new(&shape, rng), act_dim }
    }

    /// The network (every member).
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    /// The network, to write its parameters.
    pub fn net_mut(&mut self) -> &mut Mlp {
        &mut self.net
    }

    /// Members of the ensemble.
    pub fn members(&self) -> usize {
        self.net.members()
    }

    /// Q_c(s, a) of every member for `rows` rows, kept in `pass` for
    /// [`backward`](Self::backward): members × rows in its output.
    pub fn q(&self, s: &[f32], a: &[f32], rows: usize, pass: &mut Pass) {
        self.q_of(s, a, rows, self.members(), pass);
    }

    /// Q_c(s, a) of the first `members` members.
    fn q_of(&self, s: &[f32], a: &[f32], rows: usize, members: usize, pass: &mut Pass) {
        pass.set_state_actions(s, a, rows, members);
        self.net.forward(pass, members);
    }

    /// ∂L/∂θ into `grads` for g = ∂L/∂Q (members × rows) of a [`q`](Self::q)
    /// pass; with `grad_s`, also ∂L/∂s (rows × obs_dim, the members' summed
    /// from the first, as autograd adds them) into it.
    pub fn backward(&self, pass: &mut Pass, grad_q: &[f32], grads: &mut [f32], grad_s: Option<&mut Vec<f32>>) {
        let rows = pass.rows();
        let Some(grad_s) = grad_s else {
            return self.net.backward(pass, rows, grad_q, grads);
        };
        let members = self.members();
        let inputs = self.net.inputs();
        let g = self.net.backward_to_input(pass, rows, grad_q, grads);
        let obs_dim = inputs - self.act_dim;
        grad_s.clear();
        for i in 0..rows {
            for j in 0..obs_dim {
                grad_s.push((0..members).fold(0.0, |sum, c| sum + g[(c * rows + i) * inputs + j]));
            }
        }
    }

    /// min_c Q_c(s, a) per row into `min` (NaN where any is NaN, as libtorch's `minimum`).
    pub fn min_q(&self, s: &[f32], a: &[f32], rows: usize, pass: &mut Pass, min: &mut Vec<f32>) {
        self.q(s, a, rows, pass);
        min.clear();
        min.extend((0..rows).map(|i| self.min_at(pass.output(), rows, i, &mut [])));
    }

    /// min_c Q_c at row i of `q` (members × rows), folded as libtorch's
    /// `minimum` pairs them; with `weights` (one per member) it also writes
    /// ∂min/∂Q_c: at a tie the two sides get half each, as `minimum` splits it.
    fn min_at(&self, q: &[f32], rows: usize, i: usize, weights: &mut [f32]) -> f32 {
        let mut min = q[i];
        if let Some(w) = weights.first_mut() {
            *w = 1.0;
        }
        for c in 1..self.members() {
            let x = q[c * rows + i];
            let (keep, take) = if min < x {
                (1.0, 0.0)
            } else if min == x {
                (0.5, 0.5)
            } else {
                (0.0, 1.0)
            };
            if !weights.is_empty() {
                weights[..c].iter_mut().for_each(|w| *w *= keep);
                weights[c] = take;
            }
            min = if min.is_nan() || x.is_nan() { f32::NAN } else { min.min(x) };
        }
        min
    }

    /// min_c Q_c(s, a) per row into `min` and its gradient with respect to
    /// `a` (rows × act_dim) into `grad_a`, by the chain rule written out (no
    /// weight gradients): the members' gradients weighted by ∂min/∂Q_c, summed.
    pub fn min_q_and_action_grad(
        &self,
        s: &[f32],
        a: &[f32],
        rows: usize,
        pass: &mut Pass,
        work: &mut MinWork,
        min: &mut Vec<f32>,
        grad_a: &mut Vec<f32>,
    ) {
        let members = self.members();
        self.q(s, a, rows, pass);
        min.clear();
        work.grad_q.sized(members * rows);
        work.weights.resize(members, 0.0);
        for i in 0..rows {
            min.push(self.min_at(pass.output(), rows, i, &mut work.weights));
            for c in 0..members {
                work.grad_q[c * rows + i] = work.weights[c];
            }
        }
        let g = self.net.backward_input(pass, &work.grad_q);
        // Σ over the members (from 0, as libtorch's sum adds), action columns only.
        let inputs = self.net.inputs();
        grad_a.clear();
        for i in 0..rows {
            for j in inputs - self.act_dim..inputs {
                grad_a.push((0..members).fold(0.0, |sum, c| sum + g[(c * rows + i) * inputs + j]));
            }
        }
    }

    /// Q_1(s, a) per row (in `pass`'s output) and ∂L/∂a (rows × act_dim)
    /// into `grad_a` for g = ∂L/∂Q_1, by the chain rule written out; the other
    /// members are not evaluated (DDPG's and TD3's policy loss).
    pub fn first_q_and_action_grad(
        &self,
        s: &[f32],
        a: &[f32],
        rows: usize,
        grad_q: &[f32],
        pass: &mut Pass,
        grad_a: &mut Vec<f32>,
    ) {
        self.first_q(s, a, rows, pass);
        self.first_action_grad(pass, grad_q, grad_a);
    }

    /// The first member's outputs for `rows` rows (rows × outputs, in `pass`'s
    /// output), kept for [`first_action_grad`](Self::first_action_grad).
    pub fn first_q(&self, s: &[f32], a: &[f32], rows: usize, pass: &mut Pass) {
        self.q_of(s, a, rows, 1, pass);
    }

    /// ∂L/∂a (rows × act_dim) into `grad_a` for g = ∂L/∂(outputs) of a
    /// [`first_q`](Self::first_q) pass, by the chain rule written out (no weight gradients).
    pub fn first_action_grad(&self, pass: &mut Pass, grad_q: &[f32], grad_a: &mut Vec<f32>) {
        let g = self.net.backward_input(pass, grad_q);
        let inputs = self.net.inputs();
        grad_a.clear();
        for row in g.chunks_exact(inputs) {
            grad_a.extend_from_slice(&row[inputs - self.act_dim..]);
        }
    }
}

/// Scratch of [`Critic::min_q_and_action_grad`].
#[derive(Debug, Default)]
pub struct MinWork {
    grad_q: super::Buffer,
    weights: Vec<f32>,
}
