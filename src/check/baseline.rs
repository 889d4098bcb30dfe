//! The committed baseline of the regression check: a sweep's final returns
//! per configuration, with what the check needs to judge a new sweep — σ and
//! its confidence interval, the learning span, and the smallest drop the
//! check can detect from it.
//!
//! A baseline is only as good as its power: `write` refuses one whose minimum
//! detectable drop exceeds [`MAX_SHARE_OF_SPAN`] of a configuration's learning
//! span (mean first test phase → mean final return), unless forced.

use super::Options;
use crate::stats::{self, robust, Metric, Summary, BOOTSTRAP_REPS, BOOTSTRAP_SEED};
use crate::store;
use crate::{provenance, rng, Error};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Version of the baseline file format written now (1 is still read: it
/// lacks the power fields and the failed runs' scores).
pub const BASELINE_FORMAT: u32 = 2;
/// The power at which the minimum detectable drop is stated.
pub const POWER: f64 = 0.9;
/// The largest minimum detectable drop a baseline may have, as a share of its
/// configuration's learning span.
pub const MAX_SHARE_OF_SPAN: f64 = 0.15;

/// A committed record of a sweep's final returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// [`BASELINE_FORMAT`] (or 1).
    pub format: u32,
    /// The sweep's name.
    pub sweep: String,
    /// Final return of a run = mean of its last `last_tests` test phases.
    pub last_tests: usize,
    /// rlsweep's version when the baseline was written.
    pub rlsweep: String,
    /// libtorch's version, for a baseline of runs whose products were its BLAS's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub libtorch: Option<String>,
    /// [`provenance::NUMERICS_VERSION`] of the binary that wrote the baseline
    /// (0, absent: the CPU's BLAS).
    #[serde(default)]
    pub numerics: u32,
    /// The rule the minimum detectable drops were computed under (format 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power: Option<PowerRule>,
    /// Per configuration label.
    pub configs: BTreeMap<String, BaselineConfig>,
}

/// How a baseline's minimum detectable drops were computed and judged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerRule {
    /// Level of the check's one-sided Welch's test.
    pub alpha: f64,
    /// Probability of detecting a drop of the minimum detectable size.
    pub power: f64,
    /// Margin as a fraction of |baseline mean|.
    pub margin_rel: f64,
    /// Margin in baseline σ.
    pub margin_sigma: f64,
    /// The largest minimum detectable drop allowed, as a share of the learning span.
    pub max_share_of_span: f64,
}

/// One configuration of a baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineConfig {
    /// The configuration key (hash of the resolved spec without the seed).
    pub config_key: String,
    /// Completed runs.
    pub n: usize,
    /// Failed runs.
    pub failed: usize,
    /// Mean final return of the completed runs.
    pub mean: f64,
    /// Sample standard deviation (ddof = 1) of the completed runs' final returns; null for one run.
    pub std: Option<f64>,
    /// Interquartile mean of the completed runs' final returns.
    pub iqm: f64,
    /// Every completed run, in seed order.
    pub runs: Vec<BaselineRun>,
    /// Every failed run with its score ([`stats::FAILED_RUN_SCORE`]) as `final_return`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failed_runs: Vec<BaselineRun>,
    /// 95% bootstrap interval of `std` (format 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std_ci95: Option<[f64; 2]>,
    /// Mean of the completed runs' first test phase: where learning starts
    /// (format 2). Runs without test phases: their first training return.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_test: Option<f64>,
    /// `mean` − `first_test`: how far the configuration learns (format 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learning_span: Option<f64>,
    /// The drop of the mean the check detects with probability [`POWER`]
    /// against a new sweep of as many runs (format 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_detectable_drop: Option<f64>,
}

/// One run of a baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineRun {
    /// Run id.
    pub run_id: String,
    /// Seed.
    pub seed: u64,
    /// Final return (JSON keeps every bit of an f64); a failed run's score.
    pub final_return: f64,
}

impl BaselineConfig {
    /// The values the check's test compares with: every completed run's final
    /// return and every failed run's score.
    pub fn scores(&self) -> Vec<f64> {
        self.runs.iter().chain(&self.failed_runs).map(|r| r.final_return).collect()
    }

