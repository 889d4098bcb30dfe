//! Environments with the exact dynamics of gym / gymnasium.
//!
//! An [`Env`] owns no randomness: `reset` draws its initial state from the
//! run's generator passed in, so a run is a pure function of its seed.

mod mountain_car;
mod pendulum;
pub mod pixels;
pub mod render;

pub use mountain_car::MountainCarContinuous;
pub use pendulum::{Pendulum, PendulumVersion};

use crate::rng::Rng;
use std::fmt;
use std::str::FromStr;

/// The result of one environment step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The observation after the step (gym's float32 observation).
    pub observation: Vec<f32>,
    /// The reward of the step (computed in float64, as gym does).
    pub reward: f64,
    /// The episode reached a terminal state (a Bellman target stops here).
    pub terminated: bool,
    /// The episode was cut by the time limit (not a terminal state).
    pub truncated: bool,
    /// Environment steps taken (1; up to the action repeat for [`pixels::PixelEnv`]).
    pub env_steps: usize,
}

/// A continuous-control environment.
pub trait Env: Send {
    /// Which environment this is.
    fn id(&self) -> EnvId;
    /// Length of an observation vector.
    fn observation_dim(&self) -> usize;
    /// Length of an action vector.
    fn action_dim(&self) -> usize;
    /// Lower bound of each action component (actions are clipped to it).
    fn action_low(&self) -> &[f32];
    /// Upper bound of each action component (actions are clipped to it).
    fn action_high(&self) -> &[f32];
    /// Lower bound of each observation component.
    fn observation_low(&self) -> &[f32];
    /// Upper bound of each observation component.
    fn observation_high(&self) -> &[f32];
    /// Starts an episode from a random initial state drawn from `rng`; returns the observation.
    fn reset(&mut self, rng: &mut Rng) -> Vec<f32>;
    /// Applies `action` (length [`Env::action_dim`]). Stepping past the time
    /// limit is allowed and keeps reporting `truncated`.
    fn step(&mut self, action: &[f32]) -> Step;
    /// Paints the current picture, as gymnasium's `rgb_array` render shows it.
    fn draw(&self, canvas: &mut render::Canvas);
    /// The newest picture of an environment observed through its pictures
    /// ([`pixels::PixelEnv`]), as the replay stores it; `None` for the others.
    fn picture(&self) -> Option<&[u8]> {
        None
    }
}

/// The environment ids a RunSpec may name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EnvId {
    /// gym 0.12's Pendulum: θ integrated with the unclipped θ̇, then θ̇ clipped.
    PendulumV0,
    /// gymnasium's Pendulum: θ̇ clipped, then θ integrated.
    PendulumV1,
    /// gymnasium's MountainCarContinuous-v0.
    MountainCarContinuousV0,
}

impl EnvId {
    /// Every valid id, as written in sweep files.
    pub const NAMES: [&'static str; 3] = ["Pendulum-v0", "Pendulum-v1", "MountainCarContinuous-v0"];

    /// The id as written in sweep files and gym.
    pub fn name(self) -> &'static str {
        match self {
            EnvId::PendulumV0 => Self::NAMES[0],
            EnvId::PendulumV1 => Self::NAMES[1],
            EnvId::MountainCarContinuousV0 => Self::NAMES[2],
        }
    }

    /// The lowest and highest discounted return from any state, for agent
    /// steps of `repeat` environment steps discounted by `discount` each, the
    /// time limit bootstrapped (not an end): over 1/(1 − γ) agent steps, or
    /// `max_steps` of them at γ = 1. Pendulum gains nothing and costs at most
    /// π² + 0.1·8² + 0.001·2² a step (|θ| ≤ π, |θ̇| ≤ 8, |u| ≤ 2); MountainCar
    /// costs at most 0.1 a step at the action bounds and pays 100 once, at the goal.
    pub fn return_bounds(self, discount: f64, repeat: usize, max_steps: usize) -> (f64, f64) {
        let horizon = if discount < 1.0 { 1.0 / (1.0 - discount) } else { max_steps as f64 };
        let repeat = repeat as f64;
        match self {
            EnvId::PendulumV0 | EnvId::PendulumV1 => {
                let cost = std::f64::consts::PI.powi(2) + 0.1 * 8.0f64.powi(2) + 0.001 * 2.0f64.powi(2);
                (-cost * repeat * horizon, 0.0)
            }
            EnvId::MountainCarContinuousV0 => (-0.1 * repeat * horizon, 100.0),
        }
    }

    /// gym's default time limit of the environment, in steps.
    pub fn default_max_episode_steps(self) -> usize {
        match self {
            EnvId::PendulumV0 | EnvId::PendulumV1 => 200,
            EnvId::MountainCarContinuousV0 => 999,
        }
    }
}

impl fmt::Display for EnvId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EnvId {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "Pendulum-v0" => Ok(EnvId::PendulumV0),
            "Pendulum-v1" => Ok(EnvId::PendulumV1),
            "MountainCarContinuous-v0" => Ok(EnvId::MountainCarContinuousV0),
            _ => Err(crate::Error::UnknownEnv { given: s.to_owned() }),
        }
    }
}

/// The environment a run observes: `spec.env` truncated at
/// `spec.episode_max_len` steps, seen through its pictures on a pixel run.
pub fn observed(spec: &crate::spec::RunSpec) -> Box<dyn Env> {
    let env = make(spec.env, spec.episode_max_len);
    match spec.pixel_settings() {
        Some(settings) => Box::new(pixels::PixelEnv::new(env, settings)),
        None => env,
    }
}

/// Builds an environment whose episodes are truncated after `max_episode_steps` steps.
pub fn make(id: EnvId, max_episode_steps: usize) -> Box<dyn Env> {
    match id {
        EnvId::PendulumV0 => Box::new(Pendulum::new(PendulumVersion::V0, max_episode_steps)),
        EnvId::PendulumV1 => Box::new(Pendulum::new(PendulumVersion::V1, max_episode_steps)),
        EnvId::MountainCarContinuousV0 => Box::new(MountainCarContinuous::new(max_episode_steps)),
    }
}
