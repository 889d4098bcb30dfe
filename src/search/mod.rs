//! Hyperparameter search: the space a search samples and its samplers
//! (independent draws, scrambled Sobol, TPE), the objective, successive halving's
//! rungs and decisions, and the exact continuation of a promoted run from its
//! shorter self.

pub mod continuation;
pub mod driver;
pub mod halving;
pub mod objective;
pub mod pbt;
pub mod plan;
pub mod sobol;
pub mod space;
pub mod tpe;

pub use continuation::continuation;
pub use space::{Distribution, Sampler, Space};
