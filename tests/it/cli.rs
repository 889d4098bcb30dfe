//! The `rlsweep` binary: subcommands, exit codes, and located bad-input errors.

use std::path::Path;
use std::process::{Command, Output};

fn rlsweep(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsweep")).args(args).current_dir(cwd).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_lists_every_subcommand() {
    let dir = tempfile::tempdir().unwrap();
    let out = rlsweep(&["--help"], dir.path());
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for cmd in ["plan", "sweep", "run", "frames", "report", "check", "verify", "status"] {
        assert!(help.contains(&format!("  {cmd} ")), "--help lacks {cmd}:\n{help}");
    }
}

#[test]
fn bad_run_specs_exit_2_with_file_line_column_and_choices() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &[&str]); 6] = [
        ("unknown.yaml", "seed: 1\nepisodez: 3\n", &["unknown.yaml:2:1:", "unknown field `episodez`", "`episodes`"]),
        (
            "type.yaml",
            "test: {every_n_episode: x}\n",
            &["type.yaml:1:25:", "test.every_n_episode", "expected a non-negative whole number"],
        ),
        ("env.yaml", "env: Pendulum-v9\n", &["env.yaml:1:", "Pendulum-v0, Pendulum-v1, MountainCarContinuous-v0"]),
        (
            "algo.json",
            "{\"seed\": 1,\n \"algorithm\": \"sax\"}",
            &["algo.json:2:", "unknown variant `sax`", "`ddpg`, `td3`, `sac`, `sac_autotune`"],
        ),
        ("replay.yaml", "replay: per\n", &["replay.yaml:1:", "`uniform`", "`prioritized`"]),
        (
            "invalid.yaml",
            "batch_size: 0\ndiscount: 2\n",
            &["invalid.yaml", "batch_size must be at least 1", "discount must be in [0, 1]"],
        ),
    ];
    for (name, text, expected) in cases {
        std::fs::write(dir.path().join(name), text).unwrap();
        let out = rlsweep(&["run", name], dir.path());
        assert_eq!(out.status.code(), Some(2), "{name}: {}", stderr(&out));
        for e in expected {
            assert!(stderr(&out).contains(e), "{name}: `{e}` missing from:\n{}", stderr(&out));
        }
        assert!(!stderr(&out).contains("panicked"), "{name}");
        assert!(!dir.path().join("reports").exists(), "{name}: nothing is written for bad input");
    }
    let out = rlsweep(&["run", "missing.yaml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("cannot read missing.yaml"));
}

#[test]
fn run_files_value_errors_name_the_line_and_column_of_the_field() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad_runs");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).collect();
    files.retain(|f| f.extension().is_some_and(|e| e == "yaml" || e == "json"));
    files.sort();
    assert!(files.len() >= 6, "only {} bad run files", files.len());
    let out_dir = tempfile::tempdir().unwrap();
    for file in files {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&file).unwrap();
        let expected: Vec<String> = match name.as_str() {
            "replay_min_below_batch.json" => {
                vec![format!("{name}:4:22: replay_min_size (32) must be at least batch_size (64)")]
            }
            // Tabs make it JSON but not YAML: the field's path instead of its place.
            "tab_indented.json" => {
                vec![format!("{name}: at `replay_min_size`: replay_min_size (32) must be at least batch_size (64)")]
            }
            _ => text.lines().filter_map(|l| l.strip_prefix("# expect: ")).map(|e| format!("{name}:{e}")).collect(),
        };
        assert!(!expected.is_empty(), "{name} states no expectation");
        let out = rlsweep(&["run", &name, "--out", &out_dir.path().to_string_lossy()], &dir);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        for e in &expected {
            assert!(err.lines().any(|l| l == e), "{name}: `{e}` missing from:\n{err}");
        }
        assert_eq!(err.lines().filter(|l| l.starts_with(&format!("{name}:"))).count(), expected.len(), "{name}: {err}");
    }
    assert!(std::fs::read_dir(out_dir.path()).unwrap().next().is_none(), "nothing is written for bad input");
}

#[test]
fn run_trains_once_then_reports_the_run_as_complete() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "seed: 2\nepisodes: 2\nepisode_max_len: 20\nrandom_episodes: 1\nbatch_size: 8\nreplay_min_size: 10\n\
                hidden: [8]\ntest: {every_n_episode: 1, n_tests: 2}\n";
    std::fs::write(dir.path().join("spec.yaml"), spec).unwrap();
    let first = rlsweep(&["run", "spec.yaml", "--out", "out"], dir.path());
    assert!(first.status.success(), "{}", stderr(&first));
    let run_dir = String::from_utf8_lossy(&first.stdout).trim().to_owned();
    assert!(dir.path().join(&run_dir).join("run.json").is_file(), "prints the run folder: {run_dir}");
    let episodes = std::fs::read(dir.path().join(&run_dir).join("episodes.csv")).unwrap();

    let second = rlsweep(&["run", "spec.yaml", "--out", "out"], dir.path());
    assert!(second.status.success());
    assert!(stderr(&second).contains("already complete"), "{}", stderr(&second));

    let forced = rlsweep(&["run", "spec.yaml", "--out", "out", "--force"], dir.path());
    assert!(forced.status.success());
    assert_eq!(
        std::fs::read(dir.path().join(&run_dir).join("episodes.csv")).unwrap(),
        episodes,
        "same bytes when redone"
    );
}

