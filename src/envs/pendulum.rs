//! Pendulum swing-up (gym `Pendulum-v0` and gymnasium `Pendulum-v1`).
//!
//! State (θ, θ̇) in float64; θ = 0 is upright. Observation (cos θ, sin θ, θ̇) as
//! float32. Reward −(norm(θ)² + 0.1 θ̇² + 0.001 u²) with the clipped torque u.
//! The two versions differ only in the order of one step:
//! v0 (gym 0.12) integrates θ with the unclipped new θ̇ and clips θ̇ afterwards;
//! v1 (gymnasium) clips θ̇ first. v1 also computes `3u` and `0.001u²` in float32
//! (its u is float32); v0 computed everything in float64.

use super::{render, Env, EnvId, Step};
use crate::math;
use crate::rng::Rng;
use rand::Rng as _;
use std::f64::consts::PI;

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f32 = 2.0;
const DT: f64 = 0.05;
const G: f64 = 10.0;
const M: f64 = 1.0;
const L: f64 = 1.0;

/// Which step ordering and precision to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PendulumVersion {
    /// gym 0.12 `Pendulum-v0`.
    V0,
    /// gymnasium `Pendulum-v1`.
    V1,
}

/// The pendulum environment.
#[derive(Debug, Clone)]
pub struct Pendulum {
    version: PendulumVersion,
    max_episode_steps: usize,
    theta: f64,
    theta_dot: f64,
    /// The last clipped torque, drawn as the picture's arrow (none after a reset).
    last_u: Option<f32>,
    steps: usize,
}

impl Pendulum {
    /// A pendulum truncated after `max_episode_steps` steps; call `reset` before stepping.
    pub fn new(version: PendulumVersion, max_episode_steps: usize) -> Self {
        Pendulum { version, max_episode_steps, theta: 0.0, theta_dot: 0.0, last_u: None, steps: 0 }
    }

    /// Starts an episode from a given state (θ in rad, θ̇ in rad/s); returns the observation.
    pub fn reset_to(&mut self, theta: f64, theta_dot: f64) -> Vec<f32> {
        self.theta = theta;
        self.theta_dot = theta_dot;
        self.last_u = None;
        self.steps = 0;
        self.observation()
    }

    /// Sets the last torque the picture's arrow shows (as `step` does).
    pub fn set_last_u(&mut self, last_u: Option<f32>) {
        self.last_u = last_u;
    }

    /// The current state (θ, θ̇).
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    fn observation(&self) -> Vec<f32> {
        vec![math::cos(self.theta) as f32, math::sin(self.theta) as f32, self.theta_dot as f32]
    }
}

/// θ wrapped into [−π, π), as numpy's `((x + π) % 2π) − π`.
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Env for Pendulum {
    fn id(&self) -> EnvId {
        match self.version {
            PendulumVersion::V0 => EnvId::PendulumV0,
            PendulumVersion::V1 => EnvId::PendulumV1,
        }
    }
    fn observation_dim(&self) -> usize {
        3
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn action_low(&self) -> &[f32] {
        &[-MAX_TORQUE]
    }
    fn action_high(&self) -> &[f32] {
        &[MAX_TORQUE]
    }
    fn observation_low(&self) -> &[f32] {
        &[-1.0, -1.0, -MAX_SPEED as f32]
    }
    fn observation_high(&self) -> &[f32] {
        &[1.0, 1.0, MAX_SPEED as f32]
    }

    fn reset(&mut self, rng: &mut Rng) -> Vec<f32> {
        let theta = rng.random_range(-PI..PI);
        let theta_dot = rng.random_range(-1.0..1.0);
        self.reset_to(theta, theta_dot)
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let u = action[0].clamp(-MAX_TORQUE, MAX_TORQUE);
        let (th, thdot) = (self.theta, self.theta_dot);
        let (new_th, new_thdot, torque_cost) = match self.version {
            PendulumVersion::V0 => {
                let u = f64::from(u);
                let thdot_unclipped = thdot + (-3.0 * G / (2.0 * L) * math::sin(th + PI) + 3.0 / (M * L * L) * u) * DT;
                let new_th = th + thdot_unclipped * DT;
                (new_th, thdot_unclipped.clamp(-MAX_SPEED, MAX_SPEED), 0.001 * u * u)
            }
            PendulumVersion::V1 => {
                let torque_term = f64::from(3.0_f32 / (M * L * L) as f32 * u);
                let new_thdot =
                    (thdot + (3.0 * G / (2.0 * L) * math::sin(th) + torque_term) * DT).clamp(-MAX_SPEED, MAX_SPEED);
                (th + new_thdot * DT, new_thdot, f64::from(0.001_f32 * (u * u)))
            }
        };
        let cost = angle_normalize(th).powi(2) + 0.1 * thdot.powi(2) + torque_cost;
        self.theta = new_th;
        self.theta_dot = new_thdot;
        self.last_u = Some(u);
        self.steps += 1;
        Step {
            observation: self.observation(),
            reward: -cost,
            terminated: false,
            truncated: self.steps >= self.max_episode_steps,
            env_steps: 1,
        }
    }

    fn draw(&self, canvas: &mut render::Canvas) {
        render::pendulum(canvas, self.theta, self.last_u);
    }
}
