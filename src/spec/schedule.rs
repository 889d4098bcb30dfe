//! A hyperparameter schedule: stages that change a run's settings at episode
//! boundaries — what Population-Based Training's explore step does to a
//! member, and what replaying a member's schedule on other seeds applies.
//!
//! A stage takes effect once `after` episodes are done (from episode
//! `after + 1` on) and holds until the next one. Only settings change — the
//! learning rates, τ, the batch size, SAC's fixed α; what the agent has learnt
//! (networks, optimiser moments, the replay, SAC-autotune's α) carries on.
//! Nothing of a run's first E episodes depends on its stages after E, so a run
//! with a stage at E continues exactly from the last checkpoint of the same run
//! of E episodes without it ([`crate::search::continuation`]).

use super::run_spec::{Algorithm, Problem, RunSpec};
use serde::{Deserialize, Serialize};

/// One change of settings (absent fields keep their values).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    /// Episodes done when the stage takes effect (≥ 1, below `episodes`).
    pub after: usize,
    /// Adam learning rate of the actor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actor_lr: Option<f64>,
    /// Adam learning rate of the critics (and of a pixel run's encoder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub critic_lr: Option<f64>,
    /// SAC-autotune: Adam learning rate of log α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_lr: Option<f64>,
    /// Polyak rate τ of the target networks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soft_target_tau: Option<f64>,
    /// Transitions per update.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch_size: Option<usize>,
    /// SAC (fixed temperature): α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
}

/// The fields a stage can set, as the spec names them.
pub const SCHEDULABLE: [&str; 6] = ["actor_lr", "critic_lr", "alpha_lr", "soft_target_tau", "batch_size", "alpha"];

impl Stage {
    /// The settings of `spec` with this stage's applied.
    fn apply(&self, spec: &mut RunSpec) {
        let set = |to: &mut f64, value: Option<f64>| *to = value.unwrap_or(*to);
        set(&mut spec.actor_lr, self.actor_lr);
        set(&mut spec.critic_lr, self.critic_lr);
        set(&mut spec.alpha_lr, self.alpha_lr);
        set(&mut spec.soft_target_tau, self.soft_target_tau);
        set(&mut spec.alpha, self.alpha);
        spec.batch_size = self.batch_size.unwrap_or(spec.batch_size);
    }

    /// Sets `field` (one of [`SCHEDULABLE`]) to `value`; `false` for another field.
    pub fn set(&mut self, field: &str, value: f64) -> bool {
        let slot = match field {
            "actor_lr" => &mut self.actor_lr,
            "critic_lr" => &mut self.critic_lr,
            "alpha_lr" => &mut self.alpha_lr,
            "soft_target_tau" => &mut self.soft_target_tau,
            "alpha" => &mut self.alpha,
            "batch_size" => {
                self.batch_size = Some(value.round() as usize);
                return true;
            }
            _ => return false,
        };
        *slot = Some(value);
        true
    }

    /// Whether it sets nothing.
    pub fn is_empty(&self) -> bool {
        *self == Stage { after: self.after, ..Stage::default() }
    }
}

impl RunSpec {
    /// The spec in force once `done` episodes are done: every stage with
    /// `after ≤ done` applied in order (the schedule itself kept).
    pub fn at(&self, done: usize) -> RunSpec {
        let mut spec = self.clone();
        for stage in self.schedule.iter().take_while(|s| s.after <= done) {
            stage.apply(&mut spec);
        }
        spec
    }
}

/// The dotted paths of the first stages (a problem names its stage where it can).
const STAGE_PATHS: [&str; 16] = [
    "schedule.0",
    "schedule.1",
    "schedule.2",
    "schedule.3",
    "schedule.4",
    "schedule.5",
    "schedule.6",
    "schedule.7",
    "schedule.8",
    "schedule.9",
    "schedule.10",
    "schedule.11",
    "schedule.12",
    "schedule.13",
    "schedule.14",
    "schedule.15",
];

