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
//!
//! The test compares every finished run: a failed run enters with its score
//! ([`stats::FAILED_RUN_SCORE`]). Each row also states the smallest drop the
//! comparison can detect ([`BaselineConfig::detectable_drop`]) and the
//! baseline's learning span, so a *consistent* verdict says how much it rules out.

pub mod baseline;

pub use baseline::{Baseline, BaselineConfig, BaselineRun, BASELINE_FORMAT, POWER};

use crate::stats::{self, robust, Summary};
use crate::store;
use crate::{provenance, Error};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The check's result file, written into the sweep folder.
pub const CHECK_JSON: &str = "check.json";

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
    /// The score each failed run counts as ([`stats::FAILED_RUN_SCORE`]), if any failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed_score: Option<f64>,
    /// Mean over every scored run (completed: final return; failed: its score).
    pub mean: f64,
    /// Sample standard deviation of the same (null for one run).
    pub std: Option<f64>,
    /// 95% bootstrap interval of the baseline's σ (baseline side, format 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub std_ci95: Option<[f64; 2]>,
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
    /// The drop of the mean this comparison detects with probability [`POWER`].
    pub min_detectable_drop: Option<f64>,
    /// The baseline's learning span (first test phase → final return).
    pub learning_span: Option<f64>,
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
    /// Power at which the minimum detectable drops are stated.
    pub power: f64,
    /// How failed runs were scored.
    pub failed_runs: &'static str,
    /// One row per configuration (sweep order, then baseline-only ones).
    pub rows: Vec<Row>,
    /// Configurations that regressed.
    pub regressed: usize,
    /// Runs left out because their files do not match their run.json.
    pub corrupt: Vec<String>,
}

fn side_of(c: &BaselineConfig) -> Side {
    let scores = c.scores();
    Side {
        n: c.n,
        failed: c.failed,
        failed_score: c.failed_score(),
        mean: robust::mean(&scores),
        std: c.scores_std(),
        std_ci95: c.std_ci95,
    }
}

/// One configuration of a new sweep, as the check reads it.
#[derive(Debug, Clone, Copy)]
pub struct NewRuns<'a> {
    /// (run id, final return) of the completed runs, in seed order.
    pub completed: &'a [(String, f64)],
    /// Failed runs.
    pub failed: usize,
    /// The score of each failed run ([`stats::FAILED_RUN_SCORE`]), when it has one.
    pub failed_score: Option<f64>,
}

