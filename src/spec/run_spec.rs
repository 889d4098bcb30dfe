//! `RunSpec`: the fully resolved configuration of one run.
//!
//! Every field has the study's Pendulum-v0 value as its default, so a RunSpec
//! file only states what differs. Unknown fields are rejected.

use super::count;
use super::d4pg::D4pgSpec;
use super::pixels::{Observation, PixelSpec};
use super::schedule::Stage;
use crate::envs::EnvId;
use crate::program::ProgramSpec;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The learning algorithm of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Deep Deterministic Policy Gradient (Lillicrap et al. 2016).
    Ddpg,
    /// Twin Delayed DDPG (Fujimoto et al. 2018).
    Td3,
    /// Soft Actor-Critic with a fixed temperature `alpha` (Haarnoja et al. 2018).
    Sac,
    /// Soft Actor-Critic learning its temperature toward `target_entropy`.
    SacAutotune,
    /// Distributed Distributional DDPG (Barth-Maron et al. 2018).
    D4pg,
}

impl Algorithm {
    /// Every valid id, as written in sweep files.
    pub const NAMES: [&'static str; 5] = ["ddpg", "td3", "sac", "sac_autotune", "d4pg"];
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Algorithm::Ddpg => "ddpg",
            Algorithm::Td3 => "td3",
            Algorithm::Sac => "sac",
            Algorithm::SacAutotune => "sac_autotune",
            Algorithm::D4pg => "d4pg",
        })
    }
}

/// Which replay buffer a run samples from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplayKind {
    /// Uniform sampling from a ring buffer.
    Uniform,
    /// Proportional prioritized replay (Schaul et al. 2016).
    Prioritized,
}

impl ReplayKind {
    /// Every valid id, as written in sweep files.
    pub const NAMES: [&'static str; 2] = ["uniform", "prioritized"];
}

impl fmt::Display for ReplayKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ReplayKind::Uniform => "uniform",
            ReplayKind::Prioritized => "prioritized",
        })
    }
}

impl Serialize for EnvId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for EnvId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// Test phases: every `every_n_episode` training episodes, `n_tests` episodes
/// with the deterministic policy on a separate environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TestSpec {
    /// Training episodes between two test phases.
    #[serde(deserialize_with = "count")]
    pub every_n_episode: usize,
    /// Episodes per test phase.
    #[serde(deserialize_with = "count")]
    pub n_tests: usize,
}

impl Default for TestSpec {
    fn default() -> Self {
        TestSpec { every_n_episode: 10, n_tests: 100 }
    }
}

/// The study's ε schedule: ε = start − (start − end)·min(1, episode/decay),
/// the scale of the exploration noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpsilonSpec {
    /// ε at episode 0.
    pub start: f64,
    /// ε from episode `decay` on.
    pub end: f64,
    /// Episodes over which ε decays linearly.
    pub decay: f64,
}

impl Default for EpsilonSpec {
    fn default() -> Self {
        EpsilonSpec { start: 0.9, end: 0.2, decay: 300.0 }
    }
}

/// Ornstein–Uhlenbeck exploration noise x ← x + θ(μ − x) + σ·N(0, 1), in
/// units of the action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OuSpec {
    /// Long-run mean μ.
    pub mu: f64,
    /// Scale σ of the Gaussian increment.
    pub sigma: f64,
    /// Mean-reversion rate θ per step.
    pub theta: f64,
}

impl Default for OuSpec {
    fn default() -> Self {
        OuSpec { mu: 0.0, sigma: 0.3, theta: 0.15 }
    }
}

/// Proportional prioritized replay: priority (|δ| + eps)^alpha, importance
/// weights with β annealed from `beta_start` to 1 over `beta_frames` env steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrioritizedSpec {
    /// Exponent α of the priorities (0 = uniform).
    pub alpha: f64,
    /// β of the importance weights at step 0.
    pub beta_start: f64,
    /// Environment steps over which β reaches 1.
    pub beta_frames: f64,
    /// Added to |δ| so no transition has priority 0.
    pub eps: f64,
}

impl Default for PrioritizedSpec {
    fn default() -> Self {
        PrioritizedSpec { alpha: 0.6, beta_start: 0.4, beta_frames: 100_000.0, eps: 1e-5 }
    }
}

