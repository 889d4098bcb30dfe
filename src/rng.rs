//! The run's own random generator.
//!
//! Every random number of a run (environment resets, exploration noise, replay
//! sampling, network init) comes from one of these, seeded from the RunSpec;
//! libtorch's global generator is never used, because runs share a process.

/// A seeded, portable, fast generator (ChaCha with 8 rounds).
pub type Rng = rand_chacha::ChaCha8Rng;

/// A generator for `seed`.
pub fn seeded(seed: u64) -> Rng {
    use rand::SeedableRng;
    Rng::seed_from_u64(seed)
}
