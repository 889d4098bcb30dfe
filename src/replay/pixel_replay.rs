//! A pixel run's replay: any buffer (uniform, prioritized, of N-step
//! transitions) whose transitions hold references to pictures kept once in
//! a [`FrameStore`]; the stacks of s and s' are assembled when sampled.
//!
//! The training loop stores each picture as it is seen
//! ([`ReplayBuffer::frames_mut`]) and pushes transitions of references; the
//! buffer overwrites its oldest transitions first, so after each push the
//! pictures older than what its oldest transition needs are released.

use super::{Batch, FrameStore, ReplayBuffer, Transition};
use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::envs::pixels::{interleave, PixelSettings};
use crate::rng::Rng;

/// Transitions of picture references and the pictures they refer to.
pub struct PixelReplay {
    buffer: Box<dyn ReplayBuffer>,
    store: FrameStore,
    settings: PixelSettings,
}

impl PixelReplay {
    /// `buffer` (of [`super::REFERENCE_LEN`]-wide observations) with an empty
    /// store of the pictures `settings` make.
    pub fn new(buffer: Box<dyn ReplayBuffer>, settings: PixelSettings) -> Self {
        PixelReplay { buffer, store: FrameStore::new(settings.frame_len(), settings.frames), settings }
    }

    /// The stacks ending at the pictures `references` name, interleaved as the
    /// observation ([`crate::envs::pixels::PixelEnv::observation`]), into `out`.
    fn assemble(&self, references: &[f32], out: &mut Vec<u8>) {
        let s = &self.settings;
        let len = s.frame_len() * s.frames;
        let rows = references.len() / super::REFERENCE_LEN;
        out.resize(rows * len, 0);
        for (reference, image) in references.chunks_exact(super::REFERENCE_LEN).zip(out.chunks_exact_mut(len)) {
            let id = FrameStore::id_of(reference);
            interleave(self.store.stack(id), s.frames, s.channels_per_frame(), image);
        }
    }

    /// Bytes the pictures take.
    pub fn picture_bytes(&self) -> usize {
        self.store.picture_bytes()
    }
}

impl ReplayBuffer for PixelReplay {
    fn push(&mut self, t: Transition<'_>) {
        self.buffer.push(t);
        if let Some(oldest) = self.buffer.oldest_obs() {
            self.store.release_before(FrameStore::id_of(oldest));
        }
    }

    fn len(&self) -> usize {
        self.buffer.len()
    }

    fn capacity(&self) -> usize {
        self.buffer.capacity()
    }

    fn oldest_obs(&self) -> Option<&[f32]> {
        self.buffer.oldest_obs()
    }

    fn bytes(&self) -> usize {
        self.buffer.bytes() + self.store.picture_bytes()
    }

    fn frames_mut(&mut self) -> Option<&mut FrameStore> {
        Some(&mut self.store)
    }

    fn sample(&mut self, batch_size: usize, rng: &mut Rng, batch: &mut Batch) {
        self.buffer.sample(batch_size, rng, batch);
        let (mut pixels, mut next) = (std::mem::take(&mut batch.pixels), std::mem::take(&mut batch.next_pixels));
        self.assemble(&batch.obs, &mut pixels);
        self.assemble(&batch.next_obs, &mut next);
        (batch.pixels, batch.next_pixels) = (pixels, next);
    }

    fn update_priorities(&mut self, indices: &[usize], td_errors: &[f32]) {
        self.buffer.update_priorities(indices, td_errors);
    }
}