/// Everything one run needs. Its id is the SHA-256 of its canonical JSON
/// (see [`crate::spec::run_id`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSpec {
    /// The environment.
    pub env: EnvId,
    /// The learning algorithm.
    pub algorithm: Algorithm,
    /// The replay buffer.
    pub replay: ReplayKind,
    /// Seed of the run's generator (every random number of the run derives from it).
    pub seed: u64,
    /// Training episodes.
    #[serde(deserialize_with = "count")]
    pub episodes: usize,
    /// Time limit of an episode, in steps (a truncation, not a terminal state).
    #[serde(deserialize_with = "count")]
    pub episode_max_len: usize,
    /// First episodes acting uniformly at random.
    #[serde(deserialize_with = "count")]
    pub random_episodes: usize,
    /// Transitions per update.
    #[serde(deserialize_with = "count")]
    pub batch_size: usize,
    /// Transitions stored before updates start.
    #[serde(deserialize_with = "count")]
    pub replay_min_size: usize,
    /// Capacity of the replay buffer, in transitions.
    #[serde(deserialize_with = "count")]
    pub replay_max_size: usize,
    /// Adam learning rate of the actor (policy).
    pub actor_lr: f64,
    /// Adam learning rate of the critic(s).
    pub critic_lr: f64,
    /// L2 weight decay of both optimisers.
    pub weight_decay: f64,
    /// Discount γ.
    pub discount: f64,
    /// Polyak rate τ of the target networks: θ' ← τθ + (1 − τ)θ'.
    pub soft_target_tau: f64,
    /// Updates per environment step once `replay_min_size` is reached; with
    /// D4PG's `actors` K > 1, per lockstep round of the K environments' steps
    /// (n/K per environment step); on a pixel run, per agent step (every
    /// `pixels.action_repeat` environment steps).
    #[serde(deserialize_with = "count")]
    pub n_updates_per_step: usize,
    /// Widths of the hidden layers of every network.
    pub hidden: Vec<usize>,
    /// Test phases.
    pub test: TestSpec,
    /// Exploration scale schedule.
    pub epsilon: EpsilonSpec,
    /// Exploration noise process.
    pub ou: OuSpec,
    /// DDPG, TD3: clip the exploratory action to the action bounds before it is
    /// stored (the environment clips what it applies either way). Only `false`
    /// enters the run id, so runs made before the field existed keep theirs.
    #[serde(skip_serializing_if = "is_true")]
    pub clip_exploration: bool,
    /// Prioritized replay parameters (used when `replay` is `prioritized`).
    pub prioritized: PrioritizedSpec,
    /// SAC: temperature α (fixed for `sac`, the initial value for `sac_autotune`).
    pub alpha: f64,
    /// SAC autotune: Adam learning rate of log α.
    pub alpha_lr: f64,
    /// SAC autotune: entropy target in nats; absent = −(action dimensions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_entropy: Option<f64>,
    /// SAC: updates between two soft updates of the target critics.
    #[serde(deserialize_with = "count")]
    pub target_update_interval: usize,
    /// TD3: critic updates per actor (and target) update.
    #[serde(deserialize_with = "count")]
    pub policy_delay: usize,
    /// TD3: std of the target-policy smoothing noise, in units of the action scale.
    pub target_noise: f64,
    /// TD3: the smoothing noise is clipped to ± this, in units of the action scale.
    pub target_noise_clip: f64,
    /// TD3: std of the Gaussian exploration noise, in units of the action scale.
    pub exploration_noise: f64,
    /// Critics in the ensemble (the Bellman target takes the minimum over
    /// all; DDPG's and TD3's policy loss uses the first, SAC's the minimum);
    /// absent = the algorithm's own: 1 for DDPG, 2 for TD3 and SAC. Only a set
    /// value enters the run id. See [`RunSpec::critics`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub critics: Option<usize>,
    /// DDPG, TD3, D4PG: weight λ of the saturation guard, a penalty
    /// λ·1/N Σ ‖x‖² on the actor's pre-tanh outputs x added to its loss
    /// (rlkit's `policy_pre_activation_weight`), so a saturated tanh, whose
    /// gradient vanishes, is pulled back. 0 (the default, left out of the run
    /// id) turns it off; the study's sweeps keep it off.
    #[serde(skip_serializing_if = "is_zero")]
    pub pre_activation_weight: f64,
    /// DDPG, TD3, D4PG: the other saturation guard, Hausknecht & Stone's
    /// (2016) inverted gradients: the actor's last layer is linear (its
    /// action clipped to the bounds where it acts, not squashed by tanh), and
    /// the policy gradient ∂J/∂a is scaled by the room left toward the bound
    /// it pushes to. `false` (the default) is left out of the run id.
    #[serde(skip_serializing_if = "is_false")]
    pub inverted_gradients: bool,
    /// D4PG: the value distribution's support, n-step returns, actors. Left
    /// out of the run id at its defaults.
    #[serde(skip_serializing_if = "D4pgSpec::is_default")]
    pub d4pg: D4pgSpec,
    /// What the agent sees: `state` (the default, left out of the run id) or
    /// `pixels`, the rendered pictures of [`pixels`](Self::pixels).
    #[serde(skip_serializing_if = "Observation::is_state")]
    pub observation: Observation,
    /// A pixel run's frame stack, encoder and augmentation. Left out of the
    /// run id at its defaults.
    #[serde(skip_serializing_if = "PixelSpec::is_default")]
    pub pixels: PixelSpec,
    /// Settings that change at episode boundaries ([`super::schedule`]).
    /// Left out of the run id when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub schedule: Vec<Stage>,
    /// When the run saves its state (not part of the run id).
    pub checkpoint: CheckpointSpec,
    /// A program run: the user's command trains in place of a built-in agent,
    /// and only this and `seed` are the run (see [`crate::program`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub program: Option<ProgramSpec>,
}

