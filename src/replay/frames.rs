//! The pictures of a pixel run's replay, each stored once as uint8.
//!
//! Every picture an actor sees gets the next id (a u64 counting from 0); a
//! transition refers to its observation and its next observation by the id
//! of each one's newest picture, and a stack of `frames` pictures is put
//! together when sampled: the pictures with ids id − frames + 1 … id, those
//! before the episode's first picture replaced by it (the reset padding of
//! [`crate::envs::pixels`]). So consecutive transitions share their pictures
//! and a reset's picture is stored once. The replay buffers store each id as
//! two f32 of 24 bits each ([`FrameStore::reference`]), so uniform,
//! prioritized and N-step replay work on pixel runs unchanged.
//!
//! Pictures are kept from the oldest one a live transition may need:
//! [`FrameStore::release_before`] drops the older ones as the replay
//! overwrites its oldest transitions.

use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use std::collections::VecDeque;

/// Values of a transition's reference to its pictures (an id in two parts).
pub const REFERENCE_LEN: usize = 2;

/// The pictures of a replay, each once.
#[derive(Debug, Clone)]
pub struct FrameStore {
    picture_len: usize,
    frames: usize,
    /// Id of the first picture held.
    first: u64,
    /// The pictures held, ids first, first + 1, …
    pictures: VecDeque<Vec<u8>>,
    /// Each held picture's episode's first id.
    episode_start: VecDeque<u64>,
    /// Id of the current episode's first picture.
    current_start: u64,
}

impl FrameStore {
    /// An empty store of pictures of `picture_len` bytes, stacked `frames` at a time.
    pub fn new(picture_len: usize, frames: usize) -> Self {
        assert!(picture_len >= 1 && frames >= 1, "a picture of some bytes, stacks of one or more");
        FrameStore {
            picture_len,
            frames,
            first: 0,
            pictures: VecDeque::new(),
            episode_start: VecDeque::new(),
            current_start: 0,
        }
    }

    /// The id the next picture gets.
    pub fn next_id(&self) -> u64 {
        self.first + self.pictures.len() as u64
    }

    /// Stores an episode's first picture; returns its id.
    pub fn begin_episode(&mut self, picture: &[u8]) -> u64 {
        self.current_start = self.next_id();
        self.push(picture)
    }

    /// Stores the next picture of the current episode; returns its id.
    pub fn push(&mut self, picture: &[u8]) -> u64 {
        assert_eq!(picture.len(), self.picture_len, "a picture of {} bytes", self.picture_len);
        let id = self.next_id();
        self.pictures.push_back(picture.to_vec());
        self.episode_start.push_back(self.current_start);
        id
    }

    /// Drops the pictures no stack ending at `oldest` or later needs (the ones
    /// before `oldest` − frames + 1, and before its episode's first picture).
    pub fn release_before(&mut self, oldest: u64) {
        let Some(start) = self.start_of(oldest) else { return };
        let keep_from = oldest.saturating_sub(self.frames as u64 - 1).max(start);
        while self.first < keep_from && !self.pictures.is_empty() {
            self.pictures.pop_front();
            self.episode_start.pop_front();
            self.first += 1;
        }
    }

    fn start_of(&self, id: u64) -> Option<u64> {
        let at = id.checked_sub(self.first)? as usize;
        self.episode_start.get(at).copied()
    }

    /// The picture with `id`.
    ///
    /// # Panics
    /// If it was released or is not stored yet.
    pub fn picture(&self, id: u64) -> &[u8] {
        let at = id.checked_sub(self.first).map(|a| a as usize).filter(|&a| a < self.pictures.len());
        let at = at.unwrap_or_else(|| panic!("picture {id} is not held (held: {}..{})", self.first, self.next_id()));
        &self.pictures[at]
    }

    /// The stack ending at picture `id`, oldest first, with the reset padding.
    pub fn stack(&self, id: u64) -> impl Iterator<Item = &[u8]> {
        let start = self.start_of(id).unwrap_or_else(|| panic!("picture {id} is not held"));
        let k = self.frames as u64;
        (0..k).map(move |i| self.picture((id + i + 1).saturating_sub(k).max(start)))
    }

    /// `id` as a transition stores it: two f32 holding 24 bits each, exact.
    pub fn reference(id: u64) -> [f32; REFERENCE_LEN] {
        assert!(id < 1 << 48, "picture ids below 2⁴⁸");
        [(id >> 24) as f32, (id & 0xff_ffff) as f32]
    }

    /// The id a [`FrameStore::reference`] holds.
    pub fn id_of(reference: &[f32]) -> u64 {
        ((reference[0] as u64) << 24) | reference[1] as u64
    }

    /// Bytes the pictures take (what a pixel run's replay adds to its transitions).
    pub fn picture_bytes(&self) -> usize {
        self.pictures.len() * self.picture_len
    }

