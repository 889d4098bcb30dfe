//! Agents: the `Agent` trait, the algorithms (one file each), the scaffold
//! they share (`actor_critic`) and the networks they train (`nn`).

mod actor_critic;
pub mod augment;
mod d4pg;
mod ddpg;
pub mod flops;
pub mod nn;
pub mod noise;
mod pixel_agent;
mod sac;
mod td3;
#[cfg(test)]
mod testing;

pub use d4pg::D4pg;
pub use ddpg::Ddpg;
pub use pixel_agent::PixelAgent;
pub use sac::Sac;
pub use td3::Td3;

use crate::checkpoint::Persist;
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
    /// |δ| of each transition of the batch, averaged over the critics (D4PG:
    /// its cross-entropy), for prioritized replay.
    pub td_errors: Vec<f32>,
    /// Values of the agent's [`Agent::metric_names`], in that order; `None`
    /// for a metric this update did not compute (TD3's delayed actor loss).
    pub metrics: Vec<Option<f64>>,
    /// D4PG: the share of the target distributions' mass its support clipped
    /// ([`nn::categorical::Support::project`]), a diagnostic outside the
    /// trajectory's files; `None` for the others.
    pub clipped_mass: Option<f64>,
}

/// A learning agent, as the training loop drives it; its whole learning
/// state goes into checkpoints ([`Persist`]).
pub trait Agent: Send + Persist {
    /// Names of the per-update metrics (losses, α …), the extra columns of episodes.csv.
    fn metric_names(&self) -> &'static [&'static str];
    /// The deterministic (test-phase) action for each observation of a batch
    /// (row-major, rows × obs_dim); returns rows × action_dim.
    fn act(&self, obs: &[f32]) -> Vec<f32>;
    /// Called at the start of every training episode, or round of episodes
    /// with several actors (resets noise processes).
    fn start_episode(&mut self);
    /// The exploratory action of actor `actor` (0-based: D4PG's lanes) for
    /// one observation in training episode `episode` (1-based).
    fn explore(&mut self, obs: &[f32], actor: usize, episode: usize, rng: &mut Rng) -> Vec<f32>;
    /// One gradient update on `batch`; any randomness comes from `rng`. The
    /// target critics read s' from [`Batch::critic_next_obs`], the actor from `next_obs`.
    fn update(&mut self, batch: &Batch, rng: &mut Rng, out: &mut Update);
    /// From now on, keep ∂J_Q/∂s — the critic loss's gradient with respect to
    /// the batch's observations — of every update, for an encoder below the
    /// agent ([`PixelAgent`]).
    fn keep_state_grad(&mut self);
    /// ∂J_Q/∂s of the last update (batch × obs_dim), once kept.
    fn state_grad(&self) -> &[f32];
    /// Takes the settings of `spec` a schedule changes ([`crate::spec::Stage`]):
    /// the learning rates, τ, SAC's fixed α; what the agent has learnt stays.
    fn retune(&mut self, spec: &RunSpec);
    /// The critic's Q(s, π(s)) for each observation of a batch, where the
    /// agent records it as a diagnostic (D4PG, the mean of its distribution);
    /// `None` for the others.
    fn value(&self, _obs: &[f32]) -> Option<Vec<f32>> {
        None
    }
}

/// The agent a RunSpec asks for, its networks drawn from `init_rng`; on a
/// pixel run, the algorithm on the features of an encoder ([`PixelAgent`]).
pub fn make(spec: &RunSpec, obs_dim: usize, bounds: ActionBounds, init_rng: &mut Rng) -> Box<dyn Agent> {
    if spec.pixel_settings().is_some() {
        let algorithm = |features: usize, rng: &mut Rng| make_algorithm(spec, features, bounds, rng);
        return Box::new(PixelAgent::new(spec, init_rng, algorithm));
    }
    make_algorithm(spec, obs_dim, bounds, init_rng)
}

/// The algorithm of `spec` on observations of `obs_dim` values.
fn make_algorithm(spec: &RunSpec, obs_dim: usize, bounds: ActionBounds, init_rng: &mut Rng) -> Box<dyn Agent> {
    match spec.algorithm {
        Algorithm::Ddpg => Box::new(Ddpg::new(spec, obs_dim, bounds, init_rng)),
        Algorithm::Td3 => Box::new(Td3::new(spec, obs_dim, bounds, init_rng)),
        Algorithm::Sac | Algorithm::SacAutotune => Box::new(Sac::new(spec, obs_dim, bounds, init_rng)),
        Algorithm::D4pg => Box::new(D4pg::new(spec, obs_dim, bounds, init_rng)),
    }
}

#[cfg(test)]
mod tests {
    use super::actor_critic::ActorCritic;
    use super::testing::fixed_batch;
    use super::*;

    /// A deeper network and a larger critic ensemble are spec fields: every
    /// algorithm builds them (four layers, three critics) and learns with them.
    #[test]
    fn depth_and_ensemble_size_are_spec_fields() {
        let bounds = ActionBounds { low: vec![-2.0], high: vec![2.0] };
        for algorithm in [Algorithm::Ddpg, Algorithm::Td3, Algorithm::Sac, Algorithm::SacAutotune] {
            let spec = RunSpec {
                algorithm,
                hidden: vec![16, 16, 16],
                critics: Some(3),
                critic_lr: 1e-2,
                policy_delay: 1,
                ..RunSpec::default()
            };
            let shape = |nets: &ActorCritic| (nets.actor.online.layers().len(), nets.critic.online.members());
            let rng = || crate::rng::seeded(1);
            let built = match algorithm {
                Algorithm::Ddpg => shape(&Ddpg::new(&spec, 3, bounds.clone(), &mut rng()).nets),
                Algorithm::Td3 => shape(&Td3::new(&spec, 3, bounds.clone(), &mut rng()).nets),
                Algorithm::Sac | Algorithm::SacAutotune => shape(&Sac::new(&spec, 3, bounds.clone(), &mut rng()).nets),
                Algorithm::D4pg => unreachable!("D4PG has one critic"),
            };
            assert_eq!(built, (4, 3), "{algorithm}: (actor layers, critics)");
            let mut agent = make(&spec, 3, bounds.clone(), &mut rng());
            let batch = fixed_batch();
            let mut update = Update::default();
            agent.update(&batch, &mut crate::rng::seeded(0), &mut update);
            let first = update.metrics[0].unwrap();
            for _ in 0..200 {
                agent.update(&batch, &mut crate::rng::seeded(0), &mut update);
            }
            let last = update.metrics[0].unwrap();
            assert!(last < first * 0.2, "{algorithm}: critic loss {first} → {last}");
            assert_eq!(update.td_errors.len(), 3, "{algorithm}: one |δ| per transition");
        }
        // D4PG: deeper networks too, its one critic of `atoms` outputs.
        let spec = RunSpec { algorithm: Algorithm::D4pg, hidden: vec![16, 16, 16], ..RunSpec::default() };
        let d4pg = D4pg::new(&spec, 3, bounds, &mut crate::rng::seeded(1));
        assert_eq!((d4pg.nets.actor.online.layers().len(), d4pg.nets.critic.online.members()), (4, 1));
        assert_eq!(d4pg.nets.critic.online.net().outputs(), 51);
    }
}
