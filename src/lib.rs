//! rlsweep: reproducible deep-RL sweeps.
//!
//! The shape of the crate follows `DESIGN.md`: `envs` (exact gym dynamics),
//! then, as they land, replay buffers, agents, the training loop, the store,
//! the executor, statistics and the report.

pub mod envs;
pub mod error;
pub mod rng;
pub mod runtime;

pub use error::Error;
