//! A search as its sweep file plans it: the sampled configurations (crossed
//! with the grid), the tuning and held-out seeds, the objective and the
//! ladder of budgets. It is stored in the sweep folder's plan.json, so a
//! search is a function of its file and the runs it has stored.

use super::halving::{Aggregate, Schedule};
use super::objective::Objective;
use super::space::{Distribution, Sampler};
use super::tpe::TpeSettings;
use crate::spec::sweep::{config_key, PlannedRun};
use crate::spec::{run_id, RunSpec};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One searched parameter: its distribution and the fields its value sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Param {
    /// Its name in the file (and in the report).
    pub name: String,
    /// How it is drawn.
    pub distribution: Distribution,
    /// The RunSpec fields (dotted), or program parameters, that take its value.
    pub sets: Vec<String>,
}

/// One configuration of the search: a sampled point at one grid point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// Its number, from 0: sampled points in order, the grid's points within each.
    pub number: usize,
    /// `#3 lr=0.000312 soft_target_tau=0.00417 algorithm=sac`.
    pub label: String,
    /// Each parameter's value, in the space's order.
    pub values: Vec<(String, Value)>,
    /// Its grid point's values (`axis=value`), empty without a grid.
    pub grid: Vec<String>,
    /// The run at the largest budget, seed 0.
    pub spec: RunSpec,
}

/// The whole search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchPlan {
    /// The space, in file order.
    pub params: Vec<Param>,
    /// Where the configurations lie.
    pub sampler: Sampler,
    /// With TPE: how it proposes, and where it ends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tpe: Option<TpePlan>,
    /// With Population-Based Training: how it exploits and explores ([`super::pbt`]);
    /// `schedule.max_episodes` is then its members' budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pbt: Option<super::pbt::PbtSettings>,
    /// Seed of the sampler and of the promotions' bootstrap.
    pub seed: u64,
    /// Seeds every configuration is judged on.
    pub tuning_seeds: Vec<u64>,
    /// Seeds the chosen configurations are re-run on (disjoint from the tuning seeds).
    pub final_seeds: Vec<u64>,
    /// Configurations chosen at the last rung for the held-out runs.
    pub top: usize,
    /// What a run scores at a budget.
    pub objective: Objective,
    /// How a configuration's tuning seeds are pooled.
    pub aggregate: Aggregate,
    /// The budgets.
    pub schedule: Schedule,
    /// For a program search, the program parameter that carries the budget
    /// (`episodes` or `total_timesteps`); built-in runs set `episodes`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget_param: Option<String>,
    /// Every configuration.
    pub configs: Vec<Config>,
}

/// How a TPE search proposes, and the sampled points it ends at (its Sobol
/// points and proposals together; the plan's `configs` are those planned so far).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TpePlan {
    #[serde(flatten)]
    pub settings: TpeSettings,
    pub points: usize,
}

/// Which part of a search a run belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Role {
    /// A tuning run of rung `rung` (0 is the smallest budget).
    Rung { rung: usize },
    /// A held-out run of a chosen configuration.
    Final,
}

impl SearchPlan {
    /// What a budget counts: `episodes`, or a program's `timesteps`.
    pub fn unit(&self) -> &'static str {
        match self.budget_param.as_deref() {
            Some("total_timesteps") => "timesteps",
            _ => "episodes",
        }
    }

    /// Episodes of each rung.
    pub fn rungs(&self) -> Vec<usize> {
        self.schedule.rungs()
    }

    /// The schedule in words: successive halving over its rungs, or, with one
    /// rung, every configuration to the full budget.
    pub fn schedule_text(&self) -> String {
        match self.rungs().as_slice() {
            [only] => format!("every configuration to {only} {}, no pruning", self.unit()),
            rungs => format!("successive halving over {rungs:?} {} (η {})", self.unit(), self.schedule.eta),
        }
    }

    /// Configuration `c`'s run with `seed` at `budget` episodes (or the
    /// program's budget unit), for `role`. A rung run that may be promoted
    /// keeps its last checkpoint, to be continued from.
    pub fn run(&self, c: usize, seed: u64, budget: usize, role: Role) -> PlannedRun {
        let config = &self.configs[c];
        let mut spec = RunSpec { seed, ..config.spec.clone() };
        match (&self.budget_param, spec.program.as_mut()) {
            (Some(param), Some(program)) => _ = program.params.insert(param.clone(), Value::from(budget)),
            _ => spec.episodes = budget,
        }
        let keep_checkpoint =
            matches!(role, Role::Rung { rung } if rung + 1 < self.rungs().len()) && spec.program.is_none();
        PlannedRun {
            id: run_id(&spec),
            config_key: config_key(&spec),
            config: config.label.clone(),
            seed,
            spec,
            role: Some(role),
            keep_checkpoint,
        }
    }

    /// The runs of rung `rung` for the configurations `alive`, tuning seeds within each.
    pub fn rung_runs(&self, rung: usize, alive: &[usize]) -> Vec<PlannedRun> {
        let budget = self.rungs()[rung];
        alive
            .iter()
            .flat_map(|&c| self.tuning_seeds.iter().map(move |&s| self.run(c, s, budget, Role::Rung { rung })))
            .collect()
    }

    /// The held-out runs of the chosen configurations.
    pub fn final_runs(&self, chosen: &[usize]) -> Vec<PlannedRun> {
        let budget = self.schedule.max_episodes;
        chosen
            .iter()
            .flat_map(|&c| self.final_seeds.iter().map(move |&s| self.run(c, s, budget, Role::Final)))
            .collect()
    }

    /// Tuning episodes (or budget units) of the whole ladder, with continuation.
    pub fn tuning_budget(&self) -> usize {
        self.schedule.episodes(self.configs.len(), self.tuning_seeds.len())
    }

    /// The same space as a full grid at the largest budget, on the tuning seeds.
    pub fn grid_budget(&self) -> usize {
        self.configs.len() * self.tuning_seeds.len() * self.schedule.max_episodes
    }
}

/// A number as a label shows it: 3 significant digits.
pub fn short(v: &Value) -> String {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or_default();
            // Decimals for 3 significant digits, counted without a (platform) log10.
            let (mut digits, mut m) = (0, x.abs());
            while m != 0.0 && m < 100.0 && digits < 12 {
                m *= 10.0;
                digits += 1;
            }
            let s = format!("{x:.digits$}");
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_owned()
            } else {
                s
            }
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_show_three_significant_digits() {
        let shown: Vec<String> =
            [0.000312345, 117.0, 0.1, 2.5e-5, 1234.5, 0.0].iter().map(|&x| short(&Value::from(x))).collect();
        assert_eq!(shown, ["0.000312", "117", "0.1", "0.000025", "1234", "0"]);
        assert_eq!(short(&Value::from(64)), "64");
        assert_eq!(short(&Value::from("sac")), "sac");
    }
}
