//! `rlsweep check`: the regression check of a sweep's final returns against a
//! committed baseline, and `--write-baseline` to make one.
//!
//! Configurations are matched by their label (the grid values, e.g.
//! `algorithm=sac replay=uniform`), not by their hash key: the key changes
//! with every resolved-spec or format change, and exactly then the check must
//! still compare. Per configuration the verdict is
//! - *identical*: the same run ids with bit-equal final returns (the code did
//!   not change behaviour);
//! - otherwise a one-sided Welch's t-test of the new final returns against the
//!   baseline's: *regressed* when the new mean is lower at level α **and** the
//!   drop exceeds the margin max(margin_rel · |baseline mean|, margin_sigma ·
//!   baseline σ); *improved* symmetrically; else *consistent*. More failed runs
//!   than the baseline had is *regressed*; fewer than two runs on a side is
//!   *inconclusive*.

use crate::stats::{self, robust, Summary};
use crate::store::{self, Status};
use crate::{provenance, Error};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Version of the baseline file format.
pub const BASELINE_FORMAT: u32 = 1;
/// The check's result file, written into the sweep folder.
pub const CHECK_JSON: &str = "check.json";

/// A committed record of a sweep's final returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// [`BASELINE_FORMAT`].
    pub format: u32,
    /// The sweep's name.
    pub sweep: String,
    /// Final return of a run = mean of its last `last_tests` test phases.
    pub last_tests: usize,
    /// rlsweep's version when the baseline was written.
    pub rlsweep: String,
    /// libtorch's version when the baseline was written.
    pub libtorch: String,
    /// Per configuration label.
    pub configs: BTreeMap<String, BaselineConfig>,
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
    /// Mean final return.
    pub mean: f64,
    /// Sample standard deviation (ddof = 1) of the final returns; null for one run.
    pub std: Option<f64>,
    /// Interquartile mean of the final returns.
    pub iqm: f64,
    /// Every completed run, in seed order.
    pub runs: Vec<BaselineRun>,
}

/// One run of a baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineRun {
    /// Run id.
    pub run_id: String,
    /// Seed.
    pub seed: u64,
    /// Final return (JSON keeps every bit of an f64).
    pub final_return: f64,
}

/// The statistical test's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Level of the one-sided Welch's t-test.
    pub alpha: f64,
    /// Margin, as a fraction of |baseline mean|.
    pub margin_rel: f64,
    /// Margin, in baseline standard deviations.
    pub margin_sigma: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { alpha: 0.01, margin_rel: 0.05, margin_sigma: 0.25 }
    }
}

/// The outcome for one configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Same run ids, bit-equal final returns.
    Identical,
    /// No significant change beyond the margin.
    Consistent,
    /// Significantly better by more than the margin.
    Improved,
    /// Significantly worse by more than the margin, or more runs failed.
    Regressed,
    /// Fewer than two runs on a side: no test possible.
    Inconclusive,
    /// In the baseline, but no finished run in the sweep.
    OnlyInBaseline,
    /// In the sweep, but not in the baseline.
    OnlyInSweep,
}

impl Verdict {
    /// The word shown in the table.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Identical => "identical",
            Verdict::Consistent => "consistent",
            Verdict::Improved => "improved",
            Verdict::Regressed => "REGRESSED",
            Verdict::Inconclusive => "inconclusive",
            Verdict::OnlyInBaseline => "only in baseline",
            Verdict::OnlyInSweep => "only in sweep",
        }
    }
}

/// Final-return summary of one side of a comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Side {
    /// Completed runs.
    pub n: usize,
    /// Failed runs.
    pub failed: usize,
    /// Mean final return.
    pub mean: f64,
    /// Sample standard deviation (null for one run).
    pub std: Option<f64>,
}

/// One row of the check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Configuration label.
    pub config: String,
    /// The baseline's side.
    pub baseline: Option<Side>,
    /// The sweep's side.
    pub sweep: Option<Side>,
    /// New mean − baseline mean.
    pub delta: Option<f64>,
    /// The margin a change must exceed.
    pub margin: Option<f64>,
    /// One-sided p-value of Welch's test in the direction of Δ.
    pub p: Option<f64>,
    /// The verdict.
    pub verdict: Verdict,
    /// Why, when it is not the test's plain outcome.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The whole check, as written to check.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The baseline file.
    pub baseline: PathBuf,
    /// The baseline's rlsweep version.
    pub baseline_rlsweep: String,
    /// This rlsweep's version.
    pub rlsweep: String,
    /// α of the test.
    pub alpha: f64,
    /// Margin as a fraction of |baseline mean|.
    pub margin_rel: f64,
    /// Margin in baseline σ.
    pub margin_sigma: f64,
    /// One row per configuration (sweep order, then baseline-only ones).
    pub rows: Vec<Row>,
    /// Configurations that regressed.
    pub regressed: usize,
    /// Runs left out because their files do not match their run.json.
    pub corrupt: Vec<String>,
}

