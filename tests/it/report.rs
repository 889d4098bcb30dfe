//! The report: aggregates against hand-computed values on a fixture (3 + 2
//! runs × 5 episodes), reproducibility of the summary, the same statistics
//! however many runs are read at once, and the files written.

use crate::common;

use common::{synthetic_folder, Synthetic};
use std::collections::BTreeMap;
use std::path::Path;

const FIXTURE: &str = "
name: fixture
seeds: 3
grid:
  critic_lr: [1e-4, 2e-4]
params:
  episodes: 5
report:
  final_return: {last_tests: 1}
";

/// Config A (critic_lr 1e-4): 3 runs; config B: 2 runs (its third is left unrun).
fn fixture(out: &Path) {
    let run = |returns: [f64; 5], tests: [f64; 2]| Synthetic {
        returns: returns.to_vec(),
        tests: vec![(2, tests[0]), (4, tests[1])],
        failed: false,
    };
    synthetic_folder(
        out,
        FIXTURE,
        &[
            run([-10.0, -8.0, -6.0, -4.0, -2.0], [-7.0, -3.0]),
            run([-12.0, -9.0, -6.0, -3.0, 0.0], [-8.0, -2.0]),
            run([-11.0, -7.0, -6.0, -5.0, -1.0], [-9.0, -4.0]),
            run([-20.0, -20.0, -20.0, -20.0, -20.0], [-9.0, -5.0]),
            run([-21.0, -19.0, -20.0, -20.0, -20.0], [-9.0, -6.0]),
        ],
    );
}

/// Rows of a summary CSV as maps column → cell.
fn rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(str::to_owned)).collect()).collect()
}

fn f(row: &BTreeMap<String, String>, column: &str) -> f64 {
    row[column].parse().unwrap_or_else(|_| panic!("{column} = {:?}", row[column]))
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() < 1e-9, "{what}: {a} vs {b}");
}

#[test]
fn aggregates_match_hand_computation() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    rlsweep::report::report(dir.path()).unwrap();
    let summary = dir.path().join("summary");

    let returns = rows(&summary.join("episodes_return.csv"));
    let a: Vec<_> = returns.iter().filter(|r| r["config"] == "critic_lr=0.0001").collect();
    assert_eq!(a.len(), 5);
    // Episode 1: −10, −12, −11 → mean −11, σ 1 (ddof 1), median −11, CI ± t(0.975, 2)·1/√3.
    let e1 = a[0];
    assert_eq!((e1["episode"].as_str(), e1["n"].as_str()), ("1", "3"));
    close(f(e1, "mean"), -11.0, "mean");
    close(f(e1, "std"), 1.0, "std");
    close(f(e1, "min"), -12.0, "min");
    close(f(e1, "max"), -10.0, "max");
    close(f(e1, "median"), -11.0, "median");
    assert!((f(e1, "ci95_low") - (-11.0 - 4.302653 / 3f64.sqrt())).abs() < 1e-5);
    // Episode 3: −6 three times: σ 0, a zero-width interval.
    close(f(a[2], "std"), 0.0, "std e3");
    close(f(a[2], "ci95_high"), -6.0, "ci e3");
    // Episode 5: −2, 0, −1 → mean −1, median −1, σ 1.
    close(f(a[4], "mean"), -1.0, "mean e5");
    // Running mean at episode 2: (−10−8)/2 = −9, (−12−9)/2 = −10.5, (−11−7)/2 = −9 → mean −9.5.
    let running = rows(&summary.join("episodes_running_mean_100.csv"));
    let r2 = running.iter().find(|r| r["config"] == "critic_lr=0.0001" && r["episode"] == "2").unwrap();
    close(f(r2, "mean"), -9.5, "running mean e2");
    close(f(r2, "median"), -9.0, "running median e2");

    // Test phases at episodes 2 and 4.
    let tests = rows(&summary.join("tests.csv"));
    let t4 = tests.iter().find(|r| r["config"] == "critic_lr=0.0001" && r["episode"] == "4").unwrap();
    close(f(t4, "mean"), -3.0, "test mean e4");

    // Final return = last 1 test phase: A −3, −2, −4; B −5, −6.
    let finals = rows(&summary.join("final_returns.csv"));
    let fa: Vec<f64> =
        finals.iter().filter(|r| r["config"] == "critic_lr=0.0001").map(|r| f(r, "final_return")).collect();
    assert_eq!(fa, [-3.0, -2.0, -4.0]);
    assert_eq!(finals.iter().filter(|r| r["status"] == "missing").count(), 1);
    let stats = rows(&summary.join("final_stats.csv"));
    let (sa, sb) = (&stats[0], &stats[1]);
    assert_eq!((sa["n"].as_str(), sb["n"].as_str()), ("3", "2"));
    close(f(sa, "mean"), -3.0, "final mean A");
    close(f(sa, "std"), 1.0, "final σ A");
    close(f(sa, "iqm"), -3.0, "IQM A (n = 3 cuts nothing)");
    close(f(sa, "median"), -3.0, "median A");
    close(f(sb, "mean"), -5.5, "final mean B");
    // The IQM interval lies within the data's range.
    assert!(f(sa, "iqm_ci95_low") >= -4.0 && f(sa, "iqm_ci95_high") <= -2.0);

    // A vs B: every A run beats every B run; Welch t = 2.5 / √(1/3 + 0.5/2).
    let cmp = rows(&summary.join("comparisons.csv"));
    let ab = cmp.iter().find(|r| r["x"] == "critic_lr=0.0001").unwrap();
    close(f(ab, "p_improvement"), 1.0, "P(A > B)");
    close(f(ab, "welch_t"), 2.5 / (1.0f64 / 3.0 + 0.25).sqrt(), "Welch t");
    let dof = (1.0f64 / 3.0 + 0.25).powi(2) / ((1.0f64 / 3.0).powi(2) / 2.0 + 0.25f64.powi(2));
    close(f(ab, "welch_dof"), dof, "Welch dof");

    // Durations: runs took 10, 11, 12 s (A) and 13, 14 s (B); they span 0 s → 4 + 14 = 18 s.
    let durations = std::fs::read_to_string(summary.join("durations.csv")).unwrap();
    assert!(durations.contains("Pendulum-v0,uniform,ddpg,5,12.000,10.000,14.000,60.000"), "{durations}");
}

