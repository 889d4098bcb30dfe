//! D4PG's part of a RunSpec: the support of the value distribution, the
//! length of the multi-step returns, the number of actors and their noise.

use super::count;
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
    /// The lowest value of the support, in units of return; absent: the
    /// environment's lowest discounted return ([`RunSpec::d4pg_support`]),
    /// written into the resolved spec (spec.json, the run id).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_min: Option<f64>,
    /// The highest value of the support; absent: the environment's highest discounted return.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_max: Option<f64>,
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
    /// Clip dQ/da to [−1, 1] per action component (in the environment's
    /// action units) before it reaches the actor (acme's `clipping`). Off by
    /// default; only `true` enters the run id.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub dqda_clipping: bool,
    /// Copy both targets every this many updates (the paper's t_target,
    /// acme's `target_update_period`) instead of Polyak averaging at
    /// `soft_target_tau`. Absent (the default): τ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_update_period: Option<usize>,
    /// What prioritized replay gets of each transition: `cross_entropy` H(Y, p)
    /// (the default, the critic's loss) or `kl`, KL(Y ‖ p) = H(Y, p) − H(Y)
    /// (Rainbow's). Only `kl` enters the run id.
    #[serde(skip_serializing_if = "Priority::is_cross_entropy")]
    pub priority: Priority,
    /// The critic's Q at the start, in units of return: its last layer's
    /// biases are the log-probabilities of this value's projection onto the
    /// support mixed with a uniform share ([`Support::starting_logits`]).
    /// Absent (the default, out of run ids): near-uniform logits, Q at the
    /// support's midpoint.
    ///
    /// [`Support::starting_logits`]: crate::agents::nn::categorical::Support::starting_logits
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_value: Option<f64>,
}

/// What D4PG's prioritized replay gets of a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Priority {
    /// H(Y, p), the critic's loss of the transition.
    #[default]
    CrossEntropy,
    /// KL(Y ‖ p): zero where the critic already gives the target.
    Kl,
}

impl Priority {
    fn is_cross_entropy(&self) -> bool {
        *self == Priority::CrossEntropy
    }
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
        D4pgSpec {
            atoms: 51,
            v_min: None,
            v_max: None,
            n_step: 5,
            actors: 1,
            exploration: Noise::Gaussian,
            dqda_clipping: false,
            target_update_period: None,
            priority: Priority::CrossEntropy,
            initial_value: None,
        }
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
            ("d4pg.dqda_clipping", self.dqda_clipping != d.dqda_clipping),
            ("d4pg.target_update_period", self.target_update_period != d.target_update_period),
            ("d4pg.priority", self.priority != d.priority),
            ("d4pg.initial_value", self.initial_value != d.initial_value),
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
        let (v_min, v_max) = spec.d4pg_support();
        let ordered = v_min.is_finite() && v_max.is_finite() && v_min < v_max;
        need(
            ordered,
            &["d4pg.v_min", "d4pg.v_max"],
            format!("d4pg.v_min ({v_min}) must be below d4pg.v_max ({v_max}), both finite"),
        );
        // The support is built in float32: its ends and its first and last steps must stay apart there.
        let (lo, hi) = (v_min as f32, v_max as f32);
        let delta = (hi - lo) / (self.atoms.max(2) - 1) as f32;
        let apart = lo.is_finite() && hi.is_finite() && delta > 0.0 && lo + delta > lo && hi - delta < hi;
        need(
            !ordered || apart,
            &["d4pg.v_min", "d4pg.v_max"],
            format!(
                "d4pg.v_min ({}) and d4pg.v_max ({}) with {} atoms are too close for float32, the support's precision \
                 (its atoms would coincide): widen the interval, or use fewer atoms",
                v_min, v_max, self.atoms
            ),
        );
        if let Some(q) = self.initial_value {
            need(
                !ordered || (v_min..=v_max).contains(&q),
                &["d4pg.initial_value"],
                format!("d4pg.initial_value ({q}) must lie on the support, [{v_min}, {v_max}]"),
            );
        }
        need(self.n_step >= 1, &["d4pg.n_step"], format!("d4pg.n_step must be at least 1 (got {})", self.n_step));
        need(self.actors >= 1, &["d4pg.actors"], format!("d4pg.actors must be at least 1 (got {})", self.actors));
        need(
            self.target_update_period.is_none_or(|t| t >= 1),
            &["d4pg.target_update_period"],
            "d4pg.target_update_period must be at least 1 update (or left out for Polyak averaging at soft_target_tau)"
                .to_owned(),
        );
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

#[cfg(test)]
mod tests {
    use crate::envs::EnvId;
    use crate::spec::{canonical_json, run_id, Algorithm, D4pgSpec, Observation, RunSpec};

    fn d4pg(env: EnvId, d4pg: D4pgSpec) -> RunSpec {
        RunSpec { env, algorithm: Algorithm::D4pg, d4pg, ..RunSpec::default() }
    }

    #[test]
    fn the_default_support_holds_the_environments_discounted_returns_and_is_written_into_the_id() {
        // Pendulum: −(π² + 0.1·8² + 0.001·2²) a step for 1/(1 − 0.99) steps, nothing gained.
        let pendulum = d4pg(EnvId::PendulumV0, D4pgSpec::default());
        let (lo, hi) = pendulum.d4pg_support();
        assert!((lo + 1627.36044).abs() < 1e-3 && hi == 0.0, "({lo}, {hi})");
        // MountainCar: −0.1 a step at the action bounds, 100 once at the goal.
        let (car_lo, car_hi) = d4pg(EnvId::MountainCarContinuousV0, D4pgSpec::default()).d4pg_support();
        assert!((car_lo + 10.0).abs() < 1e-9 && car_hi == 100.0, "({car_lo}, {car_hi})");
        // Each agent step of a pixel run sums `action_repeat` rewards.
        let pixels = RunSpec { observation: Observation::Pixels, ..pendulum.clone() };
        assert!((pixels.d4pg_support().0 - 2.0 * lo).abs() < 1e-9);
        // The derived support is written into the resolved spec: the same run as one that states it.
        let stated = d4pg(EnvId::PendulumV0, D4pgSpec { v_min: Some(lo), v_max: Some(hi), ..D4pgSpec::default() });
        assert_eq!(run_id(&pendulum), run_id(&stated));
        assert!(canonical_json(&pendulum).contains(&format!(r#""v_max":0.0,"v_min":{lo}"#)));
        // A user's values win, one end at a time.
        let narrow = d4pg(EnvId::PendulumV0, D4pgSpec { v_max: Some(-10.0), ..D4pgSpec::default() });
        assert_eq!(narrow.d4pg_support(), (lo, -10.0));
        // Other algorithms' ids do not carry a support.
        assert!(!canonical_json(&RunSpec::default()).contains("v_min"));
    }
}
