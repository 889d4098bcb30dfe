//! Program runs: the user's own command as the runs of a sweep.
//!
//! The strongest check is the twin of examples/ddpg.yaml: the same runs
//! trained by `rlsweep run` as an external program must give the same report.
//! The TensorBoard reader is checked against files written by an independent
//! encoder (`prost` messages from tensorflow's event.proto, the `crc` crate's
//! CRC-32C), and, when Python has torch, gymnasium and tensorboard, against
//! the files `torch.utils.tensorboard` writes.

use crate::common;

use common::tfrecord::{record, Event, Summary, TensorProto, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rlsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsweep")).args(args).output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
}

/// (configuration, seed) → (run id, configuration key), from final_returns.csv.
fn ids(out: &Path) -> BTreeMap<(String, String), (String, String)> {
    let finals = std::fs::read_to_string(out.join("summary/final_returns.csv")).unwrap();
    finals
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            ((c[2].to_owned(), c[3].to_owned()), (c[0].to_owned(), c[1].to_owned()))
        })
        .collect()
}

#[test]
fn rlsweep_as_a_program_gives_the_built_in_report_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let (builtin, program) = (tmp.path().join("builtin"), tmp.path().join("program"));
    for (file, out) in [("ddpg.yaml", &builtin), ("ddpg-as-program.yaml", &program)] {
        let o = rlsweep(&["sweep", s(&examples().join(file)), "--out", s(out), "--jobs", "2"]);
        assert!(o.status.success(), "{file}: {}", text(&o));
        let o = rlsweep(&["report", s(out)]);
        assert!(o.status.success(), "{file}: {}", text(&o));
    }
    // The same runs: per (configuration, seed), the program's normalised CSVs
    // hold the built-in run's tests.csv exactly and its episodes.csv columns.
    let (a, b) = (ids(&builtin), ids(&program));
    assert_eq!(a.len(), 6);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    let mut rename: Vec<(String, String)> = vec![("ddpg-twin-program".into(), "ddpg-twin".into())];
    for (run, (id_a, key_a)) in &a {
        let (id_b, key_b) = &b[run];
        assert_ne!(id_a, id_b, "a program run is a run of its own");
        rename.push((id_b.clone(), id_a.clone()));
        rename.push((key_b.clone(), key_a.clone()));
        let read = |out: &Path, id: &str, f: &str| std::fs::read_to_string(out.join("runs").join(id).join(f)).unwrap();
        assert_eq!(read(&builtin, id_a, "tests.csv"), read(&program, id_b, "tests.csv"), "{run:?}");
        let four = |csv: String| -> Vec<String> {
            csv.lines().map(|l| l.split(',').take(4).collect::<Vec<_>>().join(",")).collect()
        };
        assert_eq!(four(read(&builtin, id_a, "episodes.csv")), four(read(&program, id_b, "episodes.csv")));
        assert!(read(&program, id_b, "program.log").contains("episode   12/12"), "the program's output is kept");
        assert!(read(&program, id_b, "work/spec.yaml").contains("actor_lr: "), "and its working folder");
    }
    // The report: every summary CSV and every figure is the built-in one's,
    // byte for byte, once run ids and configuration keys are renamed (they are
    // content addresses of different runs, so they must differ).
    let renamed = |bytes: Vec<u8>| -> String {
        let mut t = String::from_utf8(bytes).unwrap();
        for (from, to) in &rename {
            t = t.replace(from.as_str(), to);
        }
        t
    };
    let mut compared = 0;
    for folder in ["summary", "figures"] {
        for entry in std::fs::read_dir(builtin.join(folder)).unwrap().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name == "durations.csv" || name.ends_with(".png") {
                continue; // wall-clock times; PNGs are the SVGs rasterised
            }
            let ours = String::from_utf8(std::fs::read(entry.path()).unwrap()).unwrap();
            let theirs = renamed(std::fs::read(program.join(folder).join(&name)).unwrap());
            assert!(
                ours == theirs,
                "{folder}/{name} differs once ids and keys are renamed (rows sorted by configuration key: if the \
                 examples changed, their keys may sort in another order)\n--- built in:\n{ours}\n--- program:\n{theirs}"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 21, "9 summary CSVs and 12 figures");
    // A deterministic program reproduces under verify.
    let o = rlsweep(&["verify", s(&program), "--sample", "1"]);
    assert!(o.status.success() && text(&o).contains("1 of 1 re-run(s) reproduced"), "{}", text(&o));
}

