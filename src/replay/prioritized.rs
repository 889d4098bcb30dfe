//! Proportional prioritized experience replay (Schaul et al. 2016, §3.3).
//!
//! Transition i is sampled with probability P(i) = p_i / Σ_k p_k, where
//! p_i = (|δ_i| + ε)^α after its last update and new transitions get the
//! largest priority seen so far (so each is replayed at least once soon).
//! The bias is corrected by importance weights w_i = (N·P(i))^−β / max_k w_k,
//! normalised by the largest weight over the whole buffer (from the min-tree),
//! with β annealed linearly from β_start to 1 over `beta_frames` env steps.
//! A batch is drawn stratified: one sample in each of `batch_size` equal
//! segments of the total priority mass.

use super::{Batch, ReplayBuffer, Ring, SumTree, Transition};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::math;
use crate::rng::Rng;
use crate::spec::PrioritizedSpec;
use rand::Rng as _;

/// A ring buffer with a sum-tree and a min-tree of priorities.
#[derive(Debug, Clone)]
pub struct PrioritizedReplay {
    ring: Ring,
    tree: SumTree,
    alpha: f64,
    beta_start: f64,
    beta_frames: f64,
    eps: f64,
    /// Largest priority p = (|δ| + ε)^α given so far (1 before any update).
    max_priority: f64,
    /// Transitions pushed so far (= environment steps), for the β schedule.
    frames: u64,
}

impl PrioritizedReplay {
    /// An empty buffer of `capacity` transitions.
    pub fn new(capacity: usize, obs_dim: usize, action_dim: usize, spec: &PrioritizedSpec) -> Self {
        Self::with_ring(Ring::new(capacity, obs_dim, action_dim, false), spec)
    }

    /// A buffer on the empty storage `ring`.
    pub fn with_ring(ring: Ring, spec: &PrioritizedSpec) -> Self {
        PrioritizedReplay {
            tree: SumTree::new(ring.capacity()),
            ring,
            alpha: spec.alpha,
            beta_start: spec.beta_start,
            beta_frames: spec.beta_frames,
            eps: spec.eps,
            max_priority: 1.0,
            frames: 0,
        }
    }

    /// β now: β_start + (1 − β_start)·min(1, frames / beta_frames).
    pub fn beta(&self) -> f64 {
        self.beta_start + (1.0 - self.beta_start) * (self.frames as f64 / self.beta_frames).min(1.0)
    }

    /// The priority p_i of stored transition `i`.
    pub fn priority(&self, i: usize) -> f64 {
        self.tree.get(i)
    }
}

impl ReplayBuffer for PrioritizedReplay {
    fn push(&mut self, t: Transition<'_>) {
        let slot = self.ring.push(t);
        self.tree.set(slot, self.max_priority);
        self.frames += 1;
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
        self.ring.bytes() + self.tree.bytes()
    }

    fn sample(&mut self, batch_size: usize, rng: &mut Rng, batch: &mut Batch) {
        assert!(self.ring.len() > 0, "sampling from an empty replay buffer");
        let total = self.tree.total();
        let segment = total / batch_size as f64;
        batch.indices.clear();
        for k in 0..batch_size {
            let mass = segment * (k as f64 + rng.random::<f64>());
            batch.indices.push(self.tree.find_prefix(mass));
        }
        let n = self.ring.len() as f64;
        let beta = self.beta();
        let max_weight = math::pow(n * self.tree.min() / total, -beta);
        batch.weights.clear();
        for &i in &batch.indices {
            let weight = math::pow(n * self.tree.get(i) / total, -beta) / max_weight;
            batch.weights.push(weight as f32);
        }
        self.ring.gather(batch);
    }

    fn update_priorities(&mut self, indices: &[usize], td_errors: &[f32]) {
        assert_eq!(indices.len(), td_errors.len());
        for (&i, &delta) in indices.iter().zip(td_errors) {
            let p = math::pow(f64::from(delta).abs() + self.eps, self.alpha);
            // A non-finite TD error must not poison the tree; the run fails on its loss anyway.
            let p = if p.is_finite() { p } else { self.max_priority };
            self.tree.set(i, p);
            self.max_priority = self.max_priority.max(p);
        }
    }
}

/// The transitions, their priorities (the tree is rebuilt from its leaves),
/// the largest priority so far and the frame count of the β schedule.
impl Persist for PrioritizedReplay {
    fn save(&self, w: &mut StateWriter) {
        self.ring.save(w);
        w.section("priorities");
        w.f64s(self.tree.leaves(self.ring.len()));
        w.f64(self.max_priority);
        w.u64(self.frames);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.ring.restore(r)?;
        r.section("priorities")?;
        let leaves = r.f64s()?;
        if leaves.len() != self.ring.len() || leaves.iter().any(|p| !(p.is_finite() && *p >= 0.0)) {
            return Err(Corrupt(format!(
                "{} priorities for {} transitions, or a bad one",
                leaves.len(),
                self.ring.len()
            )));
        }
        self.tree.rebuild(&leaves);
        self.max_priority = r.f64()?;
        self.frames = r.u64()?;
        Ok(())
    }
}