/// What makes `spec`'s schedule impossible to run.
pub fn problems(spec: &RunSpec) -> Vec<Problem> {
    let mut p = Vec::new();
    if spec.program.is_some() && !spec.schedule.is_empty() {
        let message = "a program run's settings are its program's: schedule is the built-in agents'".into();
        p.push(Problem { fields: vec!["schedule", "program"], message });
    }
    if spec.program.is_some() || spec.schedule.is_empty() {
        return p;
    }
    let (actors, episodes) = (spec.actors(), spec.episodes);
    let base: Vec<String> =
        RunSpec { schedule: Vec::new(), ..spec.clone() }.problems().into_iter().map(|q| q.message).collect();
    let mut before = 0;
    for (i, stage) in spec.schedule.iter().enumerate() {
        let fields = STAGE_PATHS.get(i).map_or(vec!["schedule"], |&path| vec![path, "schedule"]);
        let mut need = |ok: bool, message: String| {
            if !ok {
                p.push(Problem { fields: fields.clone(), message: format!("schedule stage {}: {message}", i + 1) });
            }
        };
        let at = stage.after;
        need(
            at > before && at < episodes,
            format!(
                "`after` ({at}) must be above {} and below episodes ({episodes})",
                match i {
                    0 => "0".to_owned(),
                    _ => format!("the previous stage's ({before})"),
                }
            ),
        );
        need(at % actors == 0, format!("`after` ({at}) must be a multiple of d4pg.actors ({actors})"));
        need(!stage.is_empty(), format!("sets nothing (a stage can set {})", SCHEDULABLE.join(", ")));
        need(
            stage.alpha.is_none() || spec.algorithm == Algorithm::Sac,
            "alpha is the temperature of sac (fixed α): sac_autotune learns its α, the other algorithms have none"
                .into(),
        );
        need(stage.alpha_lr.is_none() || spec.algorithm == Algorithm::SacAutotune, "alpha_lr is sac_autotune's".into());
        // Its values against the rest of the spec (batch_size against replay_min_size …).
        let mut alone = RunSpec { schedule: Vec::new(), ..spec.clone() };
        stage.apply(&mut alone);
        for problem in alone.problems().into_iter().filter(|q| !base.contains(&q.message)) {
            need(false, problem.message);
        }
        before = at.max(before);
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settings_in_force_are_the_stages_up_to_the_episodes_done_and_an_empty_schedule_keeps_ids() {
        let spec = RunSpec {
            episodes: 30,
            schedule: vec![
                Stage { after: 10, actor_lr: Some(1e-3), batch_size: Some(64), ..Stage::default() },
                Stage { after: 20, actor_lr: Some(5e-4), soft_target_tau: Some(0.01), ..Stage::default() },
            ],
            ..RunSpec::default()
        };
        assert!(spec.problems().is_empty(), "{:?}", spec.problems());
        let base = RunSpec::default();
        for (done, actor_lr, batch, tau) in [
            (0, base.actor_lr, base.batch_size, base.soft_target_tau),
            (9, 1e-4, 30, 0.001),
            (10, 1e-3, 64, 0.001),
            (25, 5e-4, 64, 0.01),
        ] {
            let now = spec.at(done);
            assert_eq!((now.actor_lr, now.batch_size, now.soft_target_tau), (actor_lr, batch, tau), "after {done}");
            assert_eq!(now.critic_lr, base.critic_lr, "a field no stage sets keeps its value");
        }
        assert!(!crate::spec::canonical_json(&base).contains("schedule"), "an empty schedule is not in the id");
        assert_ne!(crate::spec::run_id(&spec), crate::spec::run_id(&RunSpec { schedule: Vec::new(), ..spec.clone() }));
        let mut stage = Stage::default();
        for field in SCHEDULABLE {
            assert!(stage.set(field, 32.0), "{field}");
        }
        assert!(!stage.set("discount", 0.9), "discount is not a setting a stage changes");
        assert_eq!(stage.batch_size, Some(32));
    }
}