/// A sweep folder with `sweep.yaml` written into it, and its path.
fn sweep_file(dir: &Path, yaml: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("sweep.yaml");
    std::fs::write(&path, yaml).unwrap();
    path
}

#[test]
fn failures_timeouts_and_a_second_start_behave_as_for_built_in_runs() {
    let tmp = tempfile::tempdir().unwrap();
    // seed 0 logs two episodes and exits 3; seed 1 sleeps past its timeout; seed 2 completes.
    let file = sweep_file(
        tmp.path(),
        r#"
name: behaviour
seeds: 3
program:
  command:
    - sh
    - -c
    - |
      printf '{{"episode": 1, "r": -5}}\n{{"episode": 2, "r": -4}}\n' > m.jsonl
      echo "seed {seed} in $RLSWEEP_RUN_DIR"
      if [ {seed} = 0 ]; then echo "CUDA out of memory" >&2; exit 3; fi
      if [ {seed} = 1 ]; then exec sleep 30; fi
      echo '{{"episode": 3, "r": -3, "eval": -2}}' >> m.jsonl
  metrics: {format: jsonl, path: m.jsonl, x: episode, episode_return: r, test_return: eval}
  timeout: 2s
"#,
    );
    let out = tmp.path().join("out");
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out), "--jobs", "3"]);
    assert_eq!(o.status.code(), Some(1), "failed runs exit 1: {}", text(&o));
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let id = |seed: usize| plan["runs"][seed]["id"].as_str().unwrap().to_owned();
    let run = |seed: usize, f: &str| std::fs::read_to_string(out.join("runs").join(id(seed)).join(f)).unwrap();
    let info = |seed: usize| -> serde_json::Value { serde_json::from_str(&run(seed, "run.json")).unwrap() };

    assert_eq!(info(0)["status"], "failed");
    let reason = info(0)["reason"].as_str().unwrap().to_owned();
    assert!(reason.starts_with("the program exited with status 3"), "{reason}");
    assert!(reason.contains("CUDA out of memory"), "the log's tail is in the reason: {reason}");
    assert_eq!(run(0, "episodes.csv"), "episode,steps,return,running_mean_100\n1,0,-5,-5\n2,0,-4,-4.5\n", "kept");
    assert!(run(0, "program.log").contains(&format!("seed 0 in {}", out.join("runs").display())), "RLSWEEP_RUN_DIR");

    assert_eq!(info(1)["status"], "failed");
    assert!(info(1)["reason"].as_str().unwrap().starts_with("timed out after 2s"), "{}", info(1));
    assert!(info(1)["duration_s"].as_f64().unwrap() < 15.0, "killed at its timeout, not after the sleep");

    assert_eq!(info(2)["status"], "completed");
    assert_eq!(run(2, "tests.csv"), "episode,mean,std,min,max,mean_steps\n3,-2,NaN,NaN,NaN,NaN\n");

    // The completed run is not redone; the failed ones are tried again.
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out), "--jobs", "3"]);
    assert!(text(&o).contains("1 run(s) already complete, 2 to run"), "{}", text(&o));
    let o = rlsweep(&["report", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let finals = std::fs::read_to_string(out.join("summary/final_returns.csv")).unwrap();
    assert!(finals.contains(&format!("{},", id(2))) && finals.contains(",completed,-2,-2\n"), "{finals}");
}

#[test]
fn a_killed_sweep_keeps_its_finished_runs_and_stops_its_programs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(
        tmp.path(),
        r#"
name: killed
seeds: 3
program:
  command:
    - sh
    - -c
    - |
      echo "episode,r" > m.csv; echo "1,{seed}" >> m.csv
      if [ {seed} != 0 ]; then sleep 61.23; fi
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
"#,
    );
    let out = tmp.path().join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["sweep", s(&file), "--out", s(&out), "--jobs", "2"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    let done = |out: &Path| {
        std::fs::read_dir(out.join("runs")).map_or(0, |d| {
            d.flatten()
                .filter(|e| !e.file_name().to_string_lossy().contains('.') && e.path().join("run.json").exists())
                .count()
        })
    };
    while done(&out) < 1 {
        assert!(std::time::Instant::now() < deadline, "seed 0 never finished");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    // SAFETY: a signal to the child we spawned.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let started = std::time::Instant::now();
    let status = child.wait().unwrap();
    assert!(started.elapsed().as_secs() < 20, "the programs in flight were stopped");
    assert_eq!(status.code(), Some(75), "stopped, to be continued");
    assert_eq!(done(&out), 1, "the finished run is kept");
    // A duration no other program on the machine is likely to sleep for.
    let o = Command::new("pgrep").args(["-f", "sleep 61.23"]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).trim().is_empty(), "no program left running");
    let o = rlsweep(&["status", s(&out)]);
    assert!(text(&o).contains("1 done"), "{}", text(&o));
}

#[test]
fn verify_says_where_a_nondeterministic_program_differs() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(
        tmp.path(),
        r#"
name: noisy
program:
  command: [sh, -c, "echo episode,r > m.csv; echo 1,-1 >> m.csv; echo 2,$(od -An -N4 -tu4 /dev/urandom) >> m.csv"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
"#,
    );
    let out = tmp.path().join("out");
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["verify", s(&out), "--sample", "all"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let said = text(&o);
    assert!(said.contains("differs") && said.contains("episodes.csv") && said.contains("line 3"), "{said}");
    // Its statistics still work.
    assert!(rlsweep(&["report", s(&out)]).status.success());
}

/// The run ids of a sweep file, in plan order, with each run's resolved program.
fn planned(file: &Path) -> Vec<(String, serde_json::Value)> {
    let sweep = rlsweep::spec::sweep::load_sweep(file).unwrap();
    sweep.runs.iter().map(|r| (r.id.clone(), serde_json::to_value(&r.spec.program).unwrap())).collect()
}

#[test]
fn run_ids_follow_the_script_and_the_parameters_not_the_yaml_text_or_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let yaml = "name: ids\nseeds: 2\ngrid:\n  lr: [0.1, 0.2]\noverrides:\n  - match: {lr: 0.2}\n    set: {extra: x}\nprogram:\n  command: [./train.sh, \"{lr}\"]\n  inputs: [train.sh]\n  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}\n";
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let file = sweep_file(&a, yaml);
    std::fs::write(a.join("train.sh"), "#!/bin/sh\necho episode,r > m.csv; echo 1,$1 >> m.csv\n").unwrap();
    let first = planned(&file);
    assert_eq!(first.len(), 4);
    assert_eq!(
        first[2].1["params"],
        serde_json::json!({"extra": "x", "lr": 0.2}),
        "the override's value is a parameter"
    );
    assert_eq!(first[0].1["params"], serde_json::json!({"lr": 0.1}));
    // A comment and other key order in the YAML: the same runs.
    std::fs::write(&file, format!("# a comment\n{}", yaml.replace("seeds: 2\n", "") + "seeds: 2\n")).unwrap();
    assert_eq!(planned(&file).iter().map(|r| &r.0).collect::<Vec<_>>(), first.iter().map(|r| &r.0).collect::<Vec<_>>());
    // The project moved to another folder: the same runs.
    let moved = sweep_file(&b, yaml);
    std::fs::copy(a.join("train.sh"), b.join("train.sh")).unwrap();
    assert_eq!(planned(&moved)[0].0, first[0].0);
    // The script edited: new runs, all of them.
    std::fs::write(a.join("train.sh"), "#!/bin/sh\necho episode,r > m.csv; echo 1,-$1 >> m.csv\n").unwrap();
    let edited = planned(&file);
    assert!(edited.iter().zip(&first).all(|(e, f)| e.0 != f.0), "editing the script makes new runs");
    // And the edited script really runs (copied into the working folder, its mode kept).
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(a.join("train.sh"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let o = rlsweep(&["sweep", s(&file), "--out", s(&a.join("out"))]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["report", s(&a.join("out"))]);
    assert!(o.status.success(), "{}", text(&o));
    let finals = std::fs::read_to_string(a.join("out/summary/final_returns.csv")).unwrap();
    assert!(finals.contains(",lr=0.2,1,completed,-0.2,-0.2"), "{finals}");
}

#[test]
fn rlsweep_run_trains_one_program_run_and_shows_what_it_has_logged() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(
        tmp.path(),
        "name: one\nprogram:\n  command: [sh, -c, \"echo episode,r > m.csv; echo 1,-3 >> m.csv; echo 2,-2.5 >> m.csv\"]\n  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}\n",
    );
    let out = tmp.path().join("out");
    let plan: serde_json::Value = {
        let o = rlsweep(&["sweep", s(&file), "--out", s(&out)]);
        assert!(o.status.success(), "{}", text(&o));
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap()
    };
    let id = plan["runs"][0]["id"].as_str().unwrap();
    let o = rlsweep(&["run", s(&file), "--run", &id[..12], "--out", s(&out), "--force"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains(&format!("run {id}: one seed 0")), "{}", text(&o));
    assert!(text(&o).contains("episode    2  return      -2.50"), "the episodes logged are shown: {}", text(&o));
}

#[test]
fn a_program_sweep_normalises_scores_by_its_own_environment_names() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(
        tmp.path(),
        r#"
name: envs
seeds: 2
grid:
  env: [Hopper-v5, Walker2d-v5]
program:
  command: [sh, -c, "echo episode,r > m.csv; echo 1,{seed}00 >> m.csv"]
  metrics: {format: csv, path: m.csv, x: episode, episode_return: r}
report:
  final_return: {last_tests: 1}
  normalize: {Hopper-v5: {min: 0, max: 200}, Walker2d-v5: {min: 0, max: 100}}
"#,
    );
    let out = tmp.path().join("out");
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(rlsweep(&["report", s(&out)]).status.success());
    // Seeds 0 and 1 score 0 and 100: normalised 0, 0.5 on Hopper and 0, 1 on Walker2d, pooled into
    // one group whose median and mean of the per-environment means are (0.25 + 0.5) / 2.
    let agg = std::fs::read_to_string(out.join("summary/final_aggregates.csv")).unwrap();
    let row: Vec<&str> = agg.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[..5], ["all environments", "Hopper-v5 Walker2d-v5", "4", "true", "0.375"], "{agg}");
    assert_eq!(row[10], "0.375", "{agg}");
}

fn scalar(step: i64, tag: &str, simple: Option<f32>, tensor: Option<TensorProto>) -> Event {
    let value = Value { tag: tag.into(), simple_value: simple, tensor };
    Event { wall_time: 1.0e9, step, file_version: None, summary: Some(Summary { value: vec![value] }) }
}

#[test]
fn tensorboard_files_are_read_in_both_scalar_forms_and_damage_is_survived() {
    let mut bytes = Vec::new();
    record(&mut bytes, &Event { wall_time: 1.0e9, step: 0, file_version: Some("brain.Event:2".into()), summary: None });
    record(&mut bytes, &scalar(199, "charts/episodic_return", Some(-1500.5), None));
    // TensorFlow 2's form: a scalar tensor, as float_val, as double_val and as raw tensor_content.
    let t = |dtype, content: Vec<u8>, f: Vec<f32>, d: Vec<f64>| TensorProto {
        dtype,
        tensor_content: content,
        float_val: f,
        double_val: d,
    };
    record(&mut bytes, &scalar(399, "charts/episodic_return", None, Some(t(1, vec![], vec![-1200.25], vec![]))));
    record(&mut bytes, &scalar(599, "charts/episodic_return", None, Some(t(2, vec![], vec![], vec![-900.125]))));
    record(
        &mut bytes,
        &scalar(650, "eval/return", None, Some(t(2, (-700.5f64).to_le_bytes().to_vec(), vec![], vec![]))),
    );
    record(&mut bytes, &scalar(650, "losses/qf_loss", Some(3.0), None));
    // A record whose data was damaged: skipped, the rest read.
    record(&mut bytes, &scalar(799, "charts/episodic_return", Some(-1.0), None));
    let last = bytes.len() - 5;
    bytes[last] ^= 0xff;
    record(&mut bytes, &scalar(999, "charts/episodic_return", Some(-300.0), None));
    // A last record cut short, as a killed program leaves it.
    let mut cut = Vec::new();
    record(&mut cut, &scalar(1199, "charts/episodic_return", Some(-200.0), None));
    bytes.extend_from_slice(&cut[..cut.len() - 6]);

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("events.out.tfevents.1.test");
    std::fs::write(&path, &bytes).unwrap();
    let mut points = rlsweep::program::normalise::Points::default();
    let wanted = [("episode_return", "charts/episodic_return"), ("test_return", "eval/return")];
    rlsweep::program::tfevents::read(&path, &wanted, &mut points).unwrap();
    assert_eq!(points.get("episode_return"), [(199.0, -1500.5), (399.0, -1200.25), (599.0, -900.125), (999.0, -300.0)]);
    assert_eq!(points.get("test_return"), [(650.0, -700.5)]);
    let notes = points.notes.join("\n");
    assert!(notes.contains("cut short") && notes.contains("1 record(s) fail their data CRC"), "{notes}");

    // Through a sweep: the damaged file makes the run failed with the reason, its episodes kept.
    let file = sweep_file(
        dir.path(),
        "name: tb\nprogram:\n  command: [sh, -c, \"mkdir -p runs/a && cp events.bin runs/a/events.out.tfevents.1.x\"]\n  inputs: [events.bin]\n  metrics: {format: tensorboard, path: \"runs/**/events.out.tfevents.*\", x: global_step, episode_return: charts/episodic_return, test_return: eval/return}\n",
    );
    std::fs::write(dir.path().join("events.bin"), &bytes).unwrap();
    let out = dir.path().join("out");
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let runs: Vec<PathBuf> = std::fs::read_dir(out.join("runs")).unwrap().flatten().map(|e| e.path()).collect();
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(runs[0].join("run.json")).unwrap()).unwrap();
    assert!(info["reason"].as_str().unwrap().contains("fail their data CRC"), "{info}");
    let log = std::fs::read_to_string(runs[0].join("program.log")).unwrap();
    assert!(log.contains("rlsweep: ") && log.contains("its last record is cut short"), "recorded with the run: {log}");
    let episodes = std::fs::read_to_string(runs[0].join("episodes.csv")).unwrap();
    assert_eq!(
        episodes,
        "episode,steps,return,running_mean_100\n1,199,-1500.5,-1500.5\n2,200,-1200.25,-1350.375\n3,200,-900.125,-1200.2916666666667\n4,400,-300,-975.21875\n"
    );
    assert_eq!(
        std::fs::read_to_string(runs[0].join("tests.csv")).unwrap().lines().nth(1),
        Some("3,-700.5,NaN,NaN,NaN,NaN")
    );
}

