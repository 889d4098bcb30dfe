//! Pixel observations: an environment seen through its rendered picture, the
//! last `frames` pictures stacked, each action repeated `action_repeat` times.
//!
//! The stack follows gymnasium's `FrameStackObservation(env, frames,
//! padding_type="reset")`: after a reset every slot holds the reset's
//! picture; each step drops the oldest and appends the newest. Action repeat
//! is DrQ's: the action is applied up to `action_repeat` times, the rewards
//! summed, stopping early at a terminal state or the time limit — so an
//! episode's length and return still count every environment step.

use super::render::{Canvas, Frame};
use super::{Env, Step};
use crate::rng::Rng;
use std::collections::VecDeque;

/// How pixel observations are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelSettings {
    /// Picture width and height in pixels.
    pub size: usize,
    /// Pictures stacked into one observation.
    pub frames: usize,
    /// One grey channel per picture instead of three RGB ones.
    pub grayscale: bool,
    /// Environment steps per agent step.
    pub action_repeat: usize,
}

impl PixelSettings {
    /// Channels of one picture.
    pub fn channels_per_frame(&self) -> usize {
        if self.grayscale {
            1
        } else {
            3
        }
    }

    /// Bytes of one picture.
    pub fn frame_len(&self) -> usize {
        self.size * self.size * self.channels_per_frame()
    }

    /// Channels of an observation (the stack), as the encoder reads it.
    pub fn channels(&self) -> usize {
        self.frames * self.channels_per_frame()
    }
}

/// ITU-R BT.601 luma in integers: (299 R + 587 G + 114 B + 500) / 1000.
pub fn grey(rgb: &[u8], out: &mut [u8]) {
    for (g, p) in out.iter_mut().zip(rgb.chunks_exact(3)) {
        let sum = 299 * u32::from(p[0]) + 587 * u32::from(p[1]) + 114 * u32::from(p[2]);
        *g = ((sum + 500) / 1000) as u8;
    }
}

/// An environment seen through its stacked pictures: its observation is
/// the stack interleaved ([`PixelEnv::observation`]) as values in [0, 1]
/// (byte / 255), each step applies the action up to `action_repeat` times.
pub struct PixelEnv {
    env: Box<dyn Env>,
    settings: PixelSettings,
    renderer: Frame,
    stack: VecDeque<Vec<u8>>,
    image: Vec<u8>,
    low: Vec<f32>,
    high: Vec<f32>,
}

impl PixelEnv {
    /// `env` seen as `settings` say.
    pub fn new(env: Box<dyn Env>, settings: PixelSettings) -> Self {
        assert!(settings.frames >= 1 && settings.action_repeat >= 1 && settings.size >= 1, "{settings:?}");
        let renderer = Frame::new(settings.size, settings.size);
        let len = settings.frame_len() * settings.frames;
        PixelEnv {
            env,
            settings,
            renderer,
            stack: VecDeque::with_capacity(settings.frames),
            image: vec![0; len],
            low: vec![0.0; len],
            high: vec![1.0; len],
        }
    }

    /// The settings.
    pub fn settings(&self) -> &PixelSettings {
        &self.settings
    }

    /// The environment underneath (its state observation, bounds, id).
    pub fn env(&self) -> &dyn Env {
        self.env.as_ref()
    }

    /// The picture of the environment now, as the observation holds it, into `out`.
    fn render_into(&mut self, out: &mut Vec<u8>) {
        let rgb = self.renderer.render(self.env.as_ref());
        out.resize(self.settings.frame_len(), 0);
        if self.settings.grayscale {
            grey(rgb, out);
        } else {
            out.copy_from_slice(rgb);
        }
    }

    /// The stacked pictures, oldest first, each size × size × channels_per_frame.
    pub fn frames(&self) -> impl Iterator<Item = &[u8]> {
        self.stack.iter().map(Vec::as_slice)
    }

    /// The observation as the encoder reads it: one size × size image of
    /// frames × channels_per_frame channels (per pixel, the oldest picture's
    /// channels first), its bytes into `out`.
    pub fn observation(&self, out: &mut [u8]) {
        interleave(self.frames(), self.settings.frames, self.settings.channels_per_frame(), out);
    }

    /// The observation as values in [0, 1].
    fn observation_values(&mut self) -> Vec<f32> {
        let mut image = std::mem::take(&mut self.image);
        self.observation(&mut image);
        let values = image.iter().map(|&v| f32::from(v) / 255.0).collect();
        self.image = image;
        values
    }
}

impl Env for PixelEnv {
    fn id(&self) -> super::EnvId {
        self.env.id()
    }

    fn observation_dim(&self) -> usize {
        self.low.len()
    }

    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    fn action_low(&self) -> &[f32] {
        self.env.action_low()
    }

    fn action_high(&self) -> &[f32] {
        self.env.action_high()
    }

    fn observation_low(&self) -> &[f32] {
        &self.low
    }

    fn observation_high(&self) -> &[f32] {
        &self.high
    }

