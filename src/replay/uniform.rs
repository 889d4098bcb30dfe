//! Uniform experience replay: every stored transition equally likely.

use super::{Batch, ReplayBuffer, Ring, Transition};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::rng::Rng;
use rand::Rng as _;

/// A ring buffer sampled uniformly with replacement; importance weights are 1.
#[derive(Debug, Clone)]
pub struct UniformReplay {
    ring: Ring,
}

impl UniformReplay {
    /// An empty buffer of `capacity` transitions.
    pub fn new(capacity: usize, obs_dim: usize, action_dim: usize) -> Self {
        Self::with_ring(Ring::new(capacity, obs_dim, action_dim, false))
    }

    /// A buffer on the empty storage `ring`.
    pub fn with_ring(ring: Ring) -> Self {
        UniformReplay { ring }
    }
}

impl ReplayBuffer for UniformReplay {
    fn push(&mut self, t: Transition<'_>) {
        self.ring.push(t);
    }

    fn len(&self) -> usize {
        self.ring.len()
    }

    fn capacity(&self) -> usize {
        self.ring.capacity()
    }

    fn oldest_obs(&self) -> Option<&[f32]> {
        self.ring.oldest_obs()
    }

    fn bytes(&self) -> usize {
        self.ring.bytes()
    }

    fn sample(&mut self, batch_size: usize, rng: &mut Rng, batch: &mut Batch) {
        assert!(self.ring.len() > 0, "sampling from an empty replay buffer");
        batch.indices.clear();
        batch.indices.extend((0..batch_size).map(|_| rng.random_range(0..self.ring.len())));
        batch.weights.clear();
        batch.weights.resize(batch_size, 1.0);
        self.ring.gather(batch);
    }

    fn update_priorities(&mut self, _indices: &[usize], _td_errors: &[f32]) {}
}

impl Persist for UniformReplay {
    fn save(&self, w: &mut StateWriter) {
        self.ring.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.ring.restore(r)
    }
}
