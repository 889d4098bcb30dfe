//! The Slurm backend against a real slurmctld + slurmd (`cargo xtask test`
//! starts a one-node cluster on 127.0.0.1 and sets SLURM_CONF; without one
//! the scenarios say so and pass, unless RLSWEEP_REQUIRE_SLURM is set).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// Every scenario, one after another on the one node, in a single test, so
/// that the other test thread runs the rest of the suite meanwhile — with one
/// test a scenario, both threads held scenarios and one of them waited for the
/// node. (The tests run in name order: `cluster::` starts among the first.)
#[test]
fn every_scenario_in_turn_on_one_node() {
    macro_rules! in_turn {
        ($($scenario:ident),* $(,)?) => {$({
            let start = Instant::now();
            $scenario();
            eprintln!("cluster: {} ok in {:.1} s", stringify!($scenario), start.elapsed().as_secs_f64());
        })*};
    }
    in_turn!(
        slurm_errors_are_one_paragraph_and_exit_2,
        a_run_longer_than_its_time_limit_completes_through_requeues_with_the_same_bytes,
        the_smoke_sweep_through_slurm_is_byte_identical_to_the_local_backend,
        a_program_sweep_through_slurm_gives_the_local_report,
        a_cancelled_task_is_resubmitted_alone_and_the_sweep_ends_byte_identical,
        a_failing_task_is_reported_failed_and_the_rest_complete,
        a_search_through_slurm_runs_each_rung_as_an_array_and_decides_as_the_local_backend,
    );
}

fn slurm_here() -> bool {
    let up = std::env::var_os("SLURM_CONF").is_some()
        && Command::new("sinfo").arg("--noheader").output().is_ok_and(|o| o.status.success());
    if !up {
        assert!(
            std::env::var_os("RLSWEEP_REQUIRE_SLURM").is_none(),
            "RLSWEEP_REQUIRE_SLURM is set but no Slurm answers"
        );
        eprintln!(
            "skipped: no Slurm cluster (run `cargo xtask test`, or `cargo xtask slurm up` and export SLURM_CONF)"
        );
    }
    up
}

fn rlsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsweep")).args(args).output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every run's CSVs, by run id.
/// The CSVs of the complete runs (renamed run folders: a run being written
/// lives in `<id>.partial.<host>-<pid>/`, with its run.json before the rename).
fn csvs(out: &Path) -> BTreeMap<String, (Vec<u8>, Vec<u8>)> {
    std::fs::read_dir(out.join("runs"))
        .unwrap()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().contains('.') && e.path().join("run.json").exists())
        .map(|e| {
            let d = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, (std::fs::read(d.join("episodes.csv")).unwrap(), std::fs::read(d.join("tests.csv")).unwrap()))
        })
        .collect()
}

