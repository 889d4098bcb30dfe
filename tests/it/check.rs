//! The regression check, `verify` and the integrity of stored runs, through the
//! `rlsweep` binary: real smoke sweeps for the check's verdicts, synthetic
//! folders (no training) for corrupt and malformed inputs.

use crate::common;

use common::{learning_curves, synthetic_folder, Synthetic};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rlsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsweep")).args(args).output().unwrap()
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// sweeps/smoke.yaml with `edit` applied to its text.
fn smoke_variant(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let source = std::fs::read_to_string(repo("sweeps/smoke.yaml")).unwrap();
    let path = dir.join(format!("{name}.yaml"));
    std::fs::write(&path, edit(source)).unwrap();
    path
}

fn sweep(file: &Path, out: &Path) {
    let o = rlsweep(&["sweep", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
}

fn check(dir: &Path, baseline: &Path) -> (i32, String, serde_json::Value) {
    let o = rlsweep(&["check", dir.to_str().unwrap(), "--baseline", baseline.to_str().unwrap()]);
    let json = std::fs::read_to_string(dir.join("check.json")).map(|t| serde_json::from_str(&t).unwrap());
    (o.status.code().unwrap(), text(&o), json.unwrap_or(serde_json::Value::Null))
}

fn verdicts(check_json: &serde_json::Value) -> Vec<String> {
    check_json["rows"].as_array().unwrap().iter().map(|r| r["verdict"].as_str().unwrap().to_owned()).collect()
}

/// One test, so the four smoke sweeps share one baseline: (1) the same seeds
/// again are identical, (2) other seeds are consistent, (3) a sabotaged
/// critic (learning rate 0) regresses, (4) a baseline whose ids come from
/// another version falls back to the statistical test.
#[test]
fn the_check_tells_identical_consistent_and_regressed_smoke_sweeps_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let (base_dir, baseline) = (tmp.path().join("base"), tmp.path().join("baselines/smoke.json"));
    let smoke = repo("sweeps/smoke.yaml");
    sweep(&smoke, &base_dir);
    // 4 seeds cannot see a drop of 15% of what the smoke runs learn: refused, with the numbers.
    let o = rlsweep(&["check", base_dir.to_str().unwrap(), "--write-baseline", baseline.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("minimum detectable drop") && text(&o).contains("learning span"), "{}", text(&o));
    assert!(!baseline.exists(), "a refused baseline is not written");
    let o = rlsweep(&["check", base_dir.to_str().unwrap(), "--write-baseline", baseline.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", text(&o));
    let written: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&baseline).unwrap()).unwrap();
    assert_eq!(written["configs"].as_object().unwrap().len(), 4);

    // (1) Same seeds, same code: every configuration identical.
    let again = tmp.path().join("again");
    sweep(&smoke, &again);
    let (code, out, json) = check(&again, &baseline);
    assert_eq!(code, 0, "{out}");
    assert_eq!(verdicts(&json), vec!["identical"; 4], "{out}");
    assert!(out.contains("identical"), "the table goes to stdout: {out}");

    // (2) Other seeds: not identical, not regressed.
    let other = smoke_variant(tmp.path(), "other-seeds", |s| s.replace("seeds: 4", "seeds: [100, 101, 102, 103]"));
    let other_dir = tmp.path().join("other");
    sweep(&other, &other_dir);
    let (code, out, json) = check(&other_dir, &baseline);
    assert_eq!(code, 0, "{out}");
    for v in verdicts(&json) {
        assert!(v == "consistent" || v == "improved", "{out}");
    }

    // (3) Sabotage: critics that never learn. Same grid labels, other ids.
    let sabotaged = smoke_variant(tmp.path(), "sabotaged", |s| s.replace("critic_lr: 2e-3", "critic_lr: 0.0"));
    let sabotaged_dir = tmp.path().join("sabotaged");
    sweep(&sabotaged, &sabotaged_dir);
    let (code, out, json) = check(&sabotaged_dir, &baseline);
    assert_eq!(code, 1, "{out}");
    assert!(verdicts(&json).iter().all(|v| v == "regressed"), "{out}");
    assert!(out.contains("REGRESSED"), "{out}");

    // (4) A baseline from "another version": every id different, the values the same.
    let mut foreign = written.clone();
    foreign["rlsweep"] = "0.0.1".into();
    for config in foreign["configs"].as_object_mut().unwrap().values_mut() {
        for run in config["runs"].as_array_mut().unwrap() {
            let id = run["run_id"].as_str().unwrap().replace(|c: char| c != '0', "f");
            run["run_id"] = id.into();
        }
    }
    let foreign_path = tmp.path().join("foreign.json");
    std::fs::write(&foreign_path, serde_json::to_string_pretty(&foreign).unwrap()).unwrap();
    let (code, out, json) = check(&again, &foreign_path);
    assert_eq!(code, 0, "{out}");
    assert_eq!(verdicts(&json), vec!["consistent"; 4], "{out}");
    assert!(json["rows"][0]["p"].as_f64().is_some(), "the statistical test ran: {out}");
}

const FIXTURE: &str = "
name: fixture
seeds: 4
grid:
  algorithm: [ddpg, sac]
params:
  episodes: 40
report:
  final_return: {last_tests: 2}
";

#[test]
fn a_baseline_is_written_only_when_the_check_can_see_a_drop_of_15_percent_of_the_learning() {
    let tmp = tempfile::tempdir().unwrap();
    let yaml = "name: power\nseeds: 8\ngrid:\n  algorithm: [ddpg, sac]\nparams:\n  episodes: 40\nreport:\n  final_return: {last_tests: 1}\n";
    // Runs learn from a first test phase at −1400 to −200 (span 1200). DDPG's
    // final returns spread ±20, SAC's ±400 (alternating signs: σ ≈ 20 and 428).
    let runs = |spread: f64| -> Vec<Synthetic> {
        (0..8)
            .map(|r| {
                let sign = if r % 2 == 0 { 1.0 } else { -1.0 };
                let tests = vec![(10, -1400.0), (20, -800.0), (40, -200.0 + sign * spread)];
                Synthetic { returns: vec![-1000.0; 40], tests, failed: false }
            })
            .collect()
    };
    let dir = tmp.path().join("power");
    let all: Vec<Synthetic> = runs(20.0).into_iter().chain(runs(400.0)).collect();
    synthetic_folder(&dir, yaml, &all);
    let baseline = tmp.path().join("power.json");
    let o = rlsweep(&["check", dir.to_str().unwrap(), "--write-baseline", baseline.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("`algorithm=sac`") && !out.contains("`algorithm=ddpg`"), "only SAC is too weak: {out}");
    assert!(out.contains("learning span 1200.0") && out.contains("seeds on each side"), "{out}");
    assert!(!baseline.exists());
    let o = rlsweep(&["check", dir.to_str().unwrap(), "--write-baseline", baseline.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", text(&o));
    let written: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&baseline).unwrap()).unwrap();
    let ddpg = &written["configs"]["algorithm=ddpg"];
    assert_eq!(ddpg["first_test"], -1400.0);
    assert!((ddpg["learning_span"].as_f64().unwrap() - 1200.0).abs() < 1e-9);
    // σ = 20·√(8/7); t₀.₉₉(14) = 2.624, t₀.₉(14) = 1.345, se = σ·√(2/8): (2.624 + 1.345)·10.69 = 42.4.
    let drop = ddpg["min_detectable_drop"].as_f64().unwrap();
    assert!((drop - 42.4).abs() < 0.2, "minimum detectable drop {drop}");
    let [lo, hi] = [0, 1].map(|i| ddpg["std_ci95"][i].as_f64().unwrap());
    assert!(lo <= 21.38 && 21.38 <= hi, "σ's bootstrap interval [{lo}, {hi}] holds σ");
    assert_eq!(written["power"]["power"], 0.9);

    // check prints the detectable drop and its share of the span.
    let (code, out, json) = check(&dir, &baseline);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("detectable drop") && out.contains("42.4 (4% of span 1200)"), "{out}");
    assert!(json["rows"][0]["min_detectable_drop"].as_f64().is_some());
}

#[test]
fn failed_runs_count_as_the_worst_outcome_seen_in_the_report_and_the_check() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    // SAC's first run diverges after one test phase (−1500, the sweep's lowest).
    let mut runs: Vec<Synthetic> = (0..2).flat_map(|c| learning_curves(4, 40, 100.0 * c as f64)).collect();
    runs[4] = Synthetic { returns: vec![-1200.0; 12], tests: vec![(10, -1500.0)], failed: true };
    synthetic_folder(&dir, FIXTURE, &runs);
    let o = rlsweep(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let finals = std::fs::read_to_string(dir.join("summary/final_returns.csv")).unwrap();
    let failed = finals.lines().find(|l| l.contains(",failed,")).unwrap();
    assert!(failed.ends_with(",failed,,-1500"), "no final return, scored −1500: {failed}");
    let stats = std::fs::read_to_string(dir.join("summary/final_stats.csv")).unwrap();
    let header: Vec<&str> = stats.lines().next().unwrap().split(',').collect();
    let col = |line: &str, name: &str| -> String {
        line.split(',').nth(header.iter().position(|h| *h == name).unwrap()).unwrap().to_owned()
    };
    let (ddpg, sac) = (stats.lines().nth(1).unwrap(), stats.lines().nth(2).unwrap());
    assert_eq!((col(ddpg, "n"), col(ddpg, "failed_score"), col(ddpg, "mean_all")), ("4".into(), "".into(), "".into()));
    assert_eq!(
        (col(sac, "n"), col(sac, "failed"), col(sac, "n_all"), col(sac, "failed_score")),
        ("3".into(), "1".into(), "4".into(), "-1500".into())
    );
    let completed: Vec<f64> = finals
        .lines()
        .filter(|l| l.contains(",completed,") && l.contains("algorithm=sac"))
        .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
        .collect();
    let mean_all = (completed.iter().sum::<f64>() - 1500.0) / 4.0;
    assert!((col(sac, "mean_all").parse::<f64>().unwrap() - mean_all).abs() < 1e-9);
    let cmp = std::fs::read_to_string(dir.join("summary/comparisons.csv")).unwrap();
    assert!(
        cmp.lines().skip(1).all(|l| !l.ends_with(",,,,,")),
        "every pair involves SAC: all-runs columns filled\n{cmp}"
    );
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("Counting failed runs") && html.contains("final-returns-all"), "the report shows both");

    // The check scores them the same way, and says so.
    let baseline = tmp.path().join("b.json");
    let o = rlsweep(&["check", dir.to_str().unwrap(), "--write-baseline", baseline.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", text(&o));
    let written: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&baseline).unwrap()).unwrap();
    assert_eq!(written["configs"]["algorithm=sac"]["failed_runs"][0]["final_return"], -1500.0);
    let (code, out, json) = check(&dir, &baseline);
    assert_eq!(code, 0, "{out}");
    assert!(json["failed_runs"].as_str().unwrap().contains("lowest test-phase mean"), "{json}");
    assert_eq!(json["rows"][1]["sweep"]["failed_score"], -1500.0);
    assert!((json["rows"][1]["sweep"]["mean"].as_f64().unwrap() - mean_all).abs() < 1e-9, "the check's mean counts it");
    assert!(out.contains("1 failed scored -1500.0"), "{out}");
}

/// A synthetic sweep folder of 2 configurations × 4 runs.
fn fixture(dir: &Path) {
    let runs: Vec<_> = (0..2).flat_map(|c| learning_curves(4, 40, 100.0 * c as f64)).collect();
    synthetic_folder(dir, FIXTURE, &runs);
}

fn first_run(dir: &Path) -> PathBuf {
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    dir.join("runs").join(plan["runs"][0]["id"].as_str().unwrap())
}

/// Sets cell `column` (0-based) of line `line` (0-based, header 0) of a run's CSV
/// to `value` and records the new SHA-256 in its run.json, as if rlsweep had
/// written it so. Returns the edited line.
fn edit_consistently(run: &Path, file: &str, line: usize, column: usize, value: &str) -> String {
    let path = run.join(file);
    let mut lines: Vec<String> = std::fs::read_to_string(&path).unwrap().lines().map(str::to_owned).collect();
    let mut cells: Vec<String> = lines[line].split(',').map(str::to_owned).collect();
    cells[column] = value.to_owned();
    lines[line] = cells.join(",");
    let edited = lines.join("\n") + "\n";
    std::fs::write(&path, &edited).unwrap();
    let info_path = run.join("run.json");
    let mut info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&info_path).unwrap()).unwrap();
    info["sha256"][file] = rlsweep::store::sha256_hex(edited.as_bytes()).into();
    std::fs::write(&info_path, serde_json::to_string_pretty(&info).unwrap()).unwrap();
    lines[line].clone()
}

