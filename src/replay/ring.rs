//! Contiguous ring storage of transitions, shared by both replay buffers.
//!
//! One flat `Vec<f32>` per field (no allocation per transition); it grows up
//! to `capacity` transitions, then the oldest is overwritten.

use super::{Batch, Transition};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};

/// Transitions (s, a, r, s', done) in flat f32 arrays.
#[derive(Debug, Clone)]
pub struct Ring {
    capacity: usize,
    obs_dim: usize,
    action_dim: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    dones: Vec<f32>,
    /// γ^m per transition, for buffers of multi-step transitions.
    discounts: Option<Vec<f32>>,
}

impl Ring {
    /// Empty storage for up to `capacity` transitions of the given
    /// dimensions, keeping their discounts when `with_discounts`.
    pub fn new(capacity: usize, obs_dim: usize, action_dim: usize, with_discounts: bool) -> Self {
        assert!(capacity >= 1, "replay capacity must be at least 1");
        Ring {
            capacity,
            obs_dim,
            action_dim,
            len: 0,
            next: 0,
            obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            next_obs: Vec::new(),
            dones: Vec::new(),
            discounts: with_discounts.then(Vec::new),
        }
    }

    /// Stores a transition; returns the slot it went to.
    pub fn push(&mut self, t: Transition<'_>) -> usize {
        assert_eq!(t.obs.len(), self.obs_dim, "observation length");
        assert_eq!(t.next_obs.len(), self.obs_dim, "next observation length");
        assert_eq!(t.action.len(), self.action_dim, "action length");
        let slot = self.next;
        let done = if t.done { 1.0 } else { 0.0 };
        if self.len < self.capacity {
            self.obs.extend_from_slice(t.obs);
            self.actions.extend_from_slice(t.action);
            self.rewards.push(t.reward);
            self.next_obs.extend_from_slice(t.next_obs);
            self.dones.push(done);
            if let Some(d) = &mut self.discounts {
                d.push(t.discount);
            }
            self.len += 1;
        } else {
            let (o, a) = (slot * self.obs_dim, slot * self.action_dim);
            self.obs[o..o + self.obs_dim].copy_from_slice(t.obs);
            self.actions[a..a + self.action_dim].copy_from_slice(t.action);
            self.rewards[slot] = t.reward;
            self.next_obs[o..o + self.obs_dim].copy_from_slice(t.next_obs);
            self.dones[slot] = done;
            if let Some(d) = &mut self.discounts {
                d[slot] = t.discount;
            }
        }
        self.next = (slot + 1) % self.capacity;
        slot
    }

    /// Transitions stored (≤ capacity).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Maximum number of transitions.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The observation of the oldest transition held (the next overwritten).
    pub fn oldest_obs(&self) -> Option<&[f32]> {
        let slot = if self.len < self.capacity { 0 } else { self.next };
        (self.len > 0).then(|| &self.obs[slot * self.obs_dim..][..self.obs_dim])
    }

    /// Bytes the stored transitions take.
    pub fn bytes(&self) -> usize {
        let fields = [&self.obs, &self.actions, &self.rewards, &self.next_obs, &self.dones];
        4 * (fields.iter().map(|f| f.len()).sum::<usize>() + self.discounts.as_ref().map_or(0, Vec::len))
    }

    /// Length of an observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Length of an action.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Copies the transitions at `batch.indices` into the batch's arrays (reused, not reallocated).
    pub fn gather(&self, batch: &mut Batch) {
        batch.obs.clear();
        batch.actions.clear();
        batch.rewards.clear();
        batch.next_obs.clear();
        batch.dones.clear();
        batch.discounts.clear();
        // Element by element: a few floats per transition, where a copy call costs more than the copy.
        for &i in &batch.indices {
            let (o, a) = (i * self.obs_dim, i * self.action_dim);
            batch.obs.extend(self.obs[o..o + self.obs_dim].iter().copied());
            batch.actions.extend(self.actions[a..a + self.action_dim].iter().copied());
            batch.rewards.push(self.rewards[i]);
            batch.next_obs.extend(self.next_obs[o..o + self.obs_dim].iter().copied());
            batch.dones.push(self.dones[i]);
        }
        if let Some(d) = &self.discounts {
            batch.discounts.extend(batch.indices.iter().map(|&i| d[i]));
        }
    }
}

/// The stored transitions (only the filled part) and the write position; the
/// discounts after the other fields, only in a buffer that keeps them.
impl Persist for Ring {
    fn save(&self, w: &mut StateWriter) {
        w.section("ring");
        w.u64(self.len as u64);
        w.u64(self.next as u64);
        for field in [&self.obs, &self.actions, &self.rewards, &self.next_obs, &self.dones] {
            w.f32s(field);
        }
        if let Some(d) = &self.discounts {
            w.f32s(d);
        }
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.section("ring")?;
        let (len, next) = (r.usize()?, r.usize()?);
        if len > self.capacity || next >= self.capacity || (len < self.capacity && next != len) {
            return Err(Corrupt(format!("replay ring of {len} transitions at {next}, capacity {}", self.capacity)));
        }
        let widths = [self.obs_dim, self.action_dim, 1, self.obs_dim, 1, 1];
        let kept = if self.discounts.is_some() { 6 } else { 5 };
        let mut fields: Vec<Vec<f32>> = Vec::with_capacity(kept);
        for &width in &widths[..kept] {
            let field = r.f32s()?;
            if field.len() != len * width {
                return Err(Corrupt(format!("replay field of {} values, expected {}", field.len(), len * width)));
            }
            fields.push(field);
        }
        let mut fields = fields.into_iter();
        let mut take = || fields.next().expect("every field read");
        (self.obs, self.actions, self.rewards, self.next_obs, self.dones) = (take(), take(), take(), take(), take());
        if self.discounts.is_some() {
            self.discounts = Some(take());
        }
        (self.len, self.next) = (len, next);
        Ok(())
    }
}
