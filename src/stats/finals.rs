//! Each configuration's final-return statistics (mean, σ, IQM with its
//! bootstrap interval, median, range; over every finished run too when some
//! failed), and the comparisons of configurations (probability of
//! improvement, Welch's test).

use super::robust::{self, Estimate};
use super::{compared_pairs, StoredRun, BOOTSTRAP_REPS, BOOTSTRAP_SEED, BOOTSTRAP_SEED_ALL_RUNS};
use crate::rng;
use std::collections::BTreeMap;

/// Final-return statistics of one configuration.
#[derive(Debug, Clone)]
pub struct ConfigStats {
    /// Configuration key.
    pub config_key: String,
    /// Label (its grid values).
    pub config: String,
    /// Completed runs.
    pub n: usize,
    /// Failed runs.
    pub failed: usize,
    /// Mean of the final returns.
    pub mean: f64,
    /// Sample standard deviation (ddof = 1).
    pub std: f64,
    /// Interquartile mean with its 95% bootstrap interval.
    pub iqm: Estimate,
    /// Median.
    pub median: f64,
    /// Smallest final return.
    pub min: f64,
    /// Largest final return.
    pub max: f64,
    /// The final returns, in seed order.
    pub finals: Vec<f64>,
    /// The same statistics over every finished run, failed ones scored by
    /// [`FAILED_RUN_SCORE`](super::FAILED_RUN_SCORE); `None` when no run failed (they would be the same).
    pub all_runs: Option<AllRuns>,
}

/// Final-return statistics over every finished run of a configuration, its
/// failed runs scored by [`FAILED_RUN_SCORE`](super::FAILED_RUN_SCORE).
#[derive(Debug, Clone)]
pub struct AllRuns {
    /// The score each failed run was given.
    pub failed_score: f64,
    /// Every finished run's score (completed: final return), in seed order.
    pub scores: Vec<f64>,
    /// Mean of the scores.
    pub mean: f64,
    /// Sample standard deviation (ddof = 1) of the scores.
    pub std: f64,
    /// Interquartile mean with its 95% bootstrap interval.
    pub iqm: Estimate,
    /// Median.
    pub median: f64,
}

/// A comparison of two configurations' final returns.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Index of X in [`Summary::configs`].
    pub x: usize,
    /// Index of Y.
    pub y: usize,
    /// P(X > Y) with its 95% bootstrap interval.
    pub p_improvement: Estimate,
    /// Welch's t-test of X against Y, when both have two runs or more.
    pub welch: Option<robust::Welch>,
    /// P(X > Y) and Welch's test over all finished runs (failed ones scored),
    /// when X or Y has failed runs.
    pub all_runs: Option<(Estimate, Option<robust::Welch>)>,
}

impl ConfigStats {
    /// Every finished run's score: the final returns, plus the failed runs as
    /// [`FAILED_RUN_SCORE`](super::FAILED_RUN_SCORE) says.
    pub fn scores(&self) -> &[f64] {
        self.all_runs.as_ref().map_or(&self.finals, |a| &a.scores)
    }
}

/// The statistics of each configuration of `order` ((key, label) in plan
/// order), from its runs in `of_configs`, and the comparisons of the
/// [`compared_pairs`], their bootstraps drawn in that order.
pub(super) fn config_stats(
    order: &[(String, String)],
    of_configs: &BTreeMap<&str, Vec<&StoredRun>>,
) -> (Vec<ConfigStats>, Vec<Comparison>) {
    let mut boot = rng::seeded(BOOTSTRAP_SEED);
    let mut boot_all = rng::seeded(BOOTSTRAP_SEED_ALL_RUNS);
    let configs: Vec<ConfigStats> = order
        .iter()
        .map(|(key, label)| {
            let of_config = &of_configs[key.as_str()];
            let finals: Vec<f64> = of_config.iter().filter_map(|r| r.final_return).collect();
            let failed = of_config.iter().filter(|r| r.is_failed()).count();
            let nan = Estimate { value: f64::NAN, low: f64::NAN, high: f64::NAN };
            let any = !finals.is_empty();
            let scores: Vec<f64> = of_config.iter().filter_map(|r| r.score).collect();
            // Not-yet-run runs have no score either: only a failed run's score counts here.
            let failed_score = of_config.iter().filter(|r| r.final_return.is_none()).find_map(|r| r.score);
            let all_runs = failed_score.map(|failed_score| AllRuns {
                failed_score,
                mean: robust::mean(&scores),
                std: if scores.len() >= 2 { robust::std_dev(&scores) } else { f64::NAN },
                iqm: robust::bootstrap_iqm(&scores, BOOTSTRAP_REPS, &mut boot_all),
                median: robust::median(&scores),
                scores,
            });
            ConfigStats {
                config_key: key.clone(),
                config: label.clone(),
                n: finals.len(),
                failed,
                mean: if any { robust::mean(&finals) } else { f64::NAN },
                std: if finals.len() >= 2 { robust::std_dev(&finals) } else { f64::NAN },
                iqm: if any { robust::bootstrap_iqm(&finals, BOOTSTRAP_REPS, &mut boot) } else { nan },
                median: if any { robust::median(&finals) } else { f64::NAN },
                min: finals.iter().copied().fold(f64::INFINITY, f64::min),
                max: finals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                finals,
                all_runs,
            }
        })
        .collect();
    let mut comparisons = Vec::new();
    for (x, y) in compared_pairs(&configs) {
        {
            let (fx, fy) = (&configs[x].finals, &configs[y].finals);
            if !fx.is_empty() && !fy.is_empty() {
                let all_runs = (configs[x].all_runs.is_some() || configs[y].all_runs.is_some()).then(|| {
                    let (ax, ay) = (configs[x].scores(), configs[y].scores());
                    (robust::bootstrap_improvement(ax, ay, BOOTSTRAP_REPS, &mut boot_all), robust::welch(ax, ay))
                });
                comparisons.push(Comparison {
                    x,
                    y,
                    p_improvement: robust::bootstrap_improvement(fx, fy, BOOTSTRAP_REPS, &mut boot),
                    welch: robust::welch(fx, fy),
                    all_runs,
                });
            }
        }
    }
    (configs, comparisons)
}