#[test]
fn a_run_with_one_flipped_byte_is_corrupt_everywhere_and_the_rest_is_still_done() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    fixture(&dir);
    let baseline = tmp.path().join("baseline.json");
    let o = rlsweep(&["check", dir.to_str().unwrap(), "--write-baseline", baseline.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", text(&o));

    let run = first_run(&dir);
    let csv = run.join("tests.csv");
    let mut bytes = std::fs::read(&csv).unwrap();
    let i = bytes.len() / 2;
    bytes[i] ^= 0x01;
    std::fs::write(&csv, bytes).unwrap();
    let id = run.file_name().unwrap().to_str().unwrap().to_owned();

    let o = rlsweep(&["report", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains(&id[..12]) && text(&o).contains("tests.csv does not match"), "{}", text(&o));
    // The report was still written, without the corrupt run, which it lists.
    let finals = std::fs::read_to_string(dir.join("summary/final_returns.csv")).unwrap();
    let row = finals.lines().find(|l| l.starts_with(&id)).unwrap();
    assert!(row.contains(",corrupt,") && row.ends_with(','), "{row}");
    let stats = std::fs::read_to_string(dir.join("summary/final_stats.csv")).unwrap();
    assert!(stats.lines().nth(1).unwrap().contains(",3,0,"), "3 runs aggregated: {stats}");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("corrupt: tests.csv does not match"), "index.html lists it");

    // check: the other runs are compared, the corrupt one is named, exit 1.
    let (code, out, json) = check(&dir, &baseline);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains(&id[..12]), "{out}");
    assert_eq!(json["corrupt"].as_array().unwrap().len(), 1);
    assert_eq!(json["regressed"], 0);

    // status shows it, and verify leaves it out and exits 1.
    let o = rlsweep(&["status", dir.to_str().unwrap()]);
    assert!(text(&o).contains("corrupt"), "{}", text(&o));

    // Half-deleted: a run folder without its run.json is corrupt too.
    std::fs::remove_file(run.join("run.json")).unwrap();
    let o = rlsweep(&["report", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("run.json cannot be read"), "{}", text(&o));
}

#[test]
fn verify_reproduces_real_runs_and_points_at_the_first_differing_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tiny");
    let file = tmp.path().join("tiny.yaml");
    std::fs::write(
        &file,
        "name: tiny\nseeds: 3\nparams:\n  episodes: 3\n  episode_max_len: 50\n  random_episodes: 1\n  batch_size: 16\n  replay_min_size: 50\n  hidden: [16]\n  test: {every_n_episode: 3, n_tests: 2}\n",
    )
    .unwrap();
    sweep(&file, &dir);
    let o = rlsweep(&["verify", dir.to_str().unwrap(), "--sample", "all"]);
    assert!(o.status.success(), "{}", text(&o));
    let outcomes = |out: &str, word: &str| out.lines().filter(|l| l.starts_with(word)).count();
    assert_eq!(outcomes(&text(&o), "reproduced"), 3, "{}", text(&o));

    // A stored CSV edited consistently (hash updated): verify catches the difference.
    let edited_line = edit_consistently(&first_run(&dir), "episodes.csv", 2, 2, "-1.5");
    let o = rlsweep(&["verify", dir.to_str().unwrap(), "--sample", "all"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("differs") && out.contains("episodes.csv line 3"), "{out}");
    assert!(out.contains(&edited_line), "{out}");
    assert_eq!(outcomes(&out, "reproduced"), 2, "{out}");

    // A seeded sample of 1 is the same run each time.
    let pick = |seed: &str| {
        let o = rlsweep(&["verify", dir.to_str().unwrap(), "--sample", "1", "--seed", seed]);
        text(&o)
            .lines()
            .filter(|l| l.starts_with("reproduced") || l.starts_with("differs"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(pick("3"), pick("3"));

    // The same difference from a run that says it was trained on another CPU
    // is still a failure: the numerics are the same on every CPU.
    let run_json = first_run(&dir).join("run.json");
    let edit_run_json = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&run_json).unwrap()).unwrap();
        edit(&mut info);
        std::fs::write(&run_json, serde_json::to_string_pretty(&info).unwrap()).unwrap();
    };
    edit_run_json(&|info| info["cpu"]["model"] = "Some Other CPU".into());
    let o = rlsweep(&["verify", dir.to_str().unwrap(), "--sample", "all"]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert_eq!((outcomes(&out, "differs"), outcomes(&out, "reproduced")), (1, 2), "{out}");

    // From a run of another numerics version (here 0: the CPU's BLAS, as
    // run.json files without the field say): not comparable, not a failure.
    edit_run_json(&|info| {
        info["versions"].as_object_mut().unwrap().remove("numerics");
    });
    let o = rlsweep(&["verify", dir.to_str().unwrap(), "--sample", "all"]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert_eq!(
        (outcomes(&out, "not comparable"), outcomes(&out, "differs"), outcomes(&out, "reproduced")),
        (1, 0, 2),
        "{out}"
    );
    assert!(
        out.contains("numerics 0 (the BLAS of its CPU, Some Other CPU")
            && out.contains("episodes.csv differs from line 3"),
        "{out}"
    );
    assert!(out.contains("1 re-run(s) could not be compared"), "{out}");
}

#[test]
fn bad_inputs_exit_2_with_the_file_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    // Not a sweep folder.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    for args in [vec!["report"], vec!["check", "--write-baseline", "b.json"], vec!["verify"]] {
        let mut full = vec![args[0], empty.to_str().unwrap()];
        full.extend(&args[1..]);
        let o = rlsweep(&full);
        assert_eq!(o.status.code(), Some(2), "{full:?}: {}", text(&o));
        assert!(text(&o).contains("not a sweep output folder") && text(&o).contains("plan.json"), "{}", text(&o));
    }
    assert_eq!(std::fs::read_dir(&empty).unwrap().count(), 0, "nothing written");

    // A CSV whose hash matches but whose contents are not numbers: file, line, column.
    let dir = tmp.path().join("sweep");
    fixture(&dir);
    let o = rlsweep(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let index_before = std::fs::read(dir.join("index.html")).unwrap();
    let tests = first_run(&dir).join("tests.csv");
    edit_consistently(&first_run(&dir), "tests.csv", 2, 1, "n/a");
    let o = rlsweep(&["report", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let expected = format!("{}:3:2:", tests.display());
    assert!(text(&o).contains(&expected) && text(&o).contains("n/a"), "{}", text(&o));
    assert_eq!(std::fs::read(dir.join("index.html")).unwrap(), index_before, "the old report is untouched");

    // A malformed baseline: file and line; no check.json.
    let clean = tmp.path().join("clean");
    fixture(&clean);
    let bad = tmp.path().join("bad.json");
    std::fs::write(&bad, "{\n  \"format\": 1,\n  \"sweep\": \"fixture\",\n  \"last_tests\": \"two\"\n}\n").unwrap();
    let (code, out, json) = check(&clean, &bad);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains(&format!("{}:4:", bad.display())), "{out}");
    assert!(json.is_null(), "no check.json written");
    let o = rlsweep(&["check", clean.to_str().unwrap(), "--baseline", "/nonexistent/baseline.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = rlsweep(&["check", clean.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "--baseline or --write-baseline is required: {}", text(&o));
    let o = rlsweep(&["check", clean.to_str().unwrap(), "--baseline", bad.to_str().unwrap(), "--alpha", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn verify_of_the_first_episodes_compares_those_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tiny");
    let file = tmp.path().join("tiny.yaml");
    std::fs::write(
        &file,
        "name: tiny\nseeds: 2\nparams:\n  episodes: 6\n  episode_max_len: 50\n  random_episodes: 1\n  batch_size: 16\n  replay_min_size: 50\n  hidden: [16]\n  test: {every_n_episode: 3, n_tests: 2}\n",
    )
    .unwrap();
    sweep(&file, &dir);
    let verify = |extra: &[&str]| {
        let mut args = vec!["verify", dir.to_str().unwrap(), "--sample", "all"];
        args.extend_from_slice(extra);
        rlsweep(&args)
    };
    let reproduced = |out: &str| out.lines().filter(|l| l.starts_with("reproduced")).count();
    let o = verify(&["--episodes", "3"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(reproduced(&text(&o)), 2, "{}", text(&o));
    assert!(text(&o).contains("(its first 3 of 6 episodes): same bytes"), "{}", text(&o));

    // Episode 5 edited: outside the first 3, inside the whole run.
    edit_consistently(&first_run(&dir), "episodes.csv", 5, 2, "-1.5");
    assert!(verify(&["--episodes", "3"]).status.success());
    assert_eq!(verify(&[]).status.code(), Some(1));
    // Episode 2 edited: the prefix sees it, and points at its line.
    let edited = edit_consistently(&first_run(&dir), "episodes.csv", 2, 2, "-2.5");
    let o = verify(&["--episodes", "3"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("episodes.csv line 3") && text(&o).contains(&edited), "{}", text(&o));
    assert_eq!(rlsweep(&["verify", dir.to_str().unwrap(), "--episodes", "0"]).status.code(), Some(2));
}
