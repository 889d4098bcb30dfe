//! rliable's views of a sweep: the IQM of the test return at every test phase
//! (sample-efficiency curves) and the median / IQM / mean / optimality gap of
//! final returns, each with a 95% stratified-bootstrap interval, where the
//! strata are environments (Agarwal et al. 2021, "Deep RL at the edge of the
//! statistical precipice"; `rliable.library.get_interval_estimates`).

use super::robust::{self, Estimate};
use super::{StoredRun, BOOTSTRAP_REPS};
use crate::error::Error;
use crate::rng::Rng;
use crate::spec::sweep::{ReportSpec, ScoreRange};
use std::collections::BTreeMap;
use std::path::Path;

/// The per-episode values of one complete run, as the report's interactive figures and curves use them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunCurves {
    /// Training episodes, from 1.
    pub episode: Vec<i64>,
    /// Environment steps done by the end of each episode (cumulative).
    pub env_steps: Vec<i64>,
    /// Return of each training episode.
    pub ret: Vec<f64>,
    /// Running mean of the last 100 episodes.
    pub running_mean: Vec<f64>,
    /// Test phases: (episode after which it ran, mean return).
    pub tests: Vec<(i64, f64)>,
    /// Seconds from the run's start to the end of each episode, when every
    /// episode has one in times.csv (not for a run continued from a search's
    /// shorter rung, nor a folder without the file).
    pub elapsed: Option<Vec<f64>>,
}

/// A run's curves from the contents of its (already validated) episodes.csv
/// and tests.csv, and of its times.csv when there is one (`paths` for errors).
pub fn curves_of(
    episodes_path: &Path,
    episodes: &str,
    tests_path: &Path,
    tests: &str,
    times: Option<&str>,
) -> Result<RunCurves, Error> {
    let rows_of_episodes = rows(episodes_path, episodes, &["episode", "steps", "return", "running_mean_100"])?;
    // Sized exactly: a report holds every run's curves at once.
    let n = rows_of_episodes.len();
    let mut curves = RunCurves {
        episode: Vec::with_capacity(n),
        env_steps: Vec::with_capacity(n),
        ret: Vec::with_capacity(n),
        running_mean: Vec::with_capacity(n),
        ..RunCurves::default()
    };
    let mut total = 0;
    for row in rows_of_episodes {
        total += row[1] as i64;
        curves.episode.push(row[0] as i64);
        curves.env_steps.push(total);
        curves.ret.push(row[2]);
        curves.running_mean.push(row[3]);
    }
    curves.tests = rows(tests_path, tests, &["episode", "mean"])?.into_iter().map(|r| (r[0] as i64, r[1])).collect();
    // Wall-clock times are a view, not data: a missing or odd times.csv only takes that view away.
    let times_path = episodes_path.with_file_name(crate::store::TIMES_CSV);
    if let Some(Ok(times)) = times.map(|text| rows(&times_path, text, &["episode", "elapsed_s"])) {
        let by_episode: BTreeMap<i64, f64> = times.into_iter().map(|r| (r[0] as i64, r[1])).collect();
        curves.elapsed = curves.episode.iter().map(|e| by_episode.get(e).copied()).collect();
        if let Some(elapsed) = &mut curves.elapsed {
            elapsed.shrink_to_fit();
        }
    }
    Ok(curves)
}

/// The named columns of a CSV's contents `text`, as numbers, row by row.
fn rows(path: &Path, text: &str, columns: &[&str]) -> Result<Vec<Vec<f64>>, Error> {
    let bad = |message: String| Error::BadData { path: path.to_owned(), message };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let at: Vec<usize> = columns
        .iter()
        .map(|c| header.iter().position(|h| h == c).ok_or_else(|| bad(format!("no column `{c}`"))))
        .collect::<Result<_, _>>()?;
    lines
        .enumerate()
        .map(|(i, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            at.iter()
                .map(|&j| {
                    cells
                        .get(j)
                        .and_then(|c| c.parse().ok())
                        .ok_or_else(|| bad(format!("line {}: not a number", i + 2)))
                })
                .collect()
        })
        .collect()
}

/// The IQM of one configuration's test return at one test phase.
#[derive(Debug, Clone, PartialEq)]
pub struct IqmPoint {
    /// Configuration key.
    pub config_key: String,
    /// The training episode after which the phase ran.
    pub episode: i64,
    /// Runs with a test phase there.
    pub n: usize,
    /// IQM across runs with its 95% bootstrap interval.
    pub iqm: Estimate,
}