    /// Pictures held.
    pub fn len(&self) -> usize {
        self.pictures.len()
    }

    /// Whether no picture is held.
    pub fn is_empty(&self) -> bool {
        self.pictures.is_empty()
    }
}

impl Persist for FrameStore {
    fn save(&self, w: &mut StateWriter) {
        w.section("frames");
        w.u64(self.picture_len as u64);
        w.u64(self.frames as u64);
        w.u64(self.first);
        w.u64(self.current_start);
        w.u64(self.pictures.len() as u64);
        for (picture, start) in self.pictures.iter().zip(&self.episode_start) {
            w.u64(*start);
            w.bytes(picture);
        }
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        r.section("frames")?;
        let (picture_len, frames) = (r.usize()?, r.usize()?);
        if (picture_len, frames) != (self.picture_len, self.frames) {
            return Err(Corrupt(format!(
                "frames: pictures of {picture_len} bytes in stacks of {frames}, expected {} and {}",
                self.picture_len, self.frames
            )));
        }
        self.first = r.u64()?;
        self.current_start = r.u64()?;
        let n = r.usize()?;
        self.pictures.clear();
        self.episode_start.clear();
        for _ in 0..n {
            self.episode_start.push_back(r.u64()?);
            let picture = r.bytes()?;
            if picture.len() != picture_len {
                return Err(Corrupt(format!("frames: a picture of {} bytes, expected {picture_len}", picture.len())));
            }
            self.pictures.push_back(picture.to_vec());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn picture(v: u8) -> Vec<u8> {
        vec![v; 4]
    }

    fn stack(store: &FrameStore, id: u64) -> Vec<u8> {
        store.stack(id).map(|p| p[0]).collect()
    }

    #[test]
    fn stacks_are_padded_with_the_episodes_first_picture_and_pictures_are_stored_once() {
        let mut store = FrameStore::new(4, 3);
        let a0 = store.begin_episode(&picture(10));
        let a1 = store.push(&picture(11));
        let a2 = store.push(&picture(12));
        let a3 = store.push(&picture(13));
        let b0 = store.begin_episode(&picture(20));
        let b1 = store.push(&picture(21));
        assert_eq!((a0, a3, b0, b1), (0, 3, 4, 5));
        assert_eq!(stack(&store, a0), [10, 10, 10]);
        assert_eq!(stack(&store, a1), [10, 10, 11]);
        assert_eq!(stack(&store, a2), [10, 11, 12]);
        assert_eq!(stack(&store, a3), [11, 12, 13]);
        // A new episode never reaches into the last one.
        assert_eq!(stack(&store, b0), [20, 20, 20]);
        assert_eq!(stack(&store, b1), [20, 20, 21]);
        assert_eq!(store.picture_bytes(), 6 * 4, "six pictures seen, six stored");
    }

    #[test]
    fn releasing_keeps_what_the_oldest_stack_needs() {
        let mut store = FrameStore::new(4, 3);
        store.begin_episode(&picture(0));
        for v in 1..10 {
            store.push(&picture(v));
        }
        store.release_before(6);
        assert_eq!(store.len(), 6, "ids 4..=9: the stack ending at 6 needs 4 and 5");
        assert_eq!(stack(&store, 6), [4, 5, 6]);
        // Near an episode's start, its first picture is the oldest needed.
        let b = store.begin_episode(&picture(50));
        store.push(&picture(51));
        store.release_before(b + 1);
        assert_eq!(stack(&store, b + 1), [50, 50, 51]);
        assert_eq!(store.len(), 2);
    }

    #[test]
    fn references_hold_ids_exactly_and_a_checkpoint_restores_the_store() {
        for id in [0, 1, (1 << 24) - 1, 1 << 24, (1 << 40) + 12_345] {
            assert_eq!(FrameStore::id_of(&FrameStore::reference(id)), id);
        }
        let mut store = FrameStore::new(4, 2);
        store.begin_episode(&picture(1));
        store.push(&picture(2));
        store.begin_episode(&picture(3));
        store.release_before(1);
        let mut w = StateWriter::default();
        store.save(&mut w);
        store.push(&picture(4));
        let mut restored = FrameStore::new(4, 2);
        let bytes = crate::checkpoint::encode(&test_header(), w);
        let (_, state) = crate::checkpoint::decode(&bytes).unwrap();
        restored.restore(&mut crate::checkpoint::reader(state)).unwrap();
        assert_eq!(restored.next_id(), 3);
        assert_eq!(restored.push(&picture(4)), 3);
        assert_eq!(stack(&restored, 3), stack(&store, 3));
        assert_eq!(stack(&restored, 1), [1, 2]);
        assert!(FrameStore::new(4, 3).restore(&mut crate::checkpoint::reader(state)).is_err());
    }

    fn test_header() -> crate::checkpoint::Header {
        crate::checkpoint::Header { run_id: "0".repeat(64), trajectory: 0, episode: 0 }
    }
}