/// Every task log of a Slurm sweep folder, concatenated.
fn task_logs(out: &Path) -> String {
    std::fs::read_dir(out.join("slurm"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "log"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap())
        .collect()
}

fn wait_until(what: &str, seconds: u64, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(seconds);
    while !done() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn queue(job: &str, states: &str) -> Vec<String> {
    let o = Command::new("squeue")
        .args(["--noheader", "--array", "--jobs", job, "--states", states, "--format=%i"])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout).lines().map(|l| l.trim().to_owned()).filter(|l| !l.is_empty()).collect()
}

fn the_smoke_sweep_through_slurm_is_byte_identical_to_the_local_backend() {
    if !slurm_here() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let smoke = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/smoke.yaml");

    // --dry-run: the scripts, stored in the folder, and nothing submitted. The
    // test cluster's MaxArraySize is 10: 16 runs go out as two arrays.
    let dry = tmp.path().join("dry");
    let o = rlsweep(&["sweep", s(&smoke), "--backend", "slurm", "--out", s(&dry), "--dry-run", "--max-parallel", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let printed = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text(&o).contains("16 runs exceed MaxArraySize 10: 2 job arrays"), "{}", text(&o));
    let mut stored: Vec<PathBuf> = std::fs::read_dir(dry.join("slurm")).unwrap().flatten().map(|e| e.path()).collect();
    stored.sort();
    assert_eq!(stored.len(), 2, "{stored:?}");
    let scripts: Vec<String> = stored.iter().map(|p| std::fs::read_to_string(p).unwrap()).collect();
    assert!(scripts[0].contains("#SBATCH --array=0-9%2\n") && scripts[1].contains("#SBATCH --array=0-5%2\n"));
    assert!(scripts[1].contains("# Array index + 10 = the run's position"), "{}", scripts[1]);
    for (path, script) in stored.iter().zip(&scripts) {
        assert!(printed.contains(&format!("# ---- {}\n{script}", path.display())), "printed as stored");
    }
    assert!(!dry.join("runs").read_dir().unwrap().any(|_| true), "no run trained");

    let (local, slurm) = (tmp.path().join("local"), tmp.path().join("slurm"));
    let o = rlsweep(&["sweep", s(&smoke), "--out", s(&local), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["sweep", s(&smoke), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(text(&o).matches("submitted Slurm job array").count(), 2, "{}", text(&o));
    assert!(slurm.join("index.html").exists(), "the report follows the array");
    let (a, b) = (csvs(&local), csvs(&slurm));
    assert_eq!(a.len(), 16);
    assert!(a == b, "the Slurm backend's CSVs differ from the local backend's");
    // Nothing missing: submitting again submits nothing.
    let o = rlsweep(&["sweep", s(&smoke), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success() && text(&o).contains("every run of smoke is complete"), "{}", text(&o));
}

fn a_program_sweep_through_slurm_gives_the_local_report() {
    if !slurm_here() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/ddpg-as-program.yaml");
    let (local, slurm) = (tmp.path().join("local"), tmp.path().join("slurm"));
    let o = rlsweep(&["sweep", s(&file), "--out", s(&local), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["report", s(&local)]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(slurm.join("index.html").exists(), "the report follows the array");
    let (a, b) = (csvs(&local), csvs(&slurm));
    assert_eq!(a.len(), 6);
    assert!(a == b, "the program runs' CSVs differ between the backends");
    for entry in std::fs::read_dir(local.join("summary")).unwrap().flatten() {
        let name = entry.file_name();
        if name != "durations.csv" {
            let theirs = std::fs::read(slurm.join("summary").join(&name)).unwrap();
            assert!(std::fs::read(entry.path()).unwrap() == theirs, "summary/{name:?} differs");
        }
    }
    for id in b.keys() {
        let log = std::fs::read_to_string(slurm.join("runs").join(id).join("program.log")).unwrap();
        assert!(log.contains("episode   12/12"), "each task ran the program: {log}");
    }
}

const TINY: &str = "name: tiny\nseeds: 4\nparams:\n  episodes: 12\n  episode_max_len: 200\n  random_episodes: 1\n  batch_size: 32\n  replay_min_size: 200\n  hidden: [32, 32]\n  test: {every_n_episode: 6, n_tests: 2}\n";

fn a_cancelled_task_is_resubmitted_alone_and_the_sweep_ends_byte_identical() {
    if !slurm_here() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("tiny.yaml");
    // Runs of several seconds, so that the cancel lands while the first one trains.
    std::fs::write(&file, TINY.replace("  episodes: 12\n", "  episodes: 60\n")).unwrap();
    let (local, slurm) = (tmp.path().join("local"), tmp.path().join("slurm"));
    let o = rlsweep(&["sweep", s(&file), "--out", s(&local), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));

    // One task at a time; cancel the first one as soon as it trains.
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm), "--no-wait", "--max-parallel", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let job = String::from_utf8_lossy(&o.stdout).trim().to_owned();
    assert!(job.parse::<u64>().is_ok(), "--no-wait prints the job id: {job:?}");
    let mut running = Vec::new();
    wait_until("a running task", 60, || {
        running = queue(&job, "RUNNING");
        !running.is_empty()
    });
    // `runs/<id>.partial/` marks a run in training (store::begin_run).
    wait_until("the task to start training", 60, || {
        slurm
            .join("runs")
            .read_dir()
            .is_ok_and(|mut d| d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".partial"))))
    });
    let cancelled = running[0].clone();
    assert!(Command::new("scancel").arg(&cancelled).status().unwrap().success());
    wait_until("the array to end", 120, || queue(&job, "PENDING,RUNNING,COMPLETING,CONFIGURING,SUSPENDED").is_empty());
    let done = csvs(&slurm);
    assert_eq!(done.len(), 3, "the cancelled run is not complete; the others are");
    let status = text(&rlsweep(&["status", s(&slurm)]));
    // scancel's SIGTERM made the run checkpoint at the end of its episode.
    assert!(status.contains("3 done") && status.contains("1 abandoned"), "{status}");
    assert!(status.contains("abandoned (checkpoint after episode"), "{status}");

    // The same command again submits exactly the missing run and ends identical.
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains(": 1 run(s), script"), "{}", text(&o));
    let log = task_logs(&slurm);
    assert!(log.contains("resuming run"), "the resubmitted task resumed from the checkpoint:\n{log}");
    assert!(csvs(&local) == csvs(&slurm), "resubmitted sweep differs from the local one");
}

fn a_failing_task_is_reported_failed_and_the_rest_complete() {
    if !slurm_here() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("diverge.yaml");
    // A critic learning rate of 1e30 makes the losses non-finite: that run fails.
    std::fs::write(&file, TINY.replace("seeds: 4", "seeds: 1\ngrid:\n  critic_lr: [1e-3, 1e30, 2e-3]")).unwrap();
    let out = tmp.path().join("out");
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("failed: non-finite"), "{}", text(&o));
    let status = text(&rlsweep(&["status", s(&out)]));
    assert!(status.contains("2 done, 1 failed"), "{status}");
    assert!(out.join("index.html").exists(), "reported anyway");
}

fn slurm_errors_are_one_paragraph_and_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("tiny.yaml");
    std::fs::write(&file, TINY).unwrap();
    // No sbatch on PATH.
    let o = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["sweep", s(&file), "--backend", "slurm", "--out", s(&tmp.path().join("a"))])
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("`sbatch` is not on PATH"), "{}", text(&o));
    // An output folder that cannot be written.
    let blocked: PathBuf = tmp.path().join("file");
    std::fs::write(&blocked, "").unwrap();
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&blocked.join("out"))]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("not writable"), "{}", text(&o));
    if !slurm_here() {
        return;
    }
    // sbatch rejecting the job: a partition that does not exist.
    let o =
        rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&tmp.path().join("b")), "--partition", "nope"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("sbatch rejected the job array") && text(&o).contains("partition"), "{}", text(&o));
}

