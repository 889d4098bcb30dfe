//! MountainCarContinuous-v0 (gymnasium).
//!
//! State (position, velocity). Force = clip(a, −1, 1); velocity += force·power
//! − 0.0025·cos(3·position), clipped to ±0.07; position += velocity, clipped to
//! [−1.2, 0.6], velocity zeroed at the left wall. The goal is position ≥ 0.45
//! with velocity ≥ 0: reward 100 there, minus 0.1·a² every step with the
//! *unclipped* action.
//!
//! Precision, as gymnasium: `reset` makes a float64 state, but `step` stores
//! the state as float32, so the first step after a reset runs in float64 and
//! every later one in float32 (`force·power` is float32 throughout, since the
//! action is). The cosine is always taken in float64.

use super::{render, Env, EnvId, Step};
use crate::math;
use crate::rng::Rng;
use rand::Rng as _;
use std::ops::{Add, Sub};

const MIN_ACTION: f32 = -1.0;
const MAX_ACTION: f32 = 1.0;
const MIN_POSITION: f64 = -1.2;
const MAX_POSITION: f64 = 0.6;
const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.45;
const GOAL_VELOCITY: f64 = 0.0;
const POWER: f32 = 0.0015;

/// The state as gymnasium holds it: float64 right after a reset, float32 after a step.
#[derive(Debug, Clone, Copy)]
enum State {
    F64 { position: f64, velocity: f64 },
    F32 { position: f32, velocity: f32 },
}

/// The continuous mountain car.
#[derive(Debug, Clone)]
pub struct MountainCarContinuous {
    max_episode_steps: usize,
    state: State,
    steps: usize,
}

impl MountainCarContinuous {
    /// A car truncated after `max_episode_steps` steps; call `reset` before stepping.
    pub fn new(max_episode_steps: usize) -> Self {
        MountainCarContinuous { max_episode_steps, state: State::F64 { position: -0.5, velocity: 0.0 }, steps: 0 }
    }

    /// Starts an episode from a given float64 state; returns the observation.
    pub fn reset_to(&mut self, position: f64, velocity: f64) -> Vec<f32> {
        self.state = State::F64 { position, velocity };
        self.steps = 0;
        self.observation()
    }

    fn observation(&self) -> Vec<f32> {
        match self.state {
            State::F64 { position, velocity } => vec![position as f32, velocity as f32],
            State::F32 { position, velocity } => vec![position, velocity],
        }
    }
}

/// The float type a step runs in (f64 on the first step after a reset, f32 after).
trait Real: Copy + PartialOrd + Add<Output = Self> + Sub<Output = Self> {
    fn of(x: f64) -> Self;
    fn to_f64(self) -> f64;
}
impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}
impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// One step of the dynamics in precision `T`; returns (position, velocity, terminated).
fn dynamics<T: Real>(position: T, velocity: T, force: f32) -> (T, T, bool) {
    // `force * power` is float32; subtracting a Python float keeps it float32.
    let push = force * POWER - (0.0025 * math::cos(T::of(3.0 * position.to_f64()).to_f64())) as f32;
    let mut velocity = velocity + T::of(f64::from(push));
    if velocity > T::of(MAX_SPEED) {
        velocity = T::of(MAX_SPEED);
    }
    if velocity < T::of(-MAX_SPEED) {
        velocity = T::of(-MAX_SPEED);
    }
    let mut position = position + velocity;
    if position > T::of(MAX_POSITION) {
        position = T::of(MAX_POSITION);
    }
    if position < T::of(MIN_POSITION) {
        position = T::of(MIN_POSITION);
    }
    if position == T::of(MIN_POSITION) && velocity < T::of(0.0) {
        velocity = T::of(0.0);
    }
    let terminated = position >= T::of(GOAL_POSITION) && velocity >= T::of(GOAL_VELOCITY);
    (position, velocity, terminated)
}

impl Env for MountainCarContinuous {
    fn id(&self) -> EnvId {
        EnvId::MountainCarContinuousV0
    }
    fn observation_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn action_low(&self) -> &[f32] {
        &[MIN_ACTION]
    }
    fn action_high(&self) -> &[f32] {
        &[MAX_ACTION]
    }
    fn observation_low(&self) -> &[f32] {
        &[MIN_POSITION as f32, -MAX_SPEED as f32]
    }
    fn observation_high(&self) -> &[f32] {
        &[MAX_POSITION as f32, MAX_SPEED as f32]
    }

    fn reset(&mut self, rng: &mut Rng) -> Vec<f32> {
        let position = rng.random_range(-0.6..-0.4);
        self.reset_to(position, 0.0)
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let force = action[0].clamp(MIN_ACTION, MAX_ACTION);
        let (position, velocity, terminated) = match self.state {
            State::F64 { position, velocity } => {
                let (p, v, done) = dynamics(position, velocity, force);
                (p as f32, v as f32, done)
            }
            State::F32 { position, velocity } => dynamics(position, velocity, force),
        };
        self.state = State::F32 { position, velocity };
        self.steps += 1;
        let goal_reward = if terminated { 100.0 } else { 0.0 };
        Step {
            observation: self.observation(),
            reward: goal_reward - f64::from(action[0]).powi(2) * 0.1,
            terminated,
            truncated: self.steps >= self.max_episode_steps,
            env_steps: 1,
        }
    }

    fn draw(&self, canvas: &mut render::Canvas) {
        let position = match self.state {
            State::F64 { position, .. } => position,
            State::F32 { position, .. } => f64::from(position),
        };
        render::mountain_car(canvas, position);
    }
}