#[test]
fn a_failed_run_exits_1_and_keeps_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let spec = "seed: 5\nepisodes: 6\nepisode_max_len: 50\nrandom_episodes: 2\nbatch_size: 16\nreplay_min_size: 60\n\
                hidden: [32, 32]\nactor_lr: 1.0e30\ncritic_lr: 1.0e30\ntest: {every_n_episode: 3, n_tests: 4}\n";
    std::fs::write(dir.path().join("spec.yaml"), spec).unwrap();
    let out = rlsweep(&["run", "spec.yaml", "--out", "out"], dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("failed: non-finite"), "{}", stderr(&out));
    let runs: Vec<_> = std::fs::read_dir(dir.path().join("out/runs")).unwrap().flatten().collect();
    assert_eq!(runs.len(), 1);
    let info = std::fs::read_to_string(runs[0].path().join("run.json")).unwrap();
    assert!(info.contains("\"status\": \"failed\""), "{info}");
}

#[test]
fn on_a_terminal_the_sweep_draws_its_progress_bars_while_it_trains() {
    // A pseudo-terminal from util-linux `script`, as a user at a terminal has.
    let dir = tempfile::tempdir().unwrap();
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.yaml");
    let out = dir.path().join("out");
    let log = dir.path().join("typescript");
    let inner = format!("{} sweep {} --out {} --jobs 2", env!("CARGO_BIN_EXE_rlsweep"), smoke.display(), out.display());
    let status = Command::new("script")
        .args(["-qfec", &inner])
        .arg(&log)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .status()
        .expect("util-linux `script` runs");
    let typescript = String::from_utf8_lossy(&std::fs::read(&log).unwrap()).into_owned();
    assert!(status.success(), "{typescript}");
    // The main bar (expected work done, in percent) is redrawn as episodes finish.
    let frames: std::collections::BTreeSet<u64> =
        typescript.split("%  ").filter_map(|before| before.rsplit(' ').next()?.parse().ok()).collect();
    assert!(frames.len() >= 5, "too few progress frames {frames:?}:\n{typescript}");
    assert!(frames.iter().any(|&n| n > 0 && n < 100), "no frame mid-sweep: {frames:?}");
    assert!(typescript.contains("/16 runs"), "no run count");
    assert!(typescript.contains("ETA"), "no ETA shown");
    assert!(typescript.contains(" seed "), "no per-worker line");
    assert!(out.join("runs").read_dir().unwrap().count() >= 16, "every run is stored");
}

#[test]
fn in_a_pipe_each_run_is_a_line_written_when_it_happens() {
    use std::io::BufRead;
    use std::time::Instant;
    let dir = tempfile::tempdir().unwrap();
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.yaml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["sweep", smoke.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(dir.path().join("out"))
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut lines = Vec::new();
    for line in std::io::BufReader::new(child.stderr.take().unwrap()).lines() {
        lines.push((started.elapsed(), line.unwrap()));
    }
    assert!(child.wait().unwrap().success());
    let end = started.elapsed();
    let first_done = lines.iter().find(|(_, l)| l.contains("[1/16]")).expect("a line per finished run");
    let last_done = lines.iter().find(|(_, l)| l.contains("[16/16]")).expect("the last run's line");
    assert_eq!(lines.iter().filter(|(_, l)| l.contains(": starting ")).count(), 16, "a line per started run");
    // Two workers, 16 runs of ≈ 0.5–2 s: the first run's line comes long before the last's, not all at the end.
    assert!(
        last_done.0 - first_done.0 > (end / 2),
        "lines were not streamed: first at {:?}, last at {:?}, exit at {end:?}",
        first_done.0,
        last_done.0
    );
    assert!(!lines.iter().any(|(_, l)| l.contains('\u{1b}')), "no terminal escapes in a pipe");
    // The binary alone (no xtask) ends with the report written, as its help says.
    let out = dir.path().join("out");
    assert!(lines.last().is_some_and(|(_, l)| l.contains("rlsweep: report of 16 complete runs")), "{lines:?}");
    for written in ["index.html", "manifest.json", "summary/final_stats.csv", "figures/test_return_all.png"] {
        assert!(out.join(written).is_file(), "`rlsweep sweep` wrote no {written}");
    }
}

#[test]
fn plan_into_a_pipe_closed_early_ends_quietly() {
    // `rlsweep plan sweeps/pendulum.yaml | head -3`: 120 lines into a pipe whose reader is gone.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["plan", "sweeps/pendulum.yaml", "--out", "target/nonexistent-plan-out"])
        .current_dir(root)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.is_empty(), "nothing on stderr: {err}");
}
