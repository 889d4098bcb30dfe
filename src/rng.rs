//! The run's own random generators.
//!
//! Every random number of a run (environment resets, exploration noise, replay
//! sampling, network init, test phases, policy noise) comes from a generator
//! seeded from the RunSpec's seed; libtorch's global generator is never used,
//! because runs share a process. Each consumer gets its own ChaCha *stream* of
//! the same seed, so, say, the number of test episodes does not shift the
//! exploration noise.

use rand::SeedableRng;

/// A seeded, portable, fast generator (ChaCha with 8 rounds).
pub type Rng = rand_chacha::ChaCha8Rng;

/// What a generator is used for; each is an independent stream of the seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Initial states of training episodes.
    Env = 1,
    /// Random warm-up actions and exploration noise.
    Explore = 2,
    /// Replay sampling.
    Replay = 3,
    /// Network initialisation.
    Init = 4,
    /// Initial states of test episodes.
    Test = 5,
    /// Noise inside updates (SAC's reparameterisation, TD3's target smoothing).
    Update = 6,
}

/// A generator for `seed` (stream 0).
pub fn seeded(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// The generator of `seed` for one use.
pub fn stream(seed: u64, stream: Stream) -> Rng {
    actor_stream(seed, stream, 0)
}

/// The generator of `seed` for one use by actor `actor` of a run with
/// several environments: actor 0's is [`stream`]'s, each other actor's a
/// stream of its own (ChaCha stream `actor`·2⁸ + the use).
pub fn actor_stream(seed: u64, stream: Stream, actor: usize) -> Rng {
    let mut rng = Rng::seed_from_u64(seed);
    rng.set_stream(((actor as u64) << 8) | stream as u64);
    rng
}