fn side_of(c: &BaselineConfig) -> Side {
    Side { n: c.n, failed: c.failed, mean: c.mean, std: c.std }
}

/// Compares one configuration's runs (`new`: (run id, final return) in seed
/// order; `failed` runs) with its baseline.
pub fn compare(config: &str, base: &BaselineConfig, new: &[(String, f64)], failed: usize, options: &Options) -> Row {
    let finals: Vec<f64> = new.iter().map(|(_, f)| *f).collect();
    let sweep_side = (!finals.is_empty() || failed > 0).then(|| Side {
        n: finals.len(),
        failed,
        mean: if finals.is_empty() { f64::NAN } else { robust::mean(&finals) },
        std: (finals.len() >= 2).then(|| robust::std_dev(&finals)),
    });
    let mut row = Row {
        config: config.to_owned(),
        baseline: Some(side_of(base)),
        sweep: sweep_side,
        delta: None,
        margin: None,
        p: None,
        verdict: Verdict::Consistent,
        note: None,
    };
    if finals.is_empty() && failed == 0 {
        row.verdict = Verdict::OnlyInBaseline;
        return row;
    }
    let base_finals: BTreeMap<&str, u64> =
        base.runs.iter().map(|r| (r.run_id.as_str(), r.final_return.to_bits())).collect();
    let new_finals: BTreeMap<&str, u64> = new.iter().map(|(id, f)| (id.as_str(), f.to_bits())).collect();
    if failed == base.failed && base_finals == new_finals {
        row.delta = Some(0.0);
        row.verdict = Verdict::Identical;
        return row;
    }
    let margin = (options.margin_rel * base.mean.abs()).max(options.margin_sigma * base.std.unwrap_or(0.0));
    row.margin = Some(margin);
    if failed > base.failed {
        row.verdict = Verdict::Regressed;
        row.note = Some(format!("{failed} run(s) failed, {} in the baseline", base.failed));
        return row;
    }
    let base_values: Vec<f64> = base.runs.iter().map(|r| r.final_return).collect();
    let delta = robust::mean(&finals) - base.mean;
    row.delta = Some(delta);
    let Some(welch) = robust::welch(&finals, &base_values) else {
        row.verdict = Verdict::Inconclusive;
        row.note = Some("Welch's test needs at least 2 runs on each side".into());
        return row;
    };
    let (p_lower, p_higher) = (welch.p_less, 1.0 - welch.p_less);
    row.p = Some(if delta < 0.0 { p_lower } else { p_higher });
    row.verdict = if p_lower < options.alpha && -delta > margin {
        Verdict::Regressed
    } else if p_higher < options.alpha && delta > margin {
        Verdict::Improved
    } else {
        Verdict::Consistent
    };
    row
}

/// Checks the sweep folder `dir` against the baseline at `baseline_path`: prints
/// the table, writes check.json into `dir`. Regressions are
/// [`Error::Regressed`], corrupt runs [`Error::Corrupt`] (both after writing).
pub fn check(dir: &Path, baseline_path: &Path, options: &Options) -> Result<Report, Error> {
    let baseline = read_baseline(baseline_path)?;
    let summary = stats::summarize(dir)?;
    let mut rows = Vec::new();
    for c in &summary.configs {
        let new: Vec<(String, f64)> = runs_of(&summary, &c.config_key);
        match baseline.configs.get(&c.config) {
            Some(base) => rows.push(compare(&c.config, base, &new, c.failed, options)),
            None if !new.is_empty() || c.failed > 0 => rows.push(Row {
                config: c.config.clone(),
                baseline: None,
                sweep: Some(Side { n: c.n, failed: c.failed, mean: c.mean, std: (c.n >= 2).then_some(c.std) }),
                delta: None,
                margin: None,
                p: None,
                verdict: Verdict::OnlyInSweep,
                note: None,
            }),
            None => {}
        }
    }
    for (label, base) in &baseline.configs {
        if !summary.configs.iter().any(|c| &c.config == label) {
            rows.push(compare(label, base, &[], 0, options));
        }
    }
    let regressed = rows.iter().filter(|r| r.verdict == Verdict::Regressed).count();
    let report = Report {
        baseline: baseline_path.to_owned(),
        baseline_rlsweep: baseline.rlsweep.clone(),
        rlsweep: provenance::RLSWEEP_VERSION.to_owned(),
        alpha: options.alpha,
        margin_rel: options.margin_rel,
        margin_sigma: options.margin_sigma,
        rows,
        regressed,
        corrupt: stats::corrupt_runs(&summary),
    };
    let mut json = serde_json::to_string_pretty(&report).expect("a check report serialises");
    json.push('\n');
    store::write_atomic(&dir.join(CHECK_JSON), json.as_bytes())?;
    Ok(report)
}