    /// Starts an episode (initial state from `rng`); every slot of the stack
    /// holds the reset's picture.
    fn reset(&mut self, rng: &mut Rng) -> Vec<f32> {
        self.env.reset(rng);
        let mut first = self.stack.pop_front().unwrap_or_default();
        self.render_into(&mut first);
        self.stack.clear();
        self.stack.extend(std::iter::repeat_n(first, self.settings.frames));
        self.observation_values()
    }

    /// Applies `action` up to `action_repeat` times, stopping at a terminal
    /// state or the time limit, the rewards summed; the newest picture joins the stack.
    fn step(&mut self, action: &[f32]) -> Step {
        let mut out = Step { observation: Vec::new(), reward: 0.0, terminated: false, truncated: false, env_steps: 0 };
        for _ in 0..self.settings.action_repeat {
            let step = self.env.step(action);
            out.reward += step.reward;
            out.env_steps += 1;
            out.terminated = step.terminated;
            out.truncated = step.truncated;
            if step.terminated || step.truncated {
                break;
            }
        }
        let mut newest = self.stack.pop_front().expect("a reset before the first step");
        self.render_into(&mut newest);
        self.stack.push_back(newest);
        out.observation = self.observation_values();
        out
    }

    fn draw(&self, canvas: &mut Canvas) {
        self.env.draw(canvas);
    }

    fn picture(&self) -> Option<&[u8]> {
        self.stack.back().map(Vec::as_slice)
    }
}

/// `frames` pictures (each pixels × `channels`) interleaved into one image
/// of frames × `channels` channels per pixel, the first picture's first.
pub fn interleave<'a>(pictures: impl Iterator<Item = &'a [u8]>, frames: usize, channels: usize, out: &mut [u8]) {
    let depth = frames * channels;
    for (f, picture) in pictures.enumerate() {
        for (p, px) in picture.chunks_exact(channels).enumerate() {
            out[p * depth + f * channels..][..channels].copy_from_slice(px);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::{make, EnvId};

    fn settings(frames: usize, action_repeat: usize, grayscale: bool) -> PixelSettings {
        PixelSettings { size: 16, frames, grayscale, action_repeat }
    }

    #[test]
    fn a_reset_fills_the_stack_and_each_step_shifts_it_as_gymnasiums_frame_stack() {
        let mut env = PixelEnv::new(make(EnvId::PendulumV1, 200), settings(3, 1, false));
        env.reset(&mut crate::rng::seeded(0));
        let first: Vec<Vec<u8>> = env.frames().map(<[u8]>::to_vec).collect();
        assert_eq!(first.len(), 3);
        assert!(first.iter().all(|f| f == &first[0] && f.len() == 16 * 16 * 3));
        env.step(&[2.0]);
        env.step(&[2.0]);
        let after: Vec<Vec<u8>> = env.frames().map(<[u8]>::to_vec).collect();
        assert_eq!(after[0], first[0], "the oldest slot still holds the reset's picture");
        assert_ne!(after[1], after[0]);
        assert_ne!(after[2], after[1]);
        // The picture is the environment's as rendered alone.
        let mut alone = make(EnvId::PendulumV1, 200);
        alone.reset(&mut crate::rng::seeded(0));
        alone.step(&[2.0]);
        alone.step(&[2.0]);
        assert_eq!(after[2], Frame::new(16, 16).render(alone.as_ref()));
    }

    #[test]
    fn action_repeat_sums_rewards_counts_every_step_and_stops_at_the_time_limit() {
        let mut repeated = PixelEnv::new(make(EnvId::PendulumV0, 5), settings(2, 2, false));
        let mut plain = make(EnvId::PendulumV0, 5);
        repeated.reset(&mut crate::rng::seeded(3));
        plain.reset(&mut crate::rng::seeded(3));
        let mut steps = Vec::new();
        loop {
            let s = repeated.step(&[0.7]);
            let expected: f64 = (0..s.env_steps).map(|_| plain.step(&[0.7]).reward).sum();
            assert_eq!(s.reward, expected);
            steps.push(s.env_steps);
            if s.truncated {
                break;
            }
        }
        assert_eq!(steps, vec![2, 2, 1], "five environment steps: the last agent step is cut at the limit");
    }

    #[test]
    fn grey_pictures_are_integer_luma_and_the_observation_interleaves_the_stack() {
        let mut g = [0u8; 3];
        grey(&[255, 255, 255, 204, 77, 77, 0, 0, 0], &mut g);
        assert_eq!(g, [255, (299 * 204 + 587 * 77 + 114 * 77 + 500) / 1000, 0].map(|v: u32| v as u8));
        let mut env = PixelEnv::new(make(EnvId::MountainCarContinuousV0, 999), settings(3, 1, true));
        env.reset(&mut crate::rng::seeded(1));
        env.step(&[1.0]);
        let frames: Vec<Vec<u8>> = env.frames().map(<[u8]>::to_vec).collect();
        let mut obs = vec![0; 16 * 16 * 3];
        env.observation(&mut obs);
        for p in 0..16 * 16 {
            assert_eq!(obs[3 * p..3 * p + 3], [frames[0][p], frames[1][p], frames[2][p]]);
        }
    }
}