#[test]
fn the_report_is_reproducible_and_complete() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    rlsweep::report::report(dir.path()).unwrap();
    let manifest = |d: &Path| -> BTreeMap<String, String> {
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap();
        m["sha256"].as_object().unwrap().iter().map(|(k, v)| (k.clone(), v.as_str().unwrap().to_owned())).collect()
    };
    let first = manifest(dir.path());
    let summary_files: Vec<&String> =
        first.keys().filter(|k| k.starts_with("summary/") || k.starts_with("figures/")).collect();
    assert!(summary_files.len() >= 7 + 2 * 10, "{summary_files:?}");
    rlsweep::report::report(dir.path()).unwrap();
    let second = manifest(dir.path());
    for k in summary_files {
        assert_eq!(first[k], second[k], "{k} changed between two reports of the same runs");
    }
    // Every file of the folder is in the manifest, with its real hash.
    for (k, hash) in &second {
        let bytes = std::fs::read(dir.path().join(k)).unwrap();
        assert_eq!(&rlsweep::store::sha256_hex(&bytes), hash, "{k}");
    }
    assert!(second.contains_key("index.html") && second.contains_key("plan.json"));
    assert!(second.keys().any(|k| k.starts_with("runs/") && k.ends_with("/episodes.csv")));
    // Figures: three per configuration and metric … PNG files are real PNGs.
    for name in
        ["return_0", "running_mean_100_1", "test_return_all", "iqm_curves", "final_aggregates", "performance_profile"]
    {
        let png = std::fs::read(dir.path().join("figures").join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        let svg = std::fs::read_to_string(dir.path().join("figures").join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && (svg.contains("<polyline") || svg.contains("<rect")), "{name}");
    }
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    // Self-contained: nothing fetched (inline SVGs and the chart script name the SVG namespace, which is not a fetch).
    for fetch in [" src=", "href=\"http", "<link", "@import", "url(http", "fetch(", "XMLHttpRequest"] {
        assert!(!html.contains(fetch), "index.html fetches something: {fetch}");
    }
    assert!(html.contains("over 3 runs") && html.contains("over 2 runs"), "captions say how many runs");
}