/// A run of MountainCar length (≈ 5 min of training on the slower of
/// BENCHMARKS.md's two machines, ≈ 3.5 by their speed ratio on the faster:
/// the 1-minute limit below is a third of it or less; batch 100, 256 × 256,
/// prioritized replay) but of fixed work: Pendulum never ends an episode
/// early, so the run's length does not depend on its trajectory, which MKL
/// makes differ between CPUs. A MountainCar run that keeps reaching the goal,
/// or never does, takes from minutes to a quarter hour.
const LONG: &str = "name: long\nseeds: 1\nparams:\n  replay: prioritized\n  episodes: 750\n  episode_max_len: 200\n  \
batch_size: 100\n  replay_min_size: 1000\n  test: {every_n_episode: 50, n_tests: 10}\n  \
checkpoint: {every_n_episodes: 10}\n";

fn a_run_longer_than_its_time_limit_completes_through_requeues_with_the_same_bytes() {
    if !slurm_here() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("long.yaml");
    std::fs::write(&file, LONG).unwrap();
    let (local, slurm) = (tmp.path().join("local"), tmp.path().join("slurm"));
    // The uninterrupted run trains on the other core meanwhile.
    let reference = {
        let (file, local) = (file.clone(), local.clone());
        std::thread::spawn(move || rlsweep(&["sweep", s(&file), "--out", s(&local), "--jobs", "1"]))
    };
    // A 1-minute limit, the warning 2 s before it: Slurm, checking limits every
    // 30 s, sends it once the end is within 32 s — 28–58 s into each slot —
    // and ends the task at its first check after the limit, ≥ 30 s later.
    let o =
        rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm), "--time", "1", "--signal-before", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o_local = reference.join().unwrap();
    assert!(o_local.status.success(), "{}", text(&o_local));
    let logs = task_logs(&slurm);
    let requeues = logs.matches("requeued Slurm task").count();
    assert!(requeues >= 2, "the run needed at least three slots of one minute ({requeues} requeues):\n{logs}");
    assert!(logs.matches("resuming run").count() >= requeues, "each requeued task resumed:\n{logs}");
    let duration = |out: &Path| -> f64 {
        let id = csvs(out).into_keys().next().unwrap();
        let info: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("runs").join(id).join("run.json")).unwrap())
                .unwrap();
        info["duration_s"].as_f64().unwrap()
    };
    eprintln!(
        "time-limited run: {requeues} requeues; uninterrupted run {:.0} s against a 60 s limit",
        duration(&local)
    );
    assert!(csvs(&local) == csvs(&slurm), "the requeued run's CSVs differ from the uninterrupted run's");
}

