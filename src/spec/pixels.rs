//! What a run observes: the environment's state vector, or its rendered
//! pictures (`observation: pixels`) with the settings of the frame stack,
//! the encoder and DrQ's augmentation.

use super::count;
use super::{Problem, RunSpec};
use crate::agents::nn::{ConvLayer, EncoderShape};
use crate::envs::pixels::PixelSettings;
use serde::{Deserialize, Serialize};

/// What the agent sees of the environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Observation {
    /// The environment's observation vector (gym's).
    #[default]
    State,
    /// The last `pixels.frames` rendered pictures, through a convolutional encoder.
    Pixels,
}

impl Observation {
    /// Every valid id, as written in sweep files.
    pub const NAMES: [&'static str; 2] = ["state", "pixels"];

    /// Whether this is the default (left out of run ids).
    pub fn is_state(&self) -> bool {
        *self == Observation::State
    }
}

/// A pixel run's settings (used when `observation` is `pixels`). Left out of
/// the run id at its defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PixelSpec {
    /// Picture width and height, in pixels.
    #[serde(deserialize_with = "count")]
    pub size: usize,
    /// Pictures stacked into one observation (the study's 3).
    #[serde(deserialize_with = "count")]
    pub frames: usize,
    /// One grey channel per picture instead of RGB's three.
    pub grayscale: bool,
    /// Environment steps per agent step, the action repeated (DrQ's 2). An
    /// episode's length and return still count every environment step.
    #[serde(deserialize_with = "count")]
    pub action_repeat: usize,
    /// Filters of every convolution of the encoder.
    #[serde(deserialize_with = "count")]
    pub filters: usize,
    /// Kernel side of every convolution, in pixels.
    #[serde(deserialize_with = "count")]
    pub kernel: usize,
    /// Stride of each convolution, input side first (one entry per layer).
    pub strides: Vec<usize>,
    /// Features the encoder's head gives the actor and the critics.
    #[serde(deserialize_with = "count")]
    pub features: usize,
    /// Polyak rate of the target encoder: φ' ← τφ + (1 − τ)φ' (SAC-AE's 0.05).
    pub encoder_tau: f64,
    /// DrQ's random shift: replicate padding on every side, in pixels, before
    /// a random crop back to `size` (0: no augmentation).
    #[serde(deserialize_with = "count")]
    pub shift: usize,
}

impl Default for PixelSpec {
    fn default() -> Self {
        PixelSpec {
            size: 64,
            frames: 3,
            grayscale: false,
            action_repeat: 2,
            filters: 32,
            kernel: 3,
            strides: vec![2, 2, 1],
            features: 50,
            encoder_tau: 0.05,
            shift: crate::agents::augment::DRQ_PAD,
        }
    }
}

impl PixelSpec {
    /// Whether every field has its default (the section is then left out of run ids).
    pub fn is_default(&self) -> bool {
        *self == PixelSpec::default()
    }

    /// The frame stack's settings.
    pub fn settings(&self) -> PixelSettings {
        PixelSettings {
            size: self.size,
            frames: self.frames,
            grayscale: self.grayscale,
            action_repeat: self.action_repeat,
        }
    }

    /// The encoder these settings describe.
    pub fn encoder(&self) -> EncoderShape {
        let s = self.settings();
        let conv = |&stride: &usize| ConvLayer { filters: self.filters, kernel: self.kernel, stride };
        EncoderShape {
            height: self.size,
            width: self.size,
            channels: s.channels(),
            convs: self.strides.iter().map(conv).collect(),
            features: self.features,
        }
    }

    /// Bytes a pixel run of `spec` needs at most, beyond a state run's: its
    /// replay (a picture per transition it can hold, as many as its episodes
    /// can make up to `replay_max_size`, each episode's padding picture, the
    /// transitions' references) and the update's encoder passes (the images,
    /// im2col patches and activations of s and s', three passes).
    pub fn memory_bytes(&self, spec: &RunSpec) -> u64 {
        let picture = self.settings().frame_len() as u64;
        let per_episode = spec.episode_max_len.div_ceil(self.action_repeat.max(1)) as u64;
        let transitions = (spec.replay_max_size as u64).min(spec.episodes as u64 * per_episode);
        let episodes = transitions.div_ceil(per_episode.max(1)) + 1;
        let per_transition = 4 * (2 * crate::replay::REFERENCE_LEN + 4) as u64;
        let replay = (transitions + episodes) * picture + transitions * per_transition;
        let shape = self.encoder();
        let mut per_image = (shape.height * shape.width * shape.channels) as u64;
        for c in shape.conv_shapes().unwrap_or_default() {
            let positions = (c.out_height() * c.out_width()) as u64;
            per_image += positions * (c.patch_len() + 2 * c.filters) as u64;
        }
        replay + 3 * 4 * spec.batch_size as u64 * per_image
    }

    /// The problem of pixel settings on a run that observes the state.
    pub fn misplaced(&self) -> Problem {
        Problem {
            fields: vec!["pixels", "observation"],
            message: "the pixels settings are a pixel run's (observation: pixels); on a state run they would change \
                      the run id and nothing else"
                .into(),
        }
    }

    /// What makes these settings impossible to run in `spec`.
    pub fn problems(&self, spec: &RunSpec) -> Vec<Problem> {
        let mut p = Vec::new();
        let mut need = |ok: bool, fields: &[&'static str], message: String| {
            if !ok {
                p.push(Problem { fields: fields.to_vec(), message });
            }
        };
        for (field, value) in [
            ("pixels.size", self.size),
            ("pixels.frames", self.frames),
            ("pixels.action_repeat", self.action_repeat),
            ("pixels.filters", self.filters),
            ("pixels.kernel", self.kernel),
            ("pixels.features", self.features),
        ] {
            need(value >= 1, &[field], format!("{field} must be at least 1 (got {value})"));
        }
        need(self.size <= 512, &["pixels.size"], format!("pixels.size must be at most 512 (got {})", self.size));
        need(
            self.strides.iter().all(|&s| s >= 1),
            &["pixels.strides"],
            format!("pixels.strides must each be at least 1 (got {:?})", self.strides),
        );
        let drawable = self.size >= 1 && self.kernel >= 1 && self.strides.iter().all(|&s| s >= 1);
        let fits = if drawable { self.encoder().conv_shapes().err() } else { None };
        need(
            fits.is_none(),
            &["pixels.strides", "pixels.size", "pixels.kernel"],
            format!("pixels: the encoder's {}", fits.unwrap_or_default()),
        );
        need(
            self.encoder_tau > 0.0 && self.encoder_tau <= 1.0,
            &["pixels.encoder_tau"],
            format!("pixels.encoder_tau must be in (0, 1] (got {})", self.encoder_tau),
        );
        need(
            self.shift < self.size.max(1),
            &["pixels.shift"],
            format!("pixels.shift ({}) must be below pixels.size ({})", self.shift, self.size),
        );
        need(
            spec.actors() == 1,
            &["d4pg.actors", "observation"],
            format!(
                "a pixel run has one actor: its pictures are stored as one stream (got d4pg.actors: {})",
                spec.actors()
            ),
        );
        p
    }
}