#[test]
fn a_study_sized_page_stays_small() {
    // The study's shape: 3 algorithms × 2 replays × 20 seeds, 300 episodes, tests every 10.
    let yaml = "
name: study-sized
seeds: 20
grid:
  algorithm: [ddpg, sac, sac_autotune]
  replay: [uniform, prioritized]
params:
  episodes: 300
";
    let dir = tempfile::tempdir().unwrap();
    let runs: Vec<Synthetic> = (0..6).flat_map(|c| common::learning_curves(20, 300, 30.0 * c as f64)).collect();
    synthetic_folder(dir.path(), yaml, &runs);
    let written = rlsweep::report::report(dir.path()).unwrap();
    assert_eq!(written.runs, 120);
    let bytes = std::fs::metadata(&written.index).unwrap().len();
    eprintln!("index.html of 120 runs × 300 episodes: {:.2} MB", bytes as f64 / 1e6);
    // Every run's curves are embedded once: about 36,000 episodes of data, plus the inline SVGs.
    assert!(bytes < 5_000_000, "index.html is {bytes} bytes");
}

#[test]
fn normalized_scores_pool_environments_into_one_group_per_algorithm() {
    let yaml = "
name: pooled
seeds: 2
grid:
  env: [Pendulum-v0, MountainCarContinuous-v0]
  algorithm: [ddpg, sac]
params:
  episodes: 5
report:
  final_return: {last_tests: 1}
  normalize:
    Pendulum-v0: {min: -1600, max: -150}
    MountainCarContinuous-v0: {min: -100, max: 95}
";
    // Plan order: env, then algorithm, then seed. Final returns (last test phase):
    // DDPG normalises to 1, 0.5 on Pendulum and 1, 0.8 on MountainCar.
    let finals = [-150.0, -875.0, -1600.0, -1600.0, 95.0, 56.0, -100.0, -100.0];
    let runs: Vec<Synthetic> = finals
        .iter()
        .map(|&f| Synthetic { returns: vec![-1000.0; 5], tests: vec![(2, -1000.0), (4, f)], failed: false })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    synthetic_folder(dir.path(), yaml, &runs);
    rlsweep::report::report(dir.path()).unwrap();
    let rows = rows(&dir.path().join("summary/final_aggregates.csv"));
    assert_eq!(rows.len(), 2, "one group per algorithm: {rows:?}");
    let ddpg = &rows[0];
    assert_eq!(ddpg["group"], "algorithm=ddpg");
    assert_eq!(ddpg["environments"], "Pendulum-v0 MountainCarContinuous-v0");
    assert_eq!((ddpg["n"].as_str(), ddpg["normalized"].as_str()), ("4", "true"));
    let f = |k: &str| ddpg[k].parse::<f64>().unwrap();
    // Per-environment means 0.75 and 0.9; pooled [0.5, 0.8, 1, 1].
    for (k, want) in [("mean", 0.825), ("median", 0.825), ("iqm", 0.9), ("optimality_gap", 0.175)] {
        assert!((f(k) - want).abs() < 1e-12, "{k}: {} vs {want}", f(k));
    }
    assert!(f("optimality_gap_ci95_low") <= 0.175 && f("optimality_gap_ci95_high") >= 0.175);
    let sac = &rows[1];
    assert_eq!(sac["iqm"].parse::<f64>().unwrap(), 0.0, "both environments' minimum");
    let figure = std::fs::read_to_string(dir.path().join("figures/final_aggregates.svg")).unwrap();
    assert!(figure.contains("Optimality gap") && figure.contains("Normalised final score"), "the gap panel is drawn");
}