impl RunSpec {
    /// Steps summed into one stored transition: D4PG's `n_step`, else 1.
    pub fn n_step(&self) -> usize {
        if self.algorithm == Algorithm::D4pg {
            self.d4pg.n_step
        } else {
            1
        }
    }

    /// Environments stepped in lockstep: D4PG's `actors`, else 1.
    pub fn actors(&self) -> usize {
        if self.algorithm == Algorithm::D4pg {
            self.d4pg.actors
        } else {
            1
        }
    }

    /// D4PG's support (v_min, v_max): the spec's, or where it gives none the
    /// environment's lowest and highest discounted return
    /// ([`EnvId::return_bounds`] at `discount`, the action repeat, the time limit).
    pub fn d4pg_support(&self) -> (f64, f64) {
        let repeat = self.pixel_settings().map_or(1, |p| p.action_repeat.max(1));
        let (lo, hi) = self.env.return_bounds(self.discount, repeat, self.episode_max_len.div_ceil(repeat));
        (self.d4pg.v_min.unwrap_or(lo), self.d4pg.v_max.unwrap_or(hi))
    }

    /// The frame stack of a pixel run (`None`: the run observes the state).
    pub fn pixel_settings(&self) -> Option<crate::envs::pixels::PixelSettings> {
        (self.observation == Observation::Pixels).then(|| self.pixels.settings())
    }

    /// Bytes a pixel run needs beyond a state run's ([`PixelSpec::memory_bytes`]); 0 for a state run.
    pub fn pixel_memory_bytes(&self) -> u64 {
        self.pixel_settings().map_or(0, |_| self.pixels.memory_bytes(self))
    }

    /// The size of the critic ensemble: `critics`, or the algorithm's own.
    pub fn critics(&self) -> usize {
        self.critics.unwrap_or(match self.algorithm {
            Algorithm::Ddpg | Algorithm::D4pg => 1,
            Algorithm::Td3 | Algorithm::Sac | Algorithm::SacAutotune => 2,
        })
    }
}

