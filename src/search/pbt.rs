//! Population-Based Training (Jaderberg et al. 2017), synchronous, with
//! Ray Tune's exploit and explore: the search's configurations are the
//! population (one per grid point: members copy each other's networks only
//! within one), trained `interval` episodes a generation. After every
//! generation but the last, each population is ranked by the objective on its
//! tuning seeds; each of its bottom ⌈q·N⌉ (at most N/2) copies a member of the
//! top ⌈q·N⌉ drawn uniformly — networks, optimiser moments, generators and the
//! replay buffer, the whole checkpoint of every one of its tuning-seed runs —
//! and explores: each parameter a stage can set is drawn afresh from its
//! distribution with probability `resample`, else multiplied by one of
//! `perturb` (drawn uniformly) and clamped to its range.
//!
//! A member is a root configuration and a schedule ([`crate::spec::Stage`]):
//! its run on seed s at generation g is the root's run with seed s,
//! (g + 1)·interval episodes and the schedule. An exploiting member's schedule
//! is its parent's with a stage at the generation's end, so its runs continue
//! the parent's last checkpoints exactly ([`super::continuation`]), and every
//! run is content-addressed like any other. Decisions come from the stored
//! runs' scores and the search's seed alone: a PBT started again makes the
//! same decisions and trains only what is missing. The best member of the
//! last generation is replayed — its root and schedule on the held-out seeds.

use super::objective;
use super::plan::{Role, SearchPlan};
use super::Distribution;
use crate::rng::{self, Rng};
use crate::spec::sweep::{config_key, PlannedRun};
use crate::spec::{run_id, Algorithm, RunSpec, Stage, SCHEDULABLE};
use crate::stats::robust::{self, Estimate};
use rand::Rng as _;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// The generator stream of PBT's decisions (one per generation), apart from the sampler's.
const PBT_STREAM: u64 = 2 << 32;

/// How PBT exploits and explores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PbtSettings {
    /// Episodes of a generation.
    pub interval: usize,
    /// Fraction of a population replaced (from the bottom) and copied from (the top): Ray's 0.25.
    pub quantile: f64,
    /// Probability that an explored parameter is drawn afresh: Ray's 0.25.
    pub resample: f64,
    /// Factors a perturbed parameter is multiplied by, one drawn uniformly: Ray's 0.8 and 1.2.
    pub perturb: Vec<f64>,
}

impl Default for PbtSettings {
    fn default() -> Self {
        PbtSettings { interval: 20, quantile: 0.25, resample: 0.25, perturb: vec![0.8, 1.2] }
    }
}

/// A member of the population: where it started and how its settings changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Member {
    /// The configuration its networks descend from (its runs are that configuration's, rescheduled).
    pub root: usize,
    /// The stages its lineage applied.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub schedule: Vec<Stage>,
    /// Each searched parameter's value in force, in the space's order.
    pub values: Vec<(String, Value)>,
}

/// One member at the end of one generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standing {
    /// The member's number (its configuration's at generation 0).
    pub member: usize,
    /// The member it copied at this generation's start, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<usize>,
    #[serde(flatten)]
    pub state: Member,
    /// Its runs' ids, the tuning seeds in order.
    pub runs: Vec<String>,
    /// The objective over its tuning seeds (and the seeds' scores), if every run could be scored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub score: Option<Estimate>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<f64>,
}

/// A generation: every member's standing at its end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Generation {
    /// Episodes trained by its end.
    pub episodes: usize,
    pub members: Vec<Standing>,
}

/// The population at the start: one member per configuration.
pub fn founders(plan: &SearchPlan) -> Vec<Member> {
    (plan.configs.iter().enumerate())
        .map(|(c, config)| Member { root: c, schedule: Vec::new(), values: config.values.clone() })
        .collect()
}

/// `member`'s run on `seed` at `episodes`, labelled `m<member> g<generation>`;
/// it keeps its last checkpoint unless it is the last generation's.
pub fn run(plan: &SearchPlan, member: usize, state: &Member, seed: u64, generation: usize) -> PlannedRun {
    let pbt = plan.pbt.as_ref().expect("a PBT search");
    let episodes = (generation + 1) * pbt.interval;
    let spec = RunSpec { seed, episodes, schedule: state.schedule.clone(), ..plan.configs[state.root].spec.clone() };
    PlannedRun {
        id: run_id(&spec),
        config_key: config_key(&spec),
        config: format!("m{member} g{generation}"),
        seed,
        spec,
        role: Some(Role::Rung { rung: generation }),
        keep_checkpoint: episodes < plan.schedule.max_episodes,
    }
}