#[test]
fn a_reference_curve_is_drawn_and_compared_where_both_have_an_episode() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("study_ddpg_test.csv");
    std::fs::write(
        &reference,
        "episode,mean,min,max,std\n2,-480,-520,-440,25\n3,-400,-450,-350,30\n4,-250,-290,-210,20\n",
    )
    .unwrap();
    let yaml = format!(
        "
name: referenced
seeds: 3
grid:
  algorithm: [ddpg, sac]
params:
  episodes: 5
report:
  final_return: {{last_tests: 1}}
  references:
    - {{label: study, file: {}, metric: test_return, config: {{algorithm: ddpg}}, runs: 10}}
",
        reference.display()
    );
    // DDPG's test means: −470, −500, −530 at episode 2 (mean −500, σ 30); −200, −210, −220 at 4 (−210, σ 10).
    let tests =
        [[-470.0, -200.0], [-500.0, -210.0], [-530.0, -220.0], [-900.0, -800.0], [-900.0, -800.0], [-900.0, -800.0]];
    let runs: Vec<Synthetic> = tests
        .iter()
        .map(|t| Synthetic { returns: vec![-1000.0; 5], tests: vec![(2, t[0]), (4, t[1])], failed: false })
        .collect();
    let out = dir.path().join("out");
    synthetic_folder(&out, &yaml, &runs);
    rlsweep::report::report(&out).unwrap();
    let rows = rows(&out.join("summary/references.csv"));
    // Episode 3 has no test phase of ours; SAC has no reference.
    assert_eq!(rows.iter().map(|r| r["episode"].as_str()).collect::<Vec<_>>(), ["2", "4"]);
    assert!(rows.iter().all(|r| r["reference"] == "study" && r["config"] == "algorithm=ddpg" && r["n"] == "3"));
    close(f(&rows[0], "mean"), -500.0, "ours at 2");
    close(f(&rows[0], "std"), 30.0, "our σ at 2");
    close(f(&rows[0], "difference"), -20.0, "difference at 2");
    close(f(&rows[1], "difference"), 40.0, "difference at 4");
    // scipy.stats.ttest_ind_from_stats(ours, reference, equal_var=False).
    close(f(&rows[0], "welch_t"), -1.0504514628777804, "Welch t at 2");
    close(f(&rows[0], "welch_p"), 0.37324787192121994, "Welch p at 2");
    close(f(&rows[1], "welch_t"), 4.670993664969137, "Welch t at 4");
    close(f(&rows[1], "welch_p"), 0.0020190771652687308, "Welch p at 4");
    // The DDPG test-return figure holds the reference: a dashed line in the legend and the plot.
    let svg = std::fs::read_to_string(out.join("figures/test_return_0.svg")).unwrap();
    assert!(svg.contains("study (n=10)") && svg.contains("rlsweep (n=3)"), "the legend names both");
    let sac = std::fs::read_to_string(out.join("figures/test_return_1.svg")).unwrap();
    assert!(!sac.contains("study"), "SAC has no reference");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("id=\"references\"") && html.contains("<td>-480.0 ± 25.0</td>"), "the table");
}

#[test]
fn the_sweep_files_notes_are_a_section_of_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = format!(
        "{FIXTURE}  notes:\n    - >-\n      SAC's lr <3e-4> came from its code,\n      the rest from its table.\n    - Second & last.\n"
    );
    fixture(&dir.path().join("out"));
    rlsweep::report::report(&dir.path().join("out")).unwrap();
    let out = dir.path().join("noted");
    let runs: Vec<Synthetic> = (0..6)
        .map(|_| Synthetic { returns: vec![-1.0; 5], tests: vec![(2, -1.0), (4, -1.0)], failed: false })
        .collect();
    synthetic_folder(&out, &yaml, &runs);
    rlsweep::report::report(&out).unwrap();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("<a href=\"#notes\">Notes</a>"), "in the table of contents");
    let at = html.find("<h2 id=\"notes\">Notes</h2>").expect("a Notes section");
    // After the first screen (the final returns and the overlay), before the rest.
    assert!(at > html.find("id=\"overview\"").unwrap(), "after the first screen");
    assert!(at < html.find("id=\"return\"").unwrap(), "before the figures");
    // A folded paragraph is one line of text, escaped.
    assert!(html.contains("<p class=\"note\">SAC's lr &lt;3e-4&gt; came from its code, the rest from its table.</p>"));
    assert!(html.contains("<p class=\"note\">Second &amp; last.</p>"));
    // Without notes, no section.
    let plain = std::fs::read_to_string(dir.path().join("out/index.html")).unwrap();
    assert!(!plain.contains("id=\"notes\""));
}

/// A run whose diagnostics warned (run.json's `warnings`) is named in the
/// Notes, with its configuration and seed, even where the sweep file has none.
#[test]
fn a_runs_warnings_are_in_the_notes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    fixture(&out);
    let runs = out.join("runs");
    let first = std::fs::read_dir(&runs).unwrap().map(|e| e.unwrap().path()).min().unwrap();
    let path = first.join(rlsweep::store::RUN_JSON);
    let mut info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    info["warnings"] = serde_json::json!(["D4PG's support [-2, 2] clipped 90.0% of the target mass <here>"]);
    std::fs::write(&path, serde_json::to_string_pretty(&info).unwrap()).unwrap();
    rlsweep::report::report(&out).unwrap();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("<a href=\"#notes\">Notes</a>"), "in the table of contents");
    let id = first.file_name().unwrap().to_str().unwrap();
    let warning = html.find("<p class=\"warn\"><b>Run <code>").expect("the warning's paragraph");
    assert!(warning > html.find("<h2 id=\"notes\">Notes</h2>").unwrap(), "in the Notes");
    let paragraph = &html[warning..warning + html[warning..].find("</p>").unwrap()];
    assert!(paragraph.contains(&id[..12]) && paragraph.contains("seed "), "{paragraph}");
    assert!(paragraph.contains("clipped 90.0% of the target mass &lt;here&gt;"), "escaped: {paragraph}");
}