    /// The score the baseline gave its failed runs, if any failed.
    pub fn failed_score(&self) -> Option<f64> {
        self.failed_runs.first().map(|r| r.final_return)
    }

    /// σ of [`BaselineConfig::scores`], the spread the check's test sees.
    pub fn scores_std(&self) -> Option<f64> {
        let scores = self.scores();
        (scores.len() >= 2).then(|| robust::std_dev(&scores))
    }

    /// The margin a change must exceed to count.
    pub fn margin(&self, options: &Options) -> f64 {
        (options.margin_rel * self.mean.abs()).max(options.margin_sigma * self.std.unwrap_or(0.0))
    }

    /// The minimum detectable drop against a new sweep of `n_new` scored runs.
    pub fn detectable_drop(&self, n_new: usize, options: &Options) -> Option<f64> {
        let sigma = self.scores_std()?;
        robust::min_detectable_drop(sigma, self.scores().len(), n_new, options.alpha, POWER, self.margin(options))
    }
}

/// Reads and checks a baseline file. Syntax and schema errors carry line and
/// column; inconsistent contents name the configuration.
pub fn read(path: &Path) -> Result<Baseline, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    let baseline: Baseline = serde_json::from_str(&text).map_err(|e| Error::Parse {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message: format!("not a valid rlsweep baseline: {e}"),
    })?;
    let bad = |message: String| Error::BadData { path: path.to_owned(), message };
    if !(1..=BASELINE_FORMAT).contains(&baseline.format) {
        return Err(bad(format!(
            "baseline format {} is not supported (this rlsweep reads formats 1 to {BASELINE_FORMAT})",
            baseline.format
        )));
    }
    for (label, c) in &baseline.configs {
        if c.runs.len() != c.n || c.n == 0 {
            return Err(bad(format!("configuration `{label}`: n is {} but {} runs are listed", c.n, c.runs.len())));
        }
        if !c.failed_runs.is_empty() && c.failed_runs.len() != c.failed {
            return Err(bad(format!(
                "configuration `{label}`: failed is {} but {} failed runs are listed",
                c.failed,
                c.failed_runs.len()
            )));
        }
        let finals: Vec<f64> = c.runs.iter().map(|r| r.final_return).collect();
        let mean = robust::mean(&finals);
        if (mean - c.mean).abs() > 1e-9 * mean.abs().max(1.0) {
            return Err(bad(format!("configuration `{label}`: mean {} is not the mean of its runs ({mean})", c.mean)));
        }
    }
    Ok(baseline)
}

/// The baseline of a finished sweep folder: every configuration with at least
/// one completed run. Corrupt runs are left out (and reported by the caller).
pub fn of_summary(summary: &Summary, options: &Options) -> Baseline {
    let tests = summary.per_episode.get(&Metric::Test).map(Vec::as_slice).unwrap_or_default();
    let returns = summary.per_episode.get(&Metric::Return).map(Vec::as_slice).unwrap_or_default();
    let configs = summary
        .configs
        .iter()
        .filter(|c| c.n > 0)
        .map(|c| {
            let of_config = summary.runs.iter().filter(|r| r.planned.config_key == c.config_key);
            let (mut runs, mut failed_runs) = (Vec::new(), Vec::new());
            for r in of_config {
                let completed = r.final_return.is_some();
                if let Some(score) = r.score {
                    let run = BaselineRun { run_id: r.planned.id.clone(), seed: r.planned.seed, final_return: score };
                    if completed {
                        runs.push(run)
                    } else {
                        failed_runs.push(run)
                    }
                }
            }
            // Per-episode aggregates are sorted by episode: the first is the first test phase.
            // Runs without test phases (programs logging none) start at their first training return.
            let first = |rows: &[crate::stats::aggregate::Aggregate]| {
                rows.iter().find(|a| a.config_key == c.config_key).map(|a| a.mean)
            };
            let first_test = first(tests).or_else(|| first(returns));
            let std_ci95 = (c.n >= 2).then(|| {
                let e = robust::bootstrap(&c.finals, robust::std_dev, BOOTSTRAP_REPS, &mut rng::seeded(BOOTSTRAP_SEED));
                [e.low, e.high]
            });
            let mut config = BaselineConfig {
                config_key: c.config_key.clone(),
                n: c.n,
                failed: c.failed,
                mean: c.mean,
                std: (c.n >= 2).then_some(c.std),
                iqm: robust::iqm(&c.finals),
                runs,
                failed_runs,
                std_ci95,
                first_test,
                learning_span: first_test.map(|f| c.mean - f),
                min_detectable_drop: None,
            };
            config.min_detectable_drop = config.detectable_drop(config.scores().len(), options);
            (c.config.clone(), config)
        })
        .collect();
    Baseline {
        format: BASELINE_FORMAT,
        sweep: summary.sweep.name.clone(),
        last_tests: summary.sweep.report.last_tests,
        rlsweep: provenance::RLSWEEP_VERSION.to_owned(),
        libtorch: None,
        numerics: provenance::NUMERICS_VERSION,
        power: Some(PowerRule {
            alpha: options.alpha,
            power: POWER,
            margin_rel: options.margin_rel,
            margin_sigma: options.margin_sigma,
            max_share_of_span: MAX_SHARE_OF_SPAN,
        }),
        configs,
    }
}

