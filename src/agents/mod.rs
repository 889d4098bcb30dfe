//! Agents: the `Agent` trait and the algorithms (one file each).

mod adam;
mod blas;
mod ddpg;
pub mod flops;
pub mod nets;
pub mod noise;
mod sac;
mod td3;
#[cfg(test)]
mod testing;

pub use ddpg::Ddpg;
pub use sac::Sac;
pub use td3::Td3;

use crate::checkpoint::{Corrupt, Persist, StateReader, StateWriter};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::spec::{Algorithm, RunSpec};

/// Per-component bounds of the action space.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionBounds {
    /// Lower bounds.
    pub low: Vec<f32>,
    /// Upper bounds.
    pub high: Vec<f32>,
}

impl ActionBounds {
    /// (high − low) / 2 per component: tanh ∈ (−1, 1) times this, plus [`bias`](Self::bias).
    pub fn scale(&self) -> Vec<f32> {
        self.low.iter().zip(&self.high).map(|(l, h)| (h - l) / 2.0).collect()
    }

    /// (high + low) / 2 per component.
    pub fn bias(&self) -> Vec<f32> {
        self.low.iter().zip(&self.high).map(|(l, h)| (h + l) / 2.0).collect()
    }
}

/// What one update reports back to the training loop.
#[derive(Debug, Clone, Default)]
pub struct Update {
    /// TD error δ of each transition of the batch (for prioritized replay).
    pub td_errors: Vec<f32>,
    /// Values of the agent's [`Agent::metric_names`], in that order; `None`
    /// for a metric this update did not compute (TD3's delayed actor loss).
    pub metrics: Vec<Option<f64>>,
}

/// A learning agent, as the training loop drives it; its whole learning
/// state goes into checkpoints ([`Persist`]).
pub trait Agent: Send + Persist {
    /// Names of the per-update metrics (losses, α …), the extra columns of episodes.csv.
    fn metric_names(&self) -> &'static [&'static str];
    /// The deterministic (test-phase) action for each observation of a batch
    /// (row-major, rows × obs_dim); returns rows × action_dim.
    fn act(&self, obs: &[f32]) -> Vec<f32>;
    /// Called at the start of every training episode (resets noise processes).
    fn start_episode(&mut self);
    /// The exploratory action for one observation in training episode `episode` (1-based).
    fn explore(&mut self, obs: &[f32], episode: usize, rng: &mut Rng) -> Vec<f32>;
    /// One gradient update on `batch`; any randomness comes from `rng`.
    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update);
}

/// Saves what every agent learns: the variables of its stores (networks,
/// targets, SAC's log α), then each optimiser's moments and step count.
fn save_learned(stores: &[tch::nn::VarStore], optimisers: &[&adam::Adam], w: &mut StateWriter) {
    nets::save_stores(stores, w);
    optimisers.iter().for_each(|opt| opt.save(w));
}

/// Restores what [`save_learned`] wrote, in the same order.
fn restore_learned(
    stores: &[tch::nn::VarStore],
    optimisers: &mut [&mut adam::Adam],
    r: &mut StateReader<'_>,
) -> Result<(), Corrupt> {
    nets::restore_stores(stores, r)?;
    optimisers.iter_mut().try_for_each(|opt| opt.restore(r))
}

/// The agent a RunSpec asks for, its networks drawn from `init_rng`.
pub fn make(
    spec: &RunSpec,
    obs_dim: usize,
    bounds: ActionBounds,
    init_rng: &mut Rng,
) -> Result<Box<dyn Agent>, tch::TchError> {
    match spec.algorithm {
        Algorithm::Ddpg => Ok(Box::new(Ddpg::new(spec, obs_dim, bounds, init_rng)?)),
        Algorithm::Td3 => Ok(Box::new(Td3::new(spec, obs_dim, bounds, init_rng)?)),
        Algorithm::Sac | Algorithm::SacAutotune => Ok(Box::new(Sac::new(spec, obs_dim, bounds, init_rng)?)),
    }
}
