//! rlsweep: reproducible deep-RL sweeps.
//!
//! The core is `spec` (what a run is), `envs` (exact gym dynamics), `replay`,
//! `agents`, `train` (the loop of one run), `program` (the user's own command
//! as a run) and `store` (run folders); the executors (`exec`, `slurm`),
//! statistics (`stats`), the report and the check build on these. README.md's
//! layout lists every module.

pub mod agents;
pub mod check;
pub mod checkpoint;
pub mod commands;
pub mod compare;
pub mod diagnostics;
pub mod envs;
pub mod error;
pub mod exec;
pub mod frames;
pub mod integrity;
pub mod lock;
pub mod math;
pub mod program;
pub mod provenance;
pub mod replay;
pub mod report;
pub mod rng;
pub mod runtime;
pub mod search;
pub mod signals;
pub mod slurm;
pub mod spec;
pub mod stats;
pub mod store;
pub mod stored_run;
pub mod tensorboard;
pub mod train;
pub mod verify;

pub use error::Error;