/// Why a configuration's baseline is too weak to gate on, or `None`: its
/// minimum detectable drop exceeds [`MAX_SHARE_OF_SPAN`] of its learning
/// span, or it cannot be computed (one run, no test phase, no learning).
pub fn weakness(label: &str, c: &BaselineConfig, options: &Options) -> Option<String> {
    let n = c.scores().len();
    let (Some(drop), Some(span)) = (c.min_detectable_drop, c.learning_span) else {
        return Some(format!(
            "`{label}`: no minimum detectable drop or learning span ({n} run(s), first test phase {})",
            c.first_test.map_or("none".to_owned(), |f| format!("{f:.1}"))
        ));
    };
    if span <= 0.0 {
        return Some(format!(
            "`{label}`: learning span {span:.1} (first test phase {:.1} → final {:.1}): the configuration does not learn, so no drop of learning can be seen",
            c.first_test.unwrap_or(f64::NAN),
            c.mean
        ));
    }
    let allowed = MAX_SHARE_OF_SPAN * span;
    if drop <= allowed {
        return None;
    }
    let sigma = c.scores_std().unwrap_or(f64::NAN);
    let needed = (2..=10_000).find(|&k| {
        robust::min_detectable_drop(sigma, k, k, options.alpha, POWER, c.margin(options)).is_some_and(|d| d <= allowed)
    });
    let advice = match needed {
        Some(k) => format!("about {k} seeds on each side would detect it at this σ"),
        None => "no number of seeds reaches it at this margin: lower the margin or the spread".to_owned(),
    };
    Some(format!(
        "`{label}`: minimum detectable drop {drop:.1} > {:.0}% of its learning span {span:.1} ({allowed:.1}); σ {sigma:.1} over {n} runs; {advice}",
        100.0 * MAX_SHARE_OF_SPAN
    ))
}

/// Writes the baseline of sweep folder `dir` to `path` (atomically). A
/// baseline too weak to gate on ([`weakness`]) is refused unless `force`.
pub fn write(dir: &Path, path: &Path, options: &Options, force: bool) -> Result<Baseline, Error> {
    let summary = stats::summarize(dir)?;
    let baseline = of_summary(&summary, options);
    let weak: Vec<String> = baseline.configs.iter().filter_map(|(label, c)| weakness(label, c, options)).collect();
    if !weak.is_empty() {
        if !force {
            return Err(Error::WeakBaseline { path: path.to_owned(), problems: weak });
        }
        for w in &weak {
            eprintln!("rlsweep: warning: written anyway (--force): {w}");
        }
    }
    let mut json = serde_json::to_string_pretty(&baseline).expect("a baseline serialises");
    json.push('\n');
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| Error::Io { path: parent.to_owned(), source })?;
    }
    store::write_atomic(path, json.as_bytes())?;
    let not_complete = summary.runs.iter().filter(|r| !r.is_done());
    let unscored = not_complete.filter(|r| r.score.is_none()).count();
    if unscored > 0 {
        eprintln!("rlsweep: warning: {unscored} planned run(s) are not finished (or have no score) and are not in the baseline");
    }
    Ok(baseline)
}