#[test]
fn reading_a_few_configurations_at_a_time_gives_the_statistics_of_one_pass() {
    // 8 configurations × 3 seeds; one run failed, the last left unrun.
    let (yaml, mut runs) = common::scale_sweep(8, 3, 30);
    runs[7].failed = true;
    runs.pop();
    let dir = tempfile::tempdir().unwrap();
    synthetic_folder(dir.path(), &yaml, &runs);
    let read = |batch_runs: usize| {
        let mut batches: Vec<Vec<(String, String)>> = Vec::new();
        let s = rlsweep::stats::summarize_with(dir.path(), batch_runs, &mut |batch| {
            batches.push(batch.iter().map(|(r, _)| (r.config_key.clone(), r.id.clone())).collect());
            Ok(())
        })
        .unwrap();
        let mut csvs = BTreeMap::new();
        rlsweep::stats::summary_csvs(&s, &mut |name, csv| {
            csvs.insert(name, csv);
            Ok::<(), ()>(())
        })
        .unwrap();
        (csvs, batches)
    };
    let (whole, one) = read(usize::MAX);
    assert_eq!(one.len(), 1);
    let plan = rlsweep::store::read_plan(dir.path()).unwrap();
    let complete: Vec<(String, String)> = plan.runs[..runs.len()]
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != 7)
        .map(|(_, r)| (r.config_key.clone(), r.id.clone()))
        .collect();
    assert_eq!(one[0], complete, "every complete run, in plan order");
    assert!(whole.len() >= 7, "{:?}", whole.keys());
    // A configuration of 3 runs: batches of at most 1 or 4 runs hold one configuration, of 7 two.
    for (batch_runs, expected) in [(1, 8), (4, 8), (7, 4)] {
        let (csvs, batches) = read(batch_runs);
        assert_eq!(batches.len(), expected, "batches of {batch_runs}");
        assert_eq!(batches.concat(), complete, "batches of {batch_runs}: every complete run once, in plan order");
        let mut seen = std::collections::BTreeSet::new();
        for batch in &batches {
            let keys: std::collections::BTreeSet<&String> = batch.iter().map(|(k, _)| k).collect();
            assert!(keys.iter().all(|k| seen.insert(k.to_string())), "a configuration split across batches");
        }
        for (name, csv) in &whole {
            assert_eq!(&csvs[name], csv, "{name} with batches of {batch_runs}");
        }
    }
}

#[test]
fn runs_too_many_for_the_page_have_their_curves_beside_it() {
    // 4 configurations × 20 seeds × 1,100 episodes: 80 × 3,300 points, more than the page holds.
    let (yaml, runs) = common::scale_sweep(4, 20, 1100);
    let dir = tempfile::tempdir().unwrap();
    synthetic_folder(dir.path(), &yaml, &runs);
    rlsweep::report::report(dir.path()).unwrap();
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("\"runs_file\":\"runs.js\"") && !html.contains("\"runs\":{"), "the page names its sidecar");
    let js = std::fs::read_to_string(dir.path().join("runs.js")).unwrap();
    let object = js.strip_prefix("window.RLSWEEP_RUNS = ").and_then(|j| j.strip_suffix(";\n")).expect("a script");
    let curves: serde_json::Map<String, serde_json::Value> = serde_json::from_str(object).unwrap();
    let plan = rlsweep::store::read_plan(dir.path()).unwrap();
    assert_eq!(curves.len(), 80);
    for (planned, run) in plan.runs.iter().zip(&runs) {
        let c = &curves[&planned.id];
        let ret: Vec<f64> = c["ret"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let expected: Vec<f64> = run.returns.iter().map(|r| (r * 10.0).round() / 10.0).collect();
        assert_eq!(ret, expected, "{}", planned.id);
        assert_eq!(c["tests"].as_array().unwrap().len(), run.tests.len());
    }
    let leftovers: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // Fewer runs stored: their curves go in the page, and the old sidecar goes.
    for planned in &plan.runs[4..] {
        std::fs::remove_dir_all(rlsweep::store::run_dir(dir.path(), &planned.id)).unwrap();
    }
    rlsweep::report::report(dir.path()).unwrap();
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("\"runs\":{") && !dir.path().join("runs.js").exists());
}
