//! Experience replay: a `ReplayBuffer` trait and its two kinds.

mod frames;
mod n_step;
mod pixel_replay;
mod prioritized;
mod ring;
mod sum_tree;
mod uniform;

pub use frames::{FrameStore, REFERENCE_LEN};
pub use n_step::NStep;
pub use pixel_replay::PixelReplay;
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
    /// A pixel run's stacks of s, assembled when sampled ([`PixelReplay`]):
    /// batch × size × size × channels bytes (else empty).
    pub pixels: Vec<u8>,
    /// A pixel run's stacks of s', as `pixels`.
    pub next_pixels: Vec<u8>,
    /// s' as the target critics read it, where it differs from `next_obs`
    /// (a pixel agent's target encoder's features; else empty).
    pub target_next_obs: Vec<f32>,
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

    /// s' for the target critics: `target_next_obs`, or `next_obs` where that is empty.
    pub fn critic_next_obs(&self) -> &[f32] {
        if self.target_next_obs.is_empty() {
            &self.next_obs
        } else {
            &self.target_next_obs
        }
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
    /// Bytes the buffer holds: its transitions, their priorities, a pixel replay's pictures.
    fn bytes(&self) -> usize;
    /// The observation of the oldest transition held, the next to be
    /// overwritten (`None` when empty or not known).
    fn oldest_obs(&self) -> Option<&[f32]> {
        None
    }
    /// A pixel run's store of pictures, which its transitions refer to (`None`: observations are stored whole).
    fn frames_mut(&mut self) -> Option<&mut FrameStore> {
        None
    }
    /// Fills `batch` with `batch_size` transitions drawn from `rng`, with their
    /// importance weights and slots. Panics if the buffer is empty.
    fn sample(&mut self, batch_size: usize, rng: &mut Rng, batch: &mut Batch);
    /// Updates the priorities of the sampled `indices` from their TD errors δ
    /// (a no-op for uniform replay).
    fn update_priorities(&mut self, indices: &[usize], td_errors: &[f32]);
}

/// The replay buffer a RunSpec asks for; D4PG's keeps each transition's
/// discount. A pixel run's stores references to its pictures ([`PixelReplay`]).
pub fn make(spec: &RunSpec, obs_dim: usize, action_dim: usize) -> Box<dyn ReplayBuffer> {
    let pixels = spec.pixel_settings();
    let stored_dim = if pixels.is_some() { REFERENCE_LEN } else { obs_dim };
    let ring = Ring::new(spec.replay_max_size, stored_dim, action_dim, spec.algorithm == Algorithm::D4pg);
    let buffer: Box<dyn ReplayBuffer> = match spec.replay {
        ReplayKind::Uniform => Box::new(UniformReplay::with_ring(ring)),
        ReplayKind::Prioritized => Box::new(PrioritizedReplay::with_ring(ring, &spec.prioritized)),
    };
    match pixels {
        Some(settings) => Box::new(PixelReplay::new(buffer, settings)),
        None => buffer,
    }
}
