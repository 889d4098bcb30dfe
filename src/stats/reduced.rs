//! What a sweep's curves reduce to, a batch of configurations at a time: the
//! per-episode aggregates, the final returns and the charts' mean steps and
//! seconds per episode. The curves of
//! a batch are dropped once added, so a report holds the aggregates, not
//! every run's curves.

use super::aggregate::{self, Aggregate};
use super::efficiency::RunCurves;
use super::step_grid::{self, XAxis};
use super::{robust, Metric, METRICS};
use crate::spec::sweep::PlannedRun;
use std::collections::BTreeMap;

/// Complete runs read together: each planned run with its curves, every run
/// of a configuration in one batch and in plan order.
pub type Batch<'a> = [(&'a PlannedRun, RunCurves)];

/// A configuration's mean environment steps and wall-clock seconds at the end
/// of each episode across its complete runs (the x of the charts' other axes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct XMeans {
    /// (episode, mean environment steps by its end), every episode any run has.
    pub steps: Vec<(i64, f64)>,
    /// Mean seconds from the start by the end of each of those episodes;
    /// `None` unless every run has its times.
    pub time: Option<Vec<f64>>,
    /// The episodes after which some run had a test phase, ascending.
    pub tested: Vec<i64>,
}

/// The sweep's curves, reduced.
#[derive(Debug, Default)]
pub struct Reduced {
    /// Per-episode aggregates of each metric, by configuration key then episode
    /// (once [`Reduced::finish`] has ordered them).
    pub per_episode: BTreeMap<Metric, Vec<Aggregate>>,
    /// Final return of each complete run that has one, by run id.
    pub finals: BTreeMap<String, f64>,
    /// Mean steps and seconds per episode, by configuration key.
    pub x_means: BTreeMap<String, XMeans>,
    /// Complete runs added.
    pub complete: usize,
    /// Of them, runs without test phases (programs logging none).
    pub untested: usize,
}

/// What one configuration's runs of a batch reduce to.
struct OfConfig {
    per_episode: Vec<(Metric, Vec<Aggregate>)>,
    finals: Vec<(String, f64)>,
    x_means: XMeans,
}

impl Reduced {
    /// Adds a batch (its configurations in parallel). `last_tests` is the K of
    /// the final return.
    pub fn add(&mut self, batch: &Batch<'_>, x_axis: XAxis, last_tests: usize) {
        use rayon::prelude::*;
        let configs = configs_of(batch);
        let reduced: Vec<OfConfig> = configs.par_iter().map(|runs| of_config(runs, x_axis, last_tests)).collect();
        for (runs, r) in configs.iter().zip(reduced) {
            for (metric, rows) in r.per_episode {
                self.per_episode.entry(metric).or_default().extend(rows);
            }
            self.finals.extend(r.finals);
            self.x_means.insert(runs[0].0.config_key.clone(), r.x_means);
        }
        self.complete += batch.len();
        self.untested += batch.iter().filter(|(_, c)| c.tests.is_empty()).count();
    }

    /// Orders the aggregates by configuration key, as one pass over every run gives them.
    pub fn finish(mut self) -> Self {
        for rows in self.per_episode.values_mut() {
            // Stable: each configuration's rows are already by episode.
            rows.sort_by(|a, b| a.config_key.cmp(&b.config_key));
        }
        for metric in METRICS {
            self.per_episode.entry(metric).or_default();
        }
        self
    }
}

/// A batch's configurations: the runs of each, in plan order.
pub fn configs_of<'b, 'a>(batch: &'b Batch<'a>) -> Vec<&'b Batch<'a>> {
    let mut configs = Vec::new();
    let mut start = 0;
    for i in 1..=batch.len() {
        if i == batch.len() || batch[i].0.config_key != batch[start].0.config_key {
            configs.push(&batch[start..i]);
            start = i;
        }
    }
    configs
}