/// The replay of `state`'s schedule on the held-out seeds, at the full budget.
pub fn replay(plan: &SearchPlan, state: &Member) -> Vec<PlannedRun> {
    let episodes = plan.schedule.max_episodes;
    let base = &plan.configs[state.root];
    (plan.final_seeds.iter())
        .map(|&seed| {
            let spec = RunSpec { seed, episodes, schedule: state.schedule.clone(), ..base.spec.clone() };
            PlannedRun {
                id: run_id(&spec),
                config_key: config_key(&spec),
                config: format!("{} (replayed schedule)", base.label),
                seed,
                spec,
                role: Some(Role::Final),
                keep_checkpoint: false,
            }
        })
        .collect()
}

/// Scores `members`' runs at `generation` from the stored runs.
pub fn standings(plan: &SearchPlan, out: &Path, generation: usize, members: &[(Option<usize>, Member)]) -> Generation {
    let pbt = plan.pbt.as_ref().expect("a PBT search");
    let members = (members.iter().enumerate())
        .map(|(m, (parent, state))| {
            let runs: Vec<PlannedRun> = plan.tuning_seeds.iter().map(|&s| run(plan, m, state, s, generation)).collect();
            let seeds: Result<Vec<f64>, String> = runs.iter().map(|r| objective::score(plan, out, r)).collect();
            let (score, seeds) = match seeds {
                Ok(x) => (Some(aggregate(plan, &x)), x),
                Err(_) => (None, Vec::new()),
            };
            let runs = runs.into_iter().map(|r| r.id).collect();
            Standing { member: m, parent: *parent, state: state.clone(), runs, score, seeds }
        })
        .collect();
    Generation { episodes: (generation + 1) * pbt.interval, members }
}

/// The aggregate of a member's seeds, with the seeds' range as its interval
/// (a tuning population has few seeds; a bootstrap of them would only give their range).
fn aggregate(plan: &SearchPlan, seeds: &[f64]) -> Estimate {
    let value = match plan.aggregate {
        super::halving::Aggregate::Mean => seeds.iter().sum::<f64>() / seeds.len() as f64,
        super::halving::Aggregate::Iqm => robust::iqm(seeds),
    };
    let (low, high) = seeds.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
    Estimate { value, low, high }
}

/// The next generation's members from the standings of `done` (generation
/// `g`): each population's bottom copy its top and explore. Unscored members
/// rank last.
pub fn next(plan: &SearchPlan, done: &Generation, g: usize) -> Vec<(Option<usize>, Member)> {
    let pbt = plan.pbt.as_ref().expect("a PBT search");
    let mut rng = rng::seeded(plan.seed);
    rng.set_stream(PBT_STREAM | g as u64);
    let mut next: Vec<(Option<usize>, Member)> = done.members.iter().map(|s| (None, s.state.clone())).collect();
    let after = done.episodes;
    let mut populations: Vec<Vec<usize>> = Vec::new();
    for (m, s) in done.members.iter().enumerate() {
        let grid = &plan.configs[s.state.root].grid;
        match populations.iter_mut().find(|p| plan.configs[done.members[p[0]].state.root].grid == *grid) {
            Some(p) => p.push(m),
            None => populations.push(vec![m]),
        }
    }
    for mut population in populations {
        let n = population.len();
        let k = ((n as f64 * pbt.quantile).ceil() as usize).min(n / 2);
        if k == 0 {
            continue;
        }
        let value = |m: usize| done.members[m].score.as_ref().map_or(f64::NEG_INFINITY, |e| e.value);
        population.sort_by(|&a, &b| value(b).total_cmp(&value(a)).then(a.cmp(&b)));
        let (top, bottom) = (population[..k].to_vec(), population[n - k..].to_vec());
        for m in bottom {
            let parent = top[rng.random_range(0..k)];
            let from = &done.members[parent].state;
            let values = explore(plan, from, &mut rng);
            let mut stage = Stage { after, ..Stage::default() };
            for ((name, v), param) in values.iter().zip(&plan.params) {
                debug_assert_eq!(name, &param.name);
                let x = v.as_f64().unwrap_or_default();
                for field in &param.sets {
                    if schedulable(field, plan.configs[from.root].spec.algorithm) {
                        stage.set(field, x);
                    }
                }
            }
            let mut schedule = from.schedule.clone();
            if !stage.is_empty() {
                schedule.push(stage);
            }
            next[m] = (Some(parent), Member { root: from.root, schedule, values });
        }
    }
    next
}

