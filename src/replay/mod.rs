//! Experience replay: a `ReplayBuffer` trait and its two kinds.

mod frames;
mod n_step;
mod prioritized;
mod ring;
mod sum_tree;
mod uniform;

pub use frames::FrameStore;
pub use n_step::NStep;
pub use prioritized::PrioritizedReplay;
pub use ring::Ring;
pub use sum_tree::SumTree;
pub use uniform::UniformReplay;

use crate::checkpoint::Persist;
use crate::rng::Rng;
use crate::spec::{Algorithm, ReplayKind, RunSpec};

/// One transition (s, a, r, s', done), borrowed from the training loop.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a> {
    /// Observation s.
    pub obs: &'a [f32],
    /// Action a taken in s.
    pub action: &'a [f32],
    /// Reward r.
    pub reward: f32,
    /// Observation s' after the action.
    pub next_obs: &'a [f32],
    /// s' is terminal (not a time-limit truncation): the Bellman target stops here.
    pub done: bool,
    /// γ^m for s' m steps after s (γ for one step): stored only by a buffer
    /// made for multi-step transitions ([`make`] for D4PG).
    pub discount: f32,
}

/// A sampled batch, row-major: `obs` is batch × obs_dim, and so on. Reused
/// between samples so sampling allocates nothing once warm.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// Observations s.
    pub obs: Vec<f32>,
    /// Actions a.
    pub actions: Vec<f32>,
    /// Rewards r.
    pub rewards: Vec<f32>,
    /// Next observations s'.
    pub next_obs: Vec<f32>,
    /// 1.0 where s' is terminal, else 0.0.
    pub dones: Vec<f32>,
    /// γ^m of each transition, where the buffer keeps them (else empty).
    pub discounts: Vec<f32>,
    /// Importance-sampling weights (all 1 for uniform replay).
    pub weights: Vec<f32>,
    /// Slots of the sampled transitions, for `update_priorities`.
    pub indices: Vec<usize>,
}

impl Batch {
    /// Number of transitions in the batch.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
}

/// A store of transitions that training samples batches from.
pub trait ReplayBuffer: Send + Persist {
    /// Stores a transition, overwriting the oldest once full.
    fn push(&mut self, t: Transition<'_>);
    /// Transitions stored.
    fn len(&self) -> usize;
    /// Whether nothing is stored yet.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Maximum number of transitions stored.
    fn capacity(&self) -> usize;
    /// Fills `batch` with `batch_size` transitions drawn from `rng`, with their
    /// importance weights and slots. Panics if the buffer is empty.
    fn sample(&mut self, batch_size: usize, rng: &mut Rng, batch: &mut Batch);
    /// Updates the priorities of the sampled `indices` from their TD errors δ
    /// (a no-op for uniform replay).
    fn update_priorities(&mut self, indices: &[usize], td_errors: &[f32]);
}

/// The replay buffer a RunSpec asks for; D4PG's keeps each transition's discount.
pub fn make(spec: &RunSpec, obs_dim: usize, action_dim: usize) -> Box<dyn ReplayBuffer> {
    let ring = Ring::new(spec.replay_max_size, obs_dim, action_dim, spec.algorithm == Algorithm::D4pg);
    match spec.replay {
        ReplayKind::Uniform => Box::new(UniformReplay::with_ring(ring)),
        ReplayKind::Prioritized => Box::new(PrioritizedReplay::with_ring(ring, &spec.prioritized)),
    }
}