/// One configuration's runs (in plan order), reduced.
fn of_config(runs: &Batch<'_>, x_axis: XAxis, last_tests: usize) -> OfConfig {
    let key = runs[0].0.config_key.as_str();
    let per_episode = METRICS
        .iter()
        .map(|&metric| {
            let rows = match x_axis {
                XAxis::Episode => aggregate::per_episode_of(runs.iter().map(|(_, c)| (key, episode_rows(c, metric)))),
                XAxis::Steps { spacing } => {
                    let aligned: Vec<_> =
                        runs.iter().map(|(_, c)| step_grid::align(&step_curve(c, metric), spacing)).collect();
                    step_grid::aggregate(key, &aligned)
                }
            };
            (metric, rows)
        })
        .collect();
    let finals =
        runs.iter().filter_map(|(run, c)| final_return(c, x_axis, last_tests).map(|f| (run.id.clone(), f))).collect();
    OfConfig { per_episode, finals, x_means: x_means(runs) }
}

/// A run's final return: the mean of its last K test phases; for a run
/// without test phases, of its last K training returns (on the step grid when x is steps).
fn final_return(c: &RunCurves, x_axis: XAxis, last_tests: usize) -> Option<f64> {
    if !c.tests.is_empty() || c.ret.is_empty() {
        return aggregate::final_return(c.tests.iter().map(|&(e, v)| (e, Some(v))).collect(), last_tests);
    }
    let values: Vec<f64> = match x_axis {
        XAxis::Episode => c.ret.clone(),
        XAxis::Steps { spacing } => {
            let curve: Vec<(i64, f64)> = c.env_steps.iter().copied().zip(c.ret.iter().copied()).collect();
            step_grid::align(&curve, spacing).into_iter().map(|(_, v)| v).collect()
        }
    };
    let last = &values[values.len().saturating_sub(last_tests)..];
    (!last.is_empty()).then(|| robust::mean(last))
}

/// One metric of a run by episode.
fn episode_rows(c: &RunCurves, metric: Metric) -> aggregate::Rows {
    match metric {
        Metric::Return => c.episode.iter().zip(&c.ret).map(|(&e, &v)| (e, Some(v))).collect(),
        Metric::RunningMean => c.episode.iter().zip(&c.running_mean).map(|(&e, &v)| (e, Some(v))).collect(),
        Metric::Test => c.tests.iter().map(|&(e, v)| (e, Some(v))).collect(),
    }
}

/// One metric of a run against environment steps (a test phase at the steps
/// done by the end of the episode after which it ran).
fn step_curve(c: &RunCurves, metric: Metric) -> Vec<(i64, f64)> {
    match metric {
        Metric::Return => c.env_steps.iter().copied().zip(c.ret.iter().copied()).collect(),
        Metric::RunningMean => c.env_steps.iter().copied().zip(c.running_mean.iter().copied()).collect(),
        Metric::Test => c
            .tests
            .iter()
            .map(|&(episode, mean)| {
                let at = usize::try_from(episode - 1).ok().and_then(|i| c.env_steps.get(i)).copied();
                (at.unwrap_or(0), mean)
            })
            .collect(),
    }
}

/// A configuration's mean steps and seconds per episode (runs summed in plan order).
fn x_means(runs: &Batch<'_>) -> XMeans {
    let mut steps: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    let mut time: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    for (_, c) in runs {
        for (i, (&e, &x)) in c.episode.iter().zip(&c.env_steps).enumerate() {
            let s = steps.entry(e).or_default();
            s.0 += x as f64;
            s.1 += 1;
            if let Some(t) = c.elapsed.as_ref().and_then(|t| t.get(i)) {
                let t0 = time.entry(e).or_default();
                t0.0 += t;
                t0.1 += 1;
            }
        }
    }
    let timed = runs.iter().all(|(_, c)| c.elapsed.is_some());
    let tested: std::collections::BTreeSet<i64> = runs.iter().flat_map(|(_, c)| c.tests.iter().map(|t| t.0)).collect();
    XMeans {
        // Every run that has a time has one for each of its episodes, so when
        // all are timed the two maps share their episodes.
        time: timed.then(|| time.values().map(|(sum, n)| sum / *n as f64).collect()),
        steps: steps.into_iter().map(|(e, (sum, n))| (e, sum / n as f64)).collect(),
        tested: tested.into_iter().collect(),
    }
}
