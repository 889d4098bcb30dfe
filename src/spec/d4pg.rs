//! D4PG's part of a RunSpec: the support of the value distribution, the
//! length of the multi-step returns and the number of actors.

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
}

impl Default for D4pgSpec {
    fn default() -> Self {
        D4pgSpec { atoms: 51, v_min: -150.0, v_max: 150.0, n_step: 5, actors: 1 }
    }
}

impl D4pgSpec {
    /// Whether every field has its default (the section is then left out of run ids).
    pub fn is_default(&self) -> bool {
        *self == D4pgSpec::default()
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
        need(
            self.v_min.is_finite() && self.v_max.is_finite() && self.v_min < self.v_max,
            &["d4pg.v_min", "d4pg.v_max"],
            format!("d4pg.v_min ({}) must be below d4pg.v_max ({}), both finite", self.v_min, self.v_max),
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