fn is_true(b: &bool) -> bool {
    *b
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Periodic checkpoints of a run (see [`crate::checkpoint`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CheckpointSpec {
    /// Write a checkpoint after every this many training episodes; 0: only
    /// when the process is asked to stop (SIGINT, SIGTERM, SIGUSR1).
    #[serde(deserialize_with = "count")]
    pub every_n_episodes: usize,
}

impl Default for CheckpointSpec {
    fn default() -> Self {
        CheckpointSpec { every_n_episodes: 0 }
    }
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            env: EnvId::PendulumV0,
            algorithm: Algorithm::Ddpg,
            replay: ReplayKind::Uniform,
            seed: 0,
            episodes: 300,
            episode_max_len: 200,
            random_episodes: 10,
            batch_size: 30,
            replay_min_size: 2500,
            replay_max_size: 1_000_000,
            actor_lr: 1e-4,
            critic_lr: 1e-4,
            weight_decay: 0.0,
            discount: 0.99,
            soft_target_tau: 0.001,
            n_updates_per_step: 1,
            hidden: vec![256, 256],
            test: TestSpec::default(),
            epsilon: EpsilonSpec::default(),
            ou: OuSpec::default(),
            clip_exploration: true,
            prioritized: PrioritizedSpec::default(),
            alpha: 0.2,
            alpha_lr: 1e-4,
            target_entropy: None,
            target_update_interval: 1,
            policy_delay: 2,
            target_noise: 0.2,
            target_noise_clip: 0.5,
            exploration_noise: 0.1,
            critics: None,
            pre_activation_weight: 0.0,
            inverted_gradients: false,
            d4pg: D4pgSpec::default(),
            observation: Observation::State,
            pixels: PixelSpec::default(),
            schedule: Vec::new(),
            checkpoint: CheckpointSpec::default(),
            program: None,
        }
    }
}

/// Why a spec cannot run, and the fields (dotted paths) the problem is about.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The fields involved, the most likely culprit first.
    pub fields: Vec<&'static str>,
    /// What is wrong, with the valid range.
    pub message: String,
}

impl RunSpec {
    /// The environment's name: a built-in run's `env`; a program run's
    /// parameter `env`, or `program` when it has none.
    pub fn env_name(&self) -> String {
        match &self.program {
            Some(p) => p.env().unwrap_or_else(|| "program".to_owned()),
            None => self.env.name().to_owned(),
        }
    }

    /// The (replay, algorithm) of the durations table: `program` for a program run.
    pub fn method(&self) -> (String, String) {
        match &self.program {
            Some(_) => ("—".to_owned(), "program".to_owned()),
            None => (self.replay.to_string(), self.algorithm.to_string()),
        }
    }