/// Python with torch, gymnasium and tensorboard on PATH as `python`, or why not.
fn python_with_torch() -> Result<(), String> {
    let o = Command::new("python")
        .args(["-c", "import torch, gymnasium, torch.utils.tensorboard"])
        .output()
        .map_err(|e| format!("no `python` on PATH ({e})"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`python` cannot import torch, gymnasium and tensorboard: {}",
            String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("")
        ))
    }
}

#[test]
fn the_cleanrl_style_example_runs_when_python_has_torch() {
    if let Err(why) = python_with_torch() {
        eprintln!("skipped: {why} (install them, e.g. `pip install torch gymnasium tensorboard`, to run this test)");
        return;
    }
    // The example, shortened: 2 seeds, 1,500 steps (learning from step 1,000).
    let tmp = tempfile::tempdir().unwrap();
    let example = std::fs::read_to_string(examples().join("cleanrl-sac.yaml")).unwrap();
    let short = example.replace("seeds: 3", "seeds: 2").replace("total_timesteps: 10000", "total_timesteps: 1500");
    assert_ne!(short, example);
    std::fs::copy(examples().join("sac_continuous_action.py"), tmp.path().join("sac_continuous_action.py")).unwrap();
    let file = sweep_file(tmp.path(), &short.replace("step_grid: 500", "step_grid: 100"));
    let out = tmp.path().join("out");
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["report", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let bands = std::fs::read_to_string(out.join("summary/episodes_return.csv")).unwrap();
    assert!(bands.starts_with("config_key,config,step,n,mean"), "{bands}");
    assert!(
        bands.lines().any(|l| l.contains(",1300,2,")),
        "both seeds on the grid at step 1,300 (the last episode ends at 1,399):\n{bands}"
    );
    let stats = std::fs::read_to_string(out.join("summary/final_stats.csv")).unwrap();
    assert_eq!(stats.lines().filter(|l| l.contains(",2,0,")).count(), 2, "2 configurations × 2 runs: {stats}");
    let comparisons = std::fs::read_to_string(out.join("summary/comparisons.csv")).unwrap();
    assert_eq!(comparisons.lines().count(), 3, "{comparisons}");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("environment steps"), "the figures plot against steps");
    let o = rlsweep(&["sweep", s(&file), "--out", s(&out)]);
    assert!(text(&o).contains("0 run(s) completed now, 4 already complete"), "{}", text(&o));
}