/// (run id, final return) of a configuration's completed runs, in plan (seed) order.
fn runs_of(summary: &Summary, config_key: &str) -> Vec<(String, f64)> {
    summary
        .runs
        .iter()
        .filter(|r| r.planned.config_key == config_key)
        .filter_map(|r| r.final_return.map(|f| (r.planned.id.clone(), f)))
        .collect()
}

/// The check as a text table.
pub fn table(report: &Report) -> String {
    let side = |s: &Option<Side>| match s {
        Some(s) if s.n > 0 => {
            let std = s.std.map_or(String::new(), |v| format!(" ± {v:.1}"));
            let failed = if s.failed > 0 { format!(", {} failed", s.failed) } else { String::new() };
            format!("{:.1}{std} (n {}{failed})", s.mean, s.n)
        }
        Some(s) => format!("— ({} failed)", s.failed),
        None => "—".to_owned(),
    };
    let cells: Vec<[String; 6]> = report
        .rows
        .iter()
        .map(|r| {
            let verdict = match &r.note {
                Some(note) => format!("{} ({note})", r.verdict.word()),
                None => r.verdict.word().to_owned(),
            };
            [
                r.config.clone(),
                side(&r.baseline),
                side(&r.sweep),
                r.delta.map_or("—".into(), |d| format!("{d:+.1}")),
                r.p.map_or("—".into(), |p| format!("{p:.2e}")),
                verdict,
            ]
        })
        .collect();
    let header = ["configuration", "baseline mean ± σ", "new mean ± σ", "Δ", "p", "verdict"];
    let widths: Vec<usize> = (0..6)
        .map(|i| cells.iter().map(|c| c[i].chars().count()).chain([header[i].chars().count()]).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    let line = |out: &mut String, row: &[&str]| {
        let padded: Vec<String> =
            row.iter().zip(&widths).map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count()))).collect();
        let _ = writeln!(out, "{}", padded.join("  ").trim_end());
    };
    line(&mut out, &header);
    for c in &cells {
        line(&mut out, &c.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let _ = writeln!(
        out,
        "{} configuration(s), {} regressed (one-sided Welch's t-test at α = {}, margin max({}·|baseline mean|, {}·baseline σ))",
        report.rows.len(),
        report.regressed,
        report.alpha,
        report.margin_rel,
        report.margin_sigma
    );
    out
}

/// Reads and checks a baseline file. Syntax and schema errors carry line and
/// column; inconsistent contents name the configuration.
pub fn read_baseline(path: &Path) -> Result<Baseline, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::ReadInput { path: path.to_owned(), source })?;
    let baseline: Baseline = serde_json::from_str(&text).map_err(|e| Error::Parse {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        message: format!("not a valid rlsweep baseline: {e}"),
    })?;
    let bad = |message: String| Error::BadData { path: path.to_owned(), message };
    if baseline.format != BASELINE_FORMAT {
        return Err(bad(format!(
            "baseline format {} is not supported (this rlsweep reads {BASELINE_FORMAT})",
            baseline.format
        )));
    }
    for (label, c) in &baseline.configs {
        if c.runs.len() != c.n || c.n == 0 {
            return Err(bad(format!("configuration `{label}`: n is {} but {} runs are listed", c.n, c.runs.len())));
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
pub fn baseline_of(summary: &Summary) -> Baseline {
    let configs = summary
        .configs
        .iter()
        .filter(|c| c.n > 0)
        .map(|c| {
            let runs = summary
                .runs
                .iter()
                .filter(|r| r.planned.config_key == c.config_key)
                .filter_map(|r| {
                    r.final_return.map(|f| BaselineRun {
                        run_id: r.planned.id.clone(),
                        seed: r.planned.seed,
                        final_return: f,
                    })
                })
                .collect();
            let config = BaselineConfig {
                config_key: c.config_key.clone(),
                n: c.n,
                failed: c.failed,
                mean: c.mean,
                std: (c.n >= 2).then_some(c.std),
                iqm: robust::iqm(&c.finals),
                runs,
            };
            (c.config.clone(), config)
        })
        .collect();
    Baseline {
        format: BASELINE_FORMAT,
        sweep: summary.sweep.name.clone(),
        last_tests: summary.sweep.report.last_tests,
        rlsweep: provenance::RLSWEEP_VERSION.to_owned(),
        libtorch: provenance::LIBTORCH_VERSION.to_owned(),
        configs,
    }
}

/// Writes the baseline of sweep folder `dir` to `path` (atomically).
pub fn write_baseline(dir: &Path, path: &Path) -> Result<Baseline, Error> {
    let summary = stats::summarize(dir)?;
    let baseline = baseline_of(&summary);
    let mut json = serde_json::to_string_pretty(&baseline).expect("a baseline serialises");
    json.push('\n');
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| Error::Io { path: parent.to_owned(), source })?;
    }
    store::write_atomic(path, json.as_bytes())?;
    let not_complete = summary.runs.iter().filter(|r| r.info.as_ref().is_none_or(|i| i.status != Status::Completed));
    let missing = not_complete.count();
    if missing > 0 {
        eprintln!("rlsweep: warning: {missing} planned run(s) are not complete and are not in the baseline");
    }
    Ok(baseline)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base(finals: &[f64]) -> BaselineConfig {
        BaselineConfig {
            config_key: "k".into(),
            n: finals.len(),
            failed: 0,
            mean: robust::mean(finals),
            std: (finals.len() >= 2).then(|| robust::std_dev(finals)),
            iqm: robust::iqm(finals),
            runs: finals
                .iter()
                .enumerate()
                .map(|(i, &f)| BaselineRun { run_id: format!("id{i}"), seed: i as u64, final_return: f })
                .collect(),
        }
    }

    fn new(ids: &str, finals: &[f64]) -> Vec<(String, f64)> {
        finals.iter().enumerate().map(|(i, &f)| (format!("{ids}{i}"), f)).collect()
    }

    #[test]
    fn same_ids_and_bits_are_identical_and_one_ulp_is_not() {
        let finals = [-150.0, -160.0, -155.0];
        let o = Options::default();
        assert_eq!(compare("c", &base(&finals), &new("id", &finals), 0, &o).verdict, Verdict::Identical);
        let nudged = [-150.0, f64::from_bits((-160.0f64).to_bits() + 1), -155.0];
        let row = compare("c", &base(&finals), &new("id", &nudged), 0, &o);
        assert_eq!(row.verdict, Verdict::Consistent);
        // Other ids with the same values: also decided by the test, not "identical".
        assert_eq!(compare("c", &base(&finals), &new("other", &finals), 0, &o).verdict, Verdict::Consistent);
    }

    #[test]
    fn verdicts_follow_welch_and_the_margin_computed_by_hand() {
        // Baseline −150, −160, −155: mean −155, σ 5. New −200, −210, −205: mean −205, σ 5.
        // Welch: se = sqrt(25/3 + 25/3) = 4.0825, t = −50 / 4.0825 = −12.25, dof = 4,
        // one-sided p = P(T₄ ≤ −12.25) ≈ 1.3e-4 < 0.01; margin max(0.05·155, 0.25·5) = 7.75 < 50.
        let b = base(&[-150.0, -160.0, -155.0]);
        let o = Options::default();
        let row = compare("c", &b, &new("x", &[-200.0, -210.0, -205.0]), 0, &o);
        assert_eq!(row.verdict, Verdict::Regressed);
        assert!((row.delta.unwrap() + 50.0).abs() < 1e-12);
        assert!((row.margin.unwrap() - 7.75).abs() < 1e-12);
        let p = row.p.unwrap();
        assert!(p > 1e-4 && p < 2e-4, "p = {p}");
        // The same drop the other way round is an improvement.
        let up = compare("c", &b, &new("x", &[-100.0, -110.0, -105.0]), 0, &o);
        assert_eq!(up.verdict, Verdict::Improved);
        // A tight baseline (σ 0.1, margin max(7.75, 0.025) = 7.75): a drop of 6 is
        // significant (t ≈ −73) but inside the margin; a drop of 10 is not.
        let tight = base(&[-155.1, -154.9, -155.0]);
        let small = compare("c", &tight, &new("x", &[-161.1, -160.9, -161.0]), 0, &o);
        assert!(small.p.unwrap() < 1e-3);
        assert_eq!(small.verdict, Verdict::Consistent);
        assert_eq!(compare("c", &tight, &new("x", &[-165.1, -164.9, -165.0]), 0, &o).verdict, Verdict::Regressed);
        // Beyond the margin but not significant: a wide spread.
        let noisy = compare("c", &b, &new("x", &[-100.0, -250.0, -170.0]), 0, &o);
        assert_eq!(noisy.verdict, Verdict::Consistent);
    }

    #[test]
    fn failures_and_small_samples() {
        let b = base(&[-150.0, -160.0, -155.0]);
        let o = Options::default();
        let failed = compare("c", &b, &new("x", &[-150.0, -160.0]), 1, &o);
        assert_eq!(failed.verdict, Verdict::Regressed);
        assert!(failed.note.unwrap().contains("1 run(s) failed"));
        assert_eq!(compare("c", &b, &new("x", &[-150.0]), 0, &o).verdict, Verdict::Inconclusive);
        assert_eq!(compare("c", &b, &[], 0, &o).verdict, Verdict::OnlyInBaseline);
    }
}