    /// Problems that make the spec impossible to run (empty when it is valid).
    pub fn problems(&self) -> Vec<Problem> {
        let mut p = Vec::new();
        let mut need = |ok: bool, fields: &[&'static str], message: String| {
            if !ok {
                p.push(Problem { fields: fields.to_vec(), message });
            }
        };
        need(self.episodes >= 1, &["episodes"], format!("episodes must be at least 1 (got {})", self.episodes));
        need(
            self.episode_max_len >= 1,
            &["episode_max_len"],
            format!("episode_max_len must be at least 1 (got {})", self.episode_max_len),
        );
        need(self.batch_size >= 1, &["batch_size"], format!("batch_size must be at least 1 (got {})", self.batch_size));
        need(
            self.replay_min_size >= self.batch_size,
            &["replay_min_size", "batch_size"],
            format!("replay_min_size ({}) must be at least batch_size ({})", self.replay_min_size, self.batch_size),
        );
        need(
            self.replay_max_size >= self.replay_min_size,
            &["replay_max_size", "replay_min_size"],
            format!(
                "replay_max_size ({}) must be at least replay_min_size ({})",
                self.replay_max_size, self.replay_min_size
            ),
        );
        need(!self.hidden.is_empty(), &["hidden"], "hidden must list at least one layer width".into());
        need(
            self.hidden.iter().all(|&h| h >= 1),
            &["hidden"],
            format!("hidden widths must be at least 1 (got {:?})", self.hidden),
        );
        need(
            self.soft_target_tau > 0.0 && self.soft_target_tau <= 1.0,
            &["soft_target_tau"],
            format!("soft_target_tau must be in (0, 1] (got {})", self.soft_target_tau),
        );
        need(
            (0.0..=1.0).contains(&self.discount),
            &["discount"],
            format!("discount must be in [0, 1] (got {})", self.discount),
        );
        for (field, value) in [
            ("actor_lr", self.actor_lr),
            ("critic_lr", self.critic_lr),
            ("alpha_lr", self.alpha_lr),
            ("weight_decay", self.weight_decay),
            ("pre_activation_weight", self.pre_activation_weight),
        ] {
            need(
                value.is_finite() && value >= 0.0,
                &[field],
                format!("{field} must be a finite number ≥ 0 (got {value})"),
            );
        }
        need(
            self.test.every_n_episode >= 1,
            &["test.every_n_episode"],
            format!("test.every_n_episode must be at least 1 (got {})", self.test.every_n_episode),
        );
        need(
            self.test.n_tests >= 1,
            &["test.n_tests"],
            format!("test.n_tests must be at least 1 (got {})", self.test.n_tests),
        );
        need(
            self.epsilon.decay > 0.0,
            &["epsilon.decay"],
            format!("epsilon.decay must be > 0 (got {})", self.epsilon.decay),
        );
        need(self.ou.sigma >= 0.0, &["ou.sigma"], format!("ou.sigma must be ≥ 0 (got {})", self.ou.sigma));
        need(self.ou.theta >= 0.0, &["ou.theta"], format!("ou.theta must be ≥ 0 (got {})", self.ou.theta));
        need(self.alpha.is_finite() && self.alpha > 0.0, &["alpha"], format!("alpha must be > 0 (got {})", self.alpha));
        need(
            self.target_entropy.is_none_or(f64::is_finite),
            &["target_entropy"],
            "target_entropy must be a finite number".into(),
        );
        need(
            self.target_update_interval >= 1,
            &["target_update_interval"],
            "target_update_interval must be at least 1".into(),
        );
        need(self.policy_delay >= 1, &["policy_delay"], "policy_delay must be at least 1".into());
        need(self.critics != Some(0), &["critics"], "critics must be at least 1".into());
        for (field, value) in [
            ("target_noise", self.target_noise),
            ("target_noise_clip", self.target_noise_clip),
            ("exploration_noise", self.exploration_noise),
        ] {
            need(value.is_finite() && value >= 0.0, &[field], format!("{field} must be ≥ 0 (got {value})"));
        }
        let pr = &self.prioritized;
        need(pr.alpha >= 0.0, &["prioritized.alpha"], format!("prioritized.alpha must be ≥ 0 (got {})", pr.alpha));
        need(
            (0.0..=1.0).contains(&pr.beta_start),
            &["prioritized.beta_start"],
            format!("prioritized.beta_start must be in [0, 1] (got {})", pr.beta_start),
        );
        need(
            pr.beta_frames > 0.0,
            &["prioritized.beta_frames"],
            format!("prioritized.beta_frames must be > 0 (got {})", pr.beta_frames),
        );
        need(pr.eps > 0.0, &["prioritized.eps"], format!("prioritized.eps must be > 0 (got {})", pr.eps));
        let sac = matches!(self.algorithm, Algorithm::Sac | Algorithm::SacAutotune);
        for (field, set) in [
            ("pre_activation_weight", self.pre_activation_weight != 0.0),
            ("inverted_gradients", self.inverted_gradients),
        ] {
            need(
                !(set && sac),
                &[field, "algorithm"],
                format!("{field} guards deterministic actors (ddpg, td3, d4pg); SAC's actor is stochastic"),
            );
        }
        need(
            !(self.inverted_gradients && self.pre_activation_weight != 0.0),
            &["inverted_gradients", "pre_activation_weight"],
            "inverted_gradients leaves no tanh to guard: pre_activation_weight must be 0 with it".into(),
        );
        if self.algorithm == Algorithm::D4pg && self.program.is_none() {
            p.extend(self.d4pg.problems(self));
        } else if !self.d4pg.is_default() {
            p.push(self.d4pg.misplaced(self));
        }
        match self.observation {
            Observation::Pixels if self.program.is_some() => p.push(Problem {
                fields: vec!["observation", "program"],
                message: "a program run observes what its program does: observation: pixels is the built-in agents'"
                    .into(),
            }),
            Observation::Pixels => p.extend(self.pixels.problems(self)),
            Observation::State if !self.pixels.is_default() => p.push(self.pixels.misplaced()),
            Observation::State => {}
        }
        p.extend(super::schedule::problems(self));
        p
    }
}