fn a_search_through_slurm_runs_each_rung_as_an_array_and_decides_as_the_local_backend() {
    if !slurm_here() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("search.yaml");
    std::fs::write(
        &file,
        "
name: slurm-search
env: Pendulum-v0
grid:
  algorithm: [ddpg, sac]
params:
  episode_max_len: 40
  random_episodes: 2
  replay_min_size: 80
  hidden: [16, 16]
  test: {every_n_episode: 2, n_tests: 2}
search:
  space:
    lr: {log_uniform: [1e-4, 1e-2], set: [actor_lr, critic_lr]}
  configurations: 2
  tuning_seeds: 2
  objective: area
  scheduler: {min_episodes: 4, max_episodes: 8, eta: 2}
  final: {top: 1, seeds: 2}
",
    )
    .unwrap();
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--no-wait", "--out", s(&tmp.path().join("x"))]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("drop --no-wait"), "{}", text(&o));
    let (local, slurm) = (tmp.path().join("local"), tmp.path().join("slurm"));
    let o = rlsweep(&["sweep", s(&file), "--out", s(&local), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success(), "{}", text(&o));
    // Rungs of 4 and 8 episodes, then the held-out runs: three submissions, one after the other
    // (`slurm-search-N.sbatch`, or `-N-K` where a submission's indices pass the test cluster's MaxArraySize 10).
    let submissions: BTreeSet<String> = std::fs::read_dir(slurm.join("slurm"))
        .unwrap()
        .flatten()
        .filter_map(|e| e.file_name().to_string_lossy().strip_suffix(".sbatch")?.split('-').nth(2).map(str::to_owned))
        .collect();
    assert_eq!(submissions.len(), 3, "{submissions:?}: {}", text(&o));
    let record = |out: &Path| -> rlsweep::search::driver::Record {
        serde_json::from_str(&std::fs::read_to_string(out.join("search.json")).unwrap()).unwrap()
    };
    let (a, b) = (record(&local), record(&slurm));
    assert_eq!((a.rungs, a.chosen), (b.rungs, b.chosen), "the same decisions");
    assert_eq!(csvs(&local), csvs(&slurm), "the same runs, byte for byte");
    // The rung-1 tasks continued their rung-0 runs: each trained episodes 5 to 8 only.
    let plan: rlsweep::spec::sweep::Sweep =
        serde_json::from_str(&std::fs::read_to_string(slurm.join("plan.json")).unwrap()).unwrap();
    let continued = plan.runs.iter().filter(|r| r.role == Some(rlsweep::search::plan::Role::Rung { rung: 1 }));
    for run in continued {
        let times = std::fs::read_to_string(slurm.join("runs").join(&run.id).join("times.csv")).unwrap();
        assert!(times.lines().nth(1).unwrap().starts_with("5,"), "{}: {times}", run.config);
    }
    assert!(slurm.join("index.html").exists());

    // A TPE search: its second round, proposed from the first's scores, through Slurm as here.
    let text_tpe = std::fs::read_to_string(&file)
        .unwrap()
        .replace("  configurations: 2\n", "  sampler: {tpe: {startup: 1, batch: 1}}\n  configurations: 2\n");
    std::fs::write(&file, text_tpe).unwrap();
    let (local, slurm) = (tmp.path().join("tpe-local"), tmp.path().join("tpe-slurm"));
    let o = rlsweep(&["sweep", s(&file), "--out", s(&local), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (record(&local), record(&slurm));
    assert_eq!(a.rungs.iter().map(|r| r.round).max(), Some(1), "two rounds");
    assert_eq!((a.rungs, a.chosen), (b.rungs, b.chosen), "TPE: the same proposals and decisions");
    assert_eq!(csvs(&local), csvs(&slurm), "TPE: the same runs, byte for byte");
    assert!(std::fs::read(local.join("plan.json")).unwrap() == std::fs::read(slurm.join("plan.json")).unwrap());

    // Population-Based Training (a population per algorithm): each generation one array, then
    // the replay; the same exploits, explorations and bytes as here.
    let text_pbt = std::fs::read_to_string(&file)
        .unwrap()
        .replace("  sampler: {tpe: {startup: 1, batch: 1}}\n", "")
        .replace("{min_episodes: 4, max_episodes: 8, eta: 2}", "{pbt: {episodes: 8, interval: 4}}");
    std::fs::write(&file, text_pbt).unwrap();
    let (local, slurm) = (tmp.path().join("pbt-local"), tmp.path().join("pbt-slurm"));
    let o = rlsweep(&["sweep", s(&file), "--out", s(&local), "--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = rlsweep(&["sweep", s(&file), "--backend", "slurm", "--out", s(&slurm)]);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (record(&local), record(&slurm));
    assert_eq!(a.generations.len(), 2);
    assert!(a.generations[1].members.iter().filter(|m| m.parent.is_some()).count() == 2, "one exploit per population");
    assert_eq!((a.generations, a.chosen), (b.generations, b.chosen), "PBT: the same decisions");
    assert_eq!(csvs(&local), csvs(&slurm), "PBT: the same runs, byte for byte");
}