/// IQM with a 95% bootstrap interval, across runs, at every test phase that
/// any run has: `runs` holds each run's (episode, test mean) in order.
pub fn iqm_curve(runs: &[&[(i64, f64)]], rng: &mut Rng) -> Vec<(i64, usize, Estimate)> {
    let mut by_episode: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    for run in runs {
        for &(episode, value) in *run {
            by_episode.entry(episode).or_default().push(value);
        }
    }
    by_episode
        .into_iter()
        .map(|(episode, values)| {
            let n = values.len();
            (episode, n, robust::bootstrap_iqm(&values, BOOTSTRAP_REPS, rng))
        })
        .collect()
}

/// Median, IQM, mean and optimality gap of final returns over one group of
/// configurations (one, or one per environment when scores are normalised).
#[derive(Debug, Clone, PartialEq)]
pub struct FinalAggregate {
    /// The group: the configuration label, without `env=…` when environments are pooled.
    pub label: String,
    /// Its environments, in plan order.
    pub envs: Vec<String>,
    /// Runs with a final return.
    pub n: usize,
    /// Whether scores are normalised by `report.normalize` (else raw returns).
    pub normalized: bool,
    /// rliable's median (of per-environment means).
    pub median: Estimate,
    /// IQM of all runs pooled.
    pub iqm: Estimate,
    /// Mean of per-environment means.
    pub mean: Estimate,
    /// 1 − mean(min(score, 1)); only for normalised scores.
    pub optimality_gap: Option<Estimate>,
}

/// The four aggregates of `strata` (one list of scores per environment).
pub fn aggregates(strata: &[Vec<f64>], normalized: bool, rng: &mut Rng) -> [Option<Estimate>; 4] {
    let boot = |f: fn(&[Vec<f64>]) -> f64, rng: &mut Rng| robust::stratified_bootstrap(strata, f, BOOTSTRAP_REPS, rng);
    [
        Some(boot(robust::aggregate_median, rng)),
        Some(boot(robust::aggregate_iqm, rng)),
        Some(boot(robust::aggregate_mean, rng)),
        normalized.then(|| boot(robust::aggregate_optimality_gap, rng)),
    ]
}

/// The final-return aggregates: with `report.normalize` naming every
/// environment of a configuration, configurations that differ only in `env`
/// pool into one group on normalised scores; otherwise each configuration is
/// its own group on raw returns.
pub fn final_aggregates(runs: &[StoredRun], report: &ReportSpec, rng: &mut Rng) -> Vec<FinalAggregate> {
    // Groups in plan order: label → env → scores.
    let mut groups: Vec<(String, bool, Vec<(String, Vec<f64>)>)> = Vec::new();
    for run in runs {
        let env = run.planned.spec.env_name();
        let range: Option<&ScoreRange> = report.normalize.get(&env);
        let label = if range.is_some() { without_env(&run.planned.config) } else { run.planned.config.clone() };
        let at = match groups.iter().position(|(l, n, _)| *l == label && *n == range.is_some()) {
            Some(at) => at,
            None => {
                groups.push((label, range.is_some(), Vec::new()));
                groups.len() - 1
            }
        };
        let strata = &mut groups[at].2;
        if !strata.iter().any(|(e, _)| *e == env) {
            strata.push((env.clone(), Vec::new()));
        }
        if let Some(score) = run.final_return {
            let score = range.map_or(score, |r| (score - r.min) / (r.max - r.min));
            strata.iter_mut().find(|(e, _)| *e == env).expect("pushed above").1.push(score);
        }
    }
    groups
        .into_iter()
        .filter_map(|(label, normalized, strata)| {
            let envs = strata.iter().map(|(e, _)| e.clone()).collect();
            let strata: Vec<Vec<f64>> = strata.into_iter().map(|(_, s)| s).filter(|s| !s.is_empty()).collect();
            if strata.is_empty() {
                return None;
            }
            let n = strata.iter().map(Vec::len).sum();
            let [median, iqm, mean, optimality_gap] = aggregates(&strata, normalized, rng);
            Some(FinalAggregate {
                label,
                envs,
                n,
                normalized,
                median: median.expect("always computed"),
                iqm: iqm.expect("always computed"),
                mean: mean.expect("always computed"),
                optimality_gap,
            })
        })
        .collect()
}

/// A configuration label without its `env=…` part (`env=Pendulum-v0 algorithm=sac` → `algorithm=sac`).
fn without_env(config: &str) -> String {
    let rest: Vec<&str> = config.split(' ').filter(|part| !part.starts_with("env=")).collect();
    if rest.is_empty() {
        "all environments".into()
    } else {
        rest.join(" ")
    }
}