/// Compares one configuration's new runs with its baseline.
pub fn compare(config: &str, base: &BaselineConfig, new: NewRuns<'_>, options: &Options) -> Row {
    let finals: Vec<f64> = new.completed.iter().map(|(_, f)| *f).collect();
    let mut scores = finals.clone();
    scores.extend(new.failed_score.map(|s| vec![s; new.failed]).unwrap_or_default());
    let sweep_side = (!finals.is_empty() || new.failed > 0).then(|| Side {
        n: finals.len(),
        failed: new.failed,
        failed_score: new.failed_score.filter(|_| new.failed > 0),
        mean: if scores.is_empty() { f64::NAN } else { robust::mean(&scores) },
        std: (scores.len() >= 2).then(|| robust::std_dev(&scores)),
        std_ci95: None,
    });
    let mut row = Row {
        config: config.to_owned(),
        baseline: Some(side_of(base)),
        sweep: sweep_side,
        delta: None,
        margin: None,
        min_detectable_drop: None,
        learning_span: base.learning_span,
        p: None,
        verdict: Verdict::Consistent,
        note: None,
    };
    if finals.is_empty() && new.failed == 0 {
        row.verdict = Verdict::OnlyInBaseline;
        return row;
    }
    row.min_detectable_drop = base.detectable_drop(scores.len(), options);
    let base_finals: BTreeMap<&str, u64> =
        base.runs.iter().map(|r| (r.run_id.as_str(), r.final_return.to_bits())).collect();
    let new_finals: BTreeMap<&str, u64> = new.completed.iter().map(|(id, f)| (id.as_str(), f.to_bits())).collect();
    if new.failed == base.failed && base_finals == new_finals {
        row.delta = Some(0.0);
        row.verdict = Verdict::Identical;
        return row;
    }
    let margin = base.margin(options);
    row.margin = Some(margin);
    if new.failed > base.failed {
        row.verdict = Verdict::Regressed;
        row.note = Some(format!("{} run(s) failed, {} in the baseline", new.failed, base.failed));
        return row;
    }
    let base_scores = base.scores();
    let delta = robust::mean(&scores) - robust::mean(&base_scores);
    row.delta = Some(delta);
    let Some(welch) = robust::welch(&scores, &base_scores) else {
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
    let baseline = baseline::read(baseline_path)?;
    let summary = stats::summarize(dir)?;
    let mut rows = Vec::new();
    for c in &summary.configs {
        let completed: Vec<(String, f64)> = runs_of(&summary, &c.config_key);
        let new = NewRuns {
            completed: &completed,
            failed: c.failed,
            failed_score: c.all_runs.as_ref().map(|a| a.failed_score),
        };
        match baseline.configs.get(&c.config) {
            Some(base) => rows.push(compare(&c.config, base, new, options)),
            None if !completed.is_empty() || c.failed > 0 => rows.push(Row {
                config: c.config.clone(),
                baseline: None,
                sweep: Some(Side {
                    n: c.n,
                    failed: c.failed,
                    failed_score: new.failed_score,
                    mean: robust::mean(c.scores()),
                    std: (c.scores().len() >= 2).then(|| robust::std_dev(c.scores())),
                    std_ci95: None,
                }),
                delta: None,
                margin: None,
                min_detectable_drop: None,
                learning_span: None,
                p: None,
                verdict: Verdict::OnlyInSweep,
                note: None,
            }),
            None => {}
        }
    }
    for (label, base) in &baseline.configs {
        if !summary.configs.iter().any(|c| &c.config == label) {
            rows.push(compare(label, base, NewRuns { completed: &[], failed: 0, failed_score: None }, options));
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
        power: POWER,
        failed_runs: stats::FAILED_RUN_SCORE,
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
        Some(s) if s.n + s.failed > 0 => {
            let std = s.std.map_or(String::new(), |v| format!(" ± {v:.1}"));
            let ci = s.std_ci95.map_or(String::new(), |[lo, hi]| format!(" [σ {lo:.1}–{hi:.1}]"));
            let failed = match s.failed_score {
                Some(score) if s.failed > 0 => format!(", {} failed scored {score:.1}", s.failed),
                _ if s.failed > 0 => format!(", {} failed", s.failed),
                _ => String::new(),
            };
            format!("{:.1}{std}{ci} (n {}{failed})", s.mean, s.n)
        }
        _ => "—".to_owned(),
    };
    let detectable = |r: &Row| match (r.min_detectable_drop, r.learning_span) {
        (Some(d), Some(span)) if span > 0.0 => format!("{d:.1} ({:.0}% of span {span:.0})", 100.0 * d / span),
        (Some(d), _) => format!("{d:.1}"),
        (None, _) => "—".to_owned(),
    };
    let cells: Vec<[String; 7]> = report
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
                detectable(r),
                verdict,
            ]
        })
        .collect();
    let header = ["configuration", "baseline mean ± σ", "new mean ± σ", "Δ", "p", "detectable drop", "verdict"];
    let widths: Vec<usize> = (0..header.len())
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
        "{} configuration(s), {} regressed (one-sided Welch's t-test at α = {}, margin max({}·|baseline mean|, {}·baseline σ));\n\
         detectable drop: the drop of the mean caught with probability {}; failed runs: {}",
        report.rows.len(),
        report.regressed,
        report.alpha,
        report.margin_rel,
        report.margin_sigma,
        report.power,
        report.failed_runs
    );
    out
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
            failed_runs: Vec::new(),
            std_ci95: None,
            first_test: None,
            learning_span: None,
            min_detectable_drop: None,
        }
    }

    fn ids(prefix: &str, finals: &[f64]) -> Vec<(String, f64)> {
        finals.iter().enumerate().map(|(i, &f)| (format!("{prefix}{i}"), f)).collect()
    }

    /// `compare` of completed runs only.
    fn cmp(b: &BaselineConfig, completed: &[(String, f64)], o: &Options) -> Row {
        compare("c", b, NewRuns { completed, failed: 0, failed_score: None }, o)
    }

    #[test]
    fn same_ids_and_bits_are_identical_and_one_ulp_is_not() {
        let finals = [-150.0, -160.0, -155.0];
        let o = Options::default();
        assert_eq!(cmp(&base(&finals), &ids("id", &finals), &o).verdict, Verdict::Identical);
        let nudged = [-150.0, f64::from_bits((-160.0f64).to_bits() + 1), -155.0];
        let row = cmp(&base(&finals), &ids("id", &nudged), &o);
        assert_eq!(row.verdict, Verdict::Consistent);
        // Other ids with the same values: also decided by the test, not "identical".
        assert_eq!(cmp(&base(&finals), &ids("other", &finals), &o).verdict, Verdict::Consistent);
    }

    #[test]
    fn verdicts_follow_welch_and_the_margin_computed_by_hand() {
        // Baseline −150, −160, −155: mean −155, σ 5. New −200, −210, −205: mean −205, σ 5.
        // Welch: se = sqrt(25/3 + 25/3) = 4.0825, t = −50 / 4.0825 = −12.25, dof = 4,
        // one-sided p = P(T₄ ≤ −12.25) ≈ 1.3e-4 < 0.01; margin max(0.05·155, 0.25·5) = 7.75 < 50.
        let b = base(&[-150.0, -160.0, -155.0]);
        let o = Options::default();
        let row = cmp(&b, &ids("x", &[-200.0, -210.0, -205.0]), &o);
        assert_eq!(row.verdict, Verdict::Regressed);
        assert!((row.delta.unwrap() + 50.0).abs() < 1e-12);
        assert!((row.margin.unwrap() - 7.75).abs() < 1e-12);
        let p = row.p.unwrap();
        assert!(p > 1e-4 && p < 2e-4, "p = {p}");
        // The same drop the other way round is an improvement.
        let up = cmp(&b, &ids("x", &[-100.0, -110.0, -105.0]), &o);
        assert_eq!(up.verdict, Verdict::Improved);
        // A tight baseline (σ 0.1, margin max(7.75, 0.025) = 7.75): a drop of 6 is
        // significant (t ≈ −73) but inside the margin; a drop of 10 is not.
        let tight = base(&[-155.1, -154.9, -155.0]);
        let small = cmp(&tight, &ids("x", &[-161.1, -160.9, -161.0]), &o);
        assert!(small.p.unwrap() < 1e-3);
        assert_eq!(small.verdict, Verdict::Consistent);
        assert_eq!(cmp(&tight, &ids("x", &[-165.1, -164.9, -165.0]), &o).verdict, Verdict::Regressed);
        // Beyond the margin but not significant: a wide spread.
        let noisy = cmp(&b, &ids("x", &[-100.0, -250.0, -170.0]), &o);
        assert_eq!(noisy.verdict, Verdict::Consistent);
    }

    #[test]
    fn failures_and_small_samples() {
        let b = base(&[-150.0, -160.0, -155.0]);
        let o = Options::default();
        let two = ids("x", &[-150.0, -160.0]);
        let failed = compare("c", &b, NewRuns { completed: &two, failed: 1, failed_score: Some(-1400.0) }, &o);
        assert_eq!(failed.verdict, Verdict::Regressed);
        assert!(failed.note.unwrap().contains("1 run(s) failed"));
        assert_eq!(cmp(&b, &ids("x", &[-150.0]), &o).verdict, Verdict::Inconclusive);
        assert_eq!(cmp(&b, &[], &o).verdict, Verdict::OnlyInBaseline);
    }
}
