//! D4PG's part of a RunSpec: the support of the value distribution, the
//! length of the multi-step returns, the number of actors and their noise.

use super::run_spec::count;
use super::{Problem, RunSpec};
use serde::{Deserialize, Serialize};

/// D4PG (Barth-Maron et al. 2018): a categorical critic on `atoms` values
/// evenly spaced from `v_min` to `v_max` (in units of return), `n_step`-step
/// Bellman targets, and `actors` environments stepped in lockstep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct D4pgSpec {
    /// Atoms of the value distribution (the paper's 51).
    #[serde(deserialize_with = "count")]
    pub atoms: usize,
    /// The lowest value of the support.
    pub v_min: f64,
    /// The highest value of the support.
    pub v_max: f64,
    /// Rewards summed into one transition before bootstrapping (the paper's 5).
    #[serde(deserialize_with = "count")]
    pub n_step: usize,
    /// Environments stepped in lockstep, each with its own generators: a
    /// round is `actors` episodes, one per environment, and the updates of
    /// each of its steps.
    #[serde(deserialize_with = "count")]
    pub actors: usize,
    /// How the actors explore: `gaussian` (the paper's kind, σ =
    /// `exploration_noise`: 0.1 of the action scale by default, TD3's; the
    /// paper and acme use 0.3) or `ou` (the study's DDPG noise, ε·OU with the
    /// `ou` and `epsilon` settings, one process per actor). Only `ou` enters
    /// the run id.
    #[serde(skip_serializing_if = "Noise::is_gaussian")]
    pub exploration: Noise,
}

/// D4PG's exploration noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Noise {
    /// μ(s) + σ·N(0, 1) in units of the action scale.
    #[default]
    Gaussian,
    /// μ(s) + ε·OU, as the study's DDPG.
    Ou,
}

impl Noise {
    fn is_gaussian(&self) -> bool {
        *self == Noise::Gaussian
    }
}

impl Default for D4pgSpec {
    fn default() -> Self {
        D4pgSpec { atoms: 51, v_min: -150.0, v_max: 150.0, n_step: 5, actors: 1, exploration: Noise::Gaussian }
    }
}

impl D4pgSpec {
    /// Whether every field has its default (the section is then left out of run ids).
    pub fn is_default(&self) -> bool {
        *self == D4pgSpec::default()
    }

    /// The problem of settings that differ from the defaults on a run that is
    /// not D4PG's: they would change its id and nothing else.
    pub fn misplaced(&self, spec: &RunSpec) -> Problem {
        let d = D4pgSpec::default();
        let mut fields: Vec<&'static str> = [
            ("d4pg.atoms", self.atoms != d.atoms),
            ("d4pg.v_min", self.v_min != d.v_min),
            ("d4pg.v_max", self.v_max != d.v_max),
            ("d4pg.n_step", self.n_step != d.n_step),
            ("d4pg.actors", self.actors != d.actors),
            ("d4pg.exploration", self.exploration != d.exploration),
        ]
        .into_iter()
        .filter_map(|(field, differs)| differs.then_some(field))
        .collect();
        fields.push("algorithm");
        Problem {
            fields,
            message: format!(
                "the d4pg settings are D4PG's (algorithm: d4pg); on a {} run they would change the run id and nothing else",
                spec.algorithm
            ),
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
        need(self.atoms >= 2, &["d4pg.atoms"], format!("d4pg.atoms must be at least 2 (got {})", self.atoms));
        let ordered = self.v_min.is_finite() && self.v_max.is_finite() && self.v_min < self.v_max;
        need(
            ordered,
            &["d4pg.v_min", "d4pg.v_max"],
            format!("d4pg.v_min ({}) must be below d4pg.v_max ({}), both finite", self.v_min, self.v_max),
        );
        // The support is built in float32: its ends and its first and last steps must stay apart there.
        let (lo, hi) = (self.v_min as f32, self.v_max as f32);
        let delta = (hi - lo) / (self.atoms.max(2) - 1) as f32;
        let apart = lo.is_finite() && hi.is_finite() && delta > 0.0 && lo + delta > lo && hi - delta < hi;
        need(
            !ordered || apart,
            &["d4pg.v_min", "d4pg.v_max"],
            format!(
                "d4pg.v_min ({}) and d4pg.v_max ({}) with {} atoms are too close for float32, the support's precision \
                 (its atoms would coincide): widen the interval, or use fewer atoms",
                self.v_min, self.v_max, self.atoms
            ),
        );
        need(self.n_step >= 1, &["d4pg.n_step"], format!("d4pg.n_step must be at least 1 (got {})", self.n_step));
        need(self.actors >= 1, &["d4pg.actors"], format!("d4pg.actors must be at least 1 (got {})", self.actors));
        let k = self.actors.max(1);
        for (field, value) in [
            ("episodes", spec.episodes),
            ("test.every_n_episode", spec.test.every_n_episode),
            ("checkpoint.every_n_episodes", spec.checkpoint.every_n_episodes),
        ] {
            need(
                value % k == 0,
                &[field, "d4pg.actors"],
                format!("{field} ({value}) must be a multiple of d4pg.actors ({k}): the actors' episodes end together"),
            );
        }
        need(
            spec.critics.is_none_or(|c| c == 1),
            &["critics", "algorithm"],
            format!("D4PG has one distributional critic (got critics: {})", spec.critics.unwrap_or(1)),
        );
        p
    }
}