/// The transitions, then the pictures.
impl Persist for PixelReplay {
    fn save(&self, w: &mut StateWriter) {
        self.buffer.save(w);
        self.store.save(w);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), Corrupt> {
        self.buffer.restore(r)?;
        self.store.restore(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::{UniformReplay, REFERENCE_LEN};

    fn settings() -> PixelSettings {
        PixelSettings { size: 2, frames: 3, grayscale: true, action_repeat: 1 }
    }

    /// Pushes an episode of `pictures` (each a constant picture of that value) and its transitions.
    fn episode(replay: &mut PixelReplay, pictures: &[u8]) {
        let store = replay.frames_mut().unwrap();
        let mut previous = FrameStore::reference(store.begin_episode(&[pictures[0]; 4]));
        for &v in &pictures[1..] {
            let next = FrameStore::reference(replay.frames_mut().unwrap().push(&[v; 4]));
            let t =
                Transition { obs: &previous, action: &[0.0], reward: 0.0, next_obs: &next, done: false, discount: 1.0 };
            replay.push(t);
            previous = next;
        }
    }

    #[test]
    fn stacks_are_assembled_when_sampled_and_pictures_released_with_their_transitions() {
        let buffer = Box::new(UniformReplay::new(4, REFERENCE_LEN, 1));
        let mut replay = PixelReplay::new(buffer, settings());
        episode(&mut replay, &[10, 11, 12]);
        episode(&mut replay, &[20, 21, 22, 23]);
        // Five transitions were pushed into four slots: the first (10 → 11) is gone, and picture 10
        // only as the padding of the stack ending at 11.
        assert_eq!(replay.len(), 4);
        assert_eq!(replay.picture_bytes(), 7 * 4, "ids 0..=6, the episode's first picture still padding 11's stack");
        let mut batch = Batch::default();
        replay.sample(64, &mut crate::rng::seeded(1), &mut batch);
        for (i, (s, s2)) in batch.pixels.chunks_exact(12).zip(batch.next_pixels.chunks_exact(12)).enumerate() {
            // Per pixel, the stack's three pictures oldest first; every pixel of a picture is its value.
            let (stack, next): (Vec<u8>, Vec<u8>) = (s[..3].to_vec(), s2[..3].to_vec());
            assert!(s.chunks_exact(3).all(|px| px == stack.as_slice()) && s2.chunks_exact(3).all(|px| px == next));
            let expected = match next[2] {
                12 => ([10, 10, 11], [10, 11, 12]),
                21 => ([20, 20, 20], [20, 20, 21]),
                22 => ([20, 20, 21], [20, 21, 22]),
                23 => ([20, 21, 22], [21, 22, 23]),
                other => panic!("row {i}: a stack ending at {other}"),
            };
            assert_eq!((stack.as_slice(), next.as_slice()), (&expected.0[..], &expected.1[..]), "row {i}");
        }
        episode(&mut replay, &[30, 31, 32]);
        // The oldest transition is now 21 → 22: 20 is kept as its stack's padding, 10 … 12 are gone.
        assert_eq!(replay.picture_bytes(), 7 * 4, "20 … 23, then 30 … 32");
    }
}

#[cfg(test)]
mod memory {
    use super::*;
    use crate::replay::{PrioritizedReplay, REFERENCE_LEN};
    use crate::spec::PrioritizedSpec;

    /// A pixel run's replay, measured: 64 × 64 RGB pictures in episodes of 100 under prioritized
    /// replay of 1,000 transitions, filled past its capacity so pictures are released.
    #[test]
    fn a_pixel_replay_holds_little_more_than_its_unique_pictures() {
        let settings = PixelSettings { size: 64, frames: 3, grayscale: false, action_repeat: 2 };
        let buffer = Box::new(PrioritizedReplay::new(1_000, REFERENCE_LEN, 1, &PrioritizedSpec::default()));
        let mut replay = PixelReplay::new(buffer, settings);
        let picture = vec![7u8; settings.frame_len()];
        for _ in 0..25 {
            let store = replay.frames_mut().unwrap();
            let mut previous = FrameStore::reference(store.begin_episode(&picture));
            for _ in 0..100 {
                let next = FrameStore::reference(replay.frames_mut().unwrap().push(&picture));
                let t = Transition {
                    obs: &previous,
                    action: &[0.0],
                    reward: 0.0,
                    next_obs: &next,
                    done: false,
                    discount: 1.0,
                };
                replay.push(t);
                previous = next;
            }
        }
        // Every picture a held transition's stacks need: its 1,000 next pictures, the first's
        // observation and the reset picture of each of the 10 episodes it reaches into.
        let unique = replay.frames_mut().unwrap().len() * settings.frame_len();
        assert!(replay.frames_mut().unwrap().len() <= 1_000 + 1 + 10, "only what the transitions need is kept");
        let ratio = replay.bytes() as f64 / unique as f64;
        assert!(ratio <= 1.1, "{} bytes for {unique} of unique pictures: {ratio:.4}×", replay.bytes());
        assert!(ratio > 1.0, "the references and priorities count too");
    }
}