/// Whether a stage can set `field` for `algorithm` ([`crate::spec::Stage`]).
pub fn schedulable(field: &str, algorithm: Algorithm) -> bool {
    SCHEDULABLE.contains(&field)
        && (field != "alpha" || algorithm == Algorithm::Sac)
        && (field != "alpha_lr" || algorithm == Algorithm::SacAutotune)
}

/// `from`'s values explored: each parameter whose fields a stage can all set
/// resampled with probability `resample`, else perturbed; the others kept.
fn explore(plan: &SearchPlan, from: &Member, rng: &mut Rng) -> Vec<(String, Value)> {
    let pbt = plan.pbt.as_ref().expect("a PBT search");
    let algorithm = plan.configs[from.root].spec.algorithm;
    (from.values.iter().zip(&plan.params))
        .map(|((name, v), param)| {
            if !param.sets.iter().all(|f| schedulable(f, algorithm)) {
                return (name.clone(), v.clone());
            }
            let (resample, u, factor) = (rng.random::<f64>() < pbt.resample, rng.random::<f64>(), rng.random::<f64>());
            let value = if resample {
                param.distribution.at(u)
            } else {
                let factor = pbt.perturb[((factor * pbt.perturb.len() as f64) as usize).min(pbt.perturb.len() - 1)];
                perturbed(&param.distribution, v, factor)
            };
            (name.clone(), value)
        })
        .collect()
}

/// `v` × `factor`, clamped to the distribution's range (an integer rounded; a choice kept).
fn perturbed(d: &Distribution, v: &Value, factor: f64) -> Value {
    let x = v.as_f64().unwrap_or_default() * factor;
    match d {
        Distribution::Uniform { low, high } | Distribution::LogUniform { low, high } => {
            Value::from(x.clamp(*low, *high))
        }
        Distribution::Int { low, high } => Value::from((x.round() as i64).clamp(*low, *high)),
        Distribution::Choice(_) => v.clone(),
    }
}

/// The best member of the last generation: the highest score, then the lower member number.
pub fn best(last: &Generation) -> Option<&Standing> {
    let value = |s: &Standing| s.score.as_ref().map(|e| e.value);
    last.members.iter().filter(|s| s.score.is_some()).fold(None, |best: Option<&Standing>, s| match best {
        Some(b) if value(b) >= value(s) => Some(b),
        _ => Some(s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perturbed_value_is_multiplied_and_clamped_to_its_range() {
        let lr = Distribution::LogUniform { low: 1e-4, high: 1e-3 };
        assert_eq!(perturbed(&lr, &Value::from(5e-4), 1.2), Value::from(5e-4 * 1.2));
        assert_eq!(perturbed(&lr, &Value::from(9e-4), 1.2), Value::from(1e-3), "clamped at the top");
        assert_eq!(perturbed(&lr, &Value::from(1.1e-4), 0.8), Value::from(1e-4), "and at the bottom");
        let batch = Distribution::Int { low: 32, high: 256 };
        assert_eq!(perturbed(&batch, &Value::from(100), 1.2), Value::from(120));
        assert_eq!(perturbed(&batch, &Value::from(250), 1.2), Value::from(256));
        let shape = Distribution::Choice(vec![Value::from(1), Value::from(2)]);
        assert_eq!(perturbed(&shape, &Value::from(2), 0.8), Value::from(2), "a choice is only resampled");
    }

    #[test]
    fn only_settings_a_stage_can_change_for_the_algorithm_are_explored() {
        assert!(schedulable("actor_lr", Algorithm::Ddpg) && schedulable("batch_size", Algorithm::D4pg));
        assert!(schedulable("alpha", Algorithm::Sac) && !schedulable("alpha", Algorithm::SacAutotune));
        assert!(schedulable("alpha_lr", Algorithm::SacAutotune) && !schedulable("alpha_lr", Algorithm::Sac));
        assert!(!schedulable("discount", Algorithm::Sac) && !schedulable("hidden", Algorithm::Sac));
    }
}
