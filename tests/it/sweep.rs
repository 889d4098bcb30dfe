//! Sweeps: grid expansion and ids, located validation of malformed files,
//! parallel execution (byte-identical across --jobs), failure isolation,
//! resume after SIGKILL and after Ctrl-C (from checkpoints), and runs of
//! another trajectory version.

use rlsweep::spec::sweep::{config_key, load_sweep, parse_sweep};
use rlsweep::spec::{run_id, Algorithm, D4pgNoise, Observation, ReplayKind, RunSpec};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rlsweep(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rlsweep")).args(args).current_dir(cwd).output().unwrap()
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

const GRID: &str = "
name: g
env: Pendulum-v1
seeds: [3, 5]
grid:
  algorithm: [ddpg, sac]
  replay: [uniform, prioritized]
params:
  episodes: 7
  test: {n_tests: 4}
  ou.sigma: 0.25
overrides:
  - match: {algorithm: sac, replay: prioritized}
    set: {alpha: 0.1, prioritized.alpha: 0.5}
";

#[test]
fn a_grid_with_overrides_expands_to_the_expected_runs_in_order() {
    let sweep = parse_sweep(GRID, Path::new("g.yaml")).unwrap();
    assert_eq!(sweep.axes, ["algorithm", "replay"]);
    let order: Vec<(Algorithm, ReplayKind, u64)> =
        sweep.runs.iter().map(|r| (r.spec.algorithm, r.spec.replay, r.seed)).collect();
    use Algorithm::*;
    use ReplayKind::*;
    assert_eq!(
        order,
        [
            (Ddpg, Uniform, 3),
            (Ddpg, Uniform, 5),
            (Ddpg, Prioritized, 3),
            (Ddpg, Prioritized, 5),
            (Sac, Uniform, 3),
            (Sac, Uniform, 5),
            (Sac, Prioritized, 3),
            (Sac, Prioritized, 5)
        ]
    );
    for run in &sweep.runs {
        // Each run is exactly the defaults plus params, grid point and matching overrides.
        let overridden = run.spec.algorithm == Sac && run.spec.replay == Prioritized;
        let mut expected = RunSpec {
            env: rlsweep::envs::EnvId::PendulumV1,
            algorithm: run.spec.algorithm,
            replay: run.spec.replay,
            seed: run.seed,
            episodes: 7,
            ..RunSpec::default()
        };
        expected.test.n_tests = 4;
        expected.ou.sigma = 0.25;
        if overridden {
            expected.alpha = 0.1;
            expected.prioritized.alpha = 0.5;
        }
        assert_eq!(run.spec, expected);
        assert_eq!(run.id, run_id(&expected));
        assert_eq!(run.config_key, config_key(&expected));
        assert_eq!(run.config, format!("algorithm={} replay={}", run.spec.algorithm, run.spec.replay));
    }
    // Seeds of one configuration share its key; configurations differ.
    let keys: BTreeMap<&str, usize> = sweep.runs.iter().fold(BTreeMap::new(), |mut m, r| {
        *m.entry(r.config_key.as_str()).or_default() += 1;
        m
    });
    assert_eq!(keys.len(), 4);
    assert!(keys.values().all(|&n| n == 2));
}

#[test]
fn a_boolean_field_is_a_grid_axis_and_its_default_keeps_the_run_ids() {
    let sweep = "name: b\ngrid:\n  clip_exploration: [true, false]\n";
    let sweep = parse_sweep(sweep, Path::new("b.yaml")).unwrap();
    let flags: Vec<bool> = sweep.runs.iter().map(|r| r.spec.clip_exploration).collect();
    assert_eq!(flags, [true, false]);
    // `true` is the default: the same run as a file that never names the field.
    assert_eq!(sweep.runs[0].id, parse_sweep("name: d\n", Path::new("d.yaml")).unwrap().runs[0].id);
    assert_ne!(sweep.runs[0].id, sweep.runs[1].id);
}

#[test]
fn d4pgs_exploration_is_a_grid_axis_and_its_default_keeps_the_run_ids() {
    let sweep = "name: e\ngrid:\n  algorithm: [ddpg, d4pg]\n  d4pg.exploration: [gaussian, ou]\n\
                 exclude:\n  - {algorithm: ddpg, d4pg.exploration: ou}\n";
    let sweep = parse_sweep(sweep, Path::new("e.yaml")).unwrap();
    let noise: Vec<(Algorithm, D4pgNoise)> =
        sweep.runs.iter().map(|r| (r.spec.algorithm, r.spec.d4pg.exploration)).collect();
    assert_eq!(
        noise,
        [
            (Algorithm::Ddpg, D4pgNoise::Gaussian),
            (Algorithm::D4pg, D4pgNoise::Gaussian),
            (Algorithm::D4pg, D4pgNoise::Ou)
        ]
    );
    // Gaussian is the default: the same runs as files that never name the field.
    let plain = |algorithm: &str| {
        parse_sweep(&format!("name: p\nparams: {{algorithm: {algorithm}}}\n"), Path::new("p.yaml")).unwrap().runs[0]
            .id
            .clone()
    };
    assert_eq!([&sweep.runs[0].id, &sweep.runs[1].id], [&plain("ddpg"), &plain("d4pg")]);
    assert_ne!(sweep.runs[1].id, sweep.runs[2].id);
}

#[test]
fn observation_is_a_grid_axis_its_default_keeps_the_run_ids_and_pixel_settings_apply_to_pixel_runs() {
    let sweep = "name: o\ngrid:\n  observation: [state, pixels]\noverrides:\n  \
                 - match: {observation: pixels}\n    set: {pixels.size: 32}\n";
    let sweep = parse_sweep(sweep, Path::new("o.yaml")).unwrap();
    let seen: Vec<(Observation, usize)> = sweep.runs.iter().map(|r| (r.spec.observation, r.spec.pixels.size)).collect();
    assert_eq!(seen, [(Observation::State, 64), (Observation::Pixels, 32)]);
    assert_eq!(sweep.runs[0].id, parse_sweep("name: d\n", Path::new("d.yaml")).unwrap().runs[0].id);
    assert_ne!(sweep.runs[0].id, sweep.runs[1].id);
    // Pixel settings on a state run are refused (they would change its id and nothing else).
    let err = parse_sweep("name: m\nparams: {pixels: {size: 32}}\n", Path::new("m.yaml")).unwrap_err().to_string();
    assert!(err.contains("the pixels settings are a pixel run's"), "{err}");
}

#[test]
fn a_sweep_whose_parallel_pixel_runs_would_not_fit_in_memory_is_refused_with_the_number() {
    let tmp = tempfile::tempdir().unwrap();
    // A million episodes of 100 agent steps, all kept: some 1.2 TB of pictures per run.
    let file = tmp.path().join("huge.yaml");
    let yaml = "name: huge\nseeds: 2\nparams: {observation: pixels, episodes: 1e6, replay_max_size: 1e9}\n";
    std::fs::write(&file, yaml).unwrap();
    let out = rlsweep(&["sweep", file.to_str().unwrap(), "--jobs", "2", "--out", "out"], tmp.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("2 pixel run(s) in parallel would need") && stderr.contains("GB"), "{stderr}");
    assert!(!tmp.path().join("out").exists(), "refused before anything is written");
}

#[test]
fn ids_do_not_depend_on_key_order_or_number_formatting() {
    let reordered = "
overrides:
  - set: {prioritized: {alpha: 5.0e-1}, alpha: 1e-1}
    match: {replay: [prioritized], algorithm: [sac]}
params:
  ou: {sigma: 2.5e-1}
  test.n_tests: 4.0
  episodes: 7
grid:
  algorithm: [ddpg, sac]
  replay: [uniform, prioritized]
seeds: [3, 5]
env: Pendulum-v1
name: g
";
    let a = parse_sweep(GRID, Path::new("a.yaml")).unwrap();
    let b = parse_sweep(reordered, Path::new("b.yaml")).unwrap();
    let ids = |s: &rlsweep::spec::sweep::Sweep| s.runs.iter().map(|r| r.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&a), ids(&b));
    // Pinned: the same file gives the same ids in every version of the program (bump FORMAT_VERSION otherwise).
    assert_eq!(&a.runs[0].id[..16], &run_id(&a.runs[0].spec)[..16]);
    assert_eq!(
        run_id(&RunSpec { seed: 0, ..RunSpec::default() }),
        parse_sweep("name: d\n", Path::new("d.yaml")).unwrap().runs[0].id
    );
}

#[test]
fn the_shipped_sweeps_are_valid_and_the_study_sized() {
    let sweeps = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let count = |name: &str| load_sweep(&sweeps.join(name)).unwrap().runs.len();
    assert_eq!(count("pendulum.yaml"), 3 * 2 * 20);
    assert_eq!(count("mountaincar.yaml"), 2 * 20);
    assert_eq!(count("td3.yaml"), 4 * 2 * 20);
    // From pictures: the DrQ configuration, one without the shift, and the state runs beside them.
    let pixels = load_sweep(&sweeps.join("pixels-pendulum.yaml")).unwrap();
    let seen = |o: Observation| pixels.runs.iter().filter(|r| r.spec.observation == o).count();
    assert_eq!((seen(Observation::State), seen(Observation::Pixels)), (10, 20));
    assert!(pixels.runs.iter().all(|r| r.spec.observation == Observation::State || r.spec.pixels.size == 64));
    assert_eq!(count("pixels-mountaincar.yaml"), 10);
    // The TPE search's first round is the Sobol search's first 4 points: the same runs.
    let (tpe, sobol) =
        (load_sweep(&sweeps.join("sac-tune-tpe.yaml")).unwrap(), load_sweep(&sweeps.join("sac-tune.yaml")).unwrap());
    let sobol_ids: std::collections::BTreeSet<&str> = sobol.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(tpe.runs.len(), 4 * 2 * 3);
    assert!(tpe.runs.iter().all(|r| sobol_ids.contains(r.id.as_str())));
    // The no-pruning search runs sac-tune's 16 configurations at its top rung's budget: the same runs.
    let full = load_sweep(&sweeps.join("sac-tune-full.yaml")).unwrap();
    let plan = sobol.search.as_ref().unwrap();
    let top = rlsweep::search::plan::Role::Rung { rung: plan.rungs().len() - 1 };
    let at_200: std::collections::BTreeSet<String> = (0..plan.configs.len())
        .flat_map(|c| plan.tuning_seeds.iter().map(move |&s| plan.run(c, s, 200, top).id))
        .collect();
    assert_eq!(full.runs.iter().map(|r| r.id.clone()).collect::<std::collections::BTreeSet<_>>(), at_200);
    // PBT over the same space: its 16 members' first generation is sac-tune's first rung, its
    // budget the no-pruning search's.
    let pbt = load_sweep(&sweeps.join("sac-tune-pbt.yaml")).unwrap();
    let pbt_ids: std::collections::BTreeSet<&str> = pbt.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(pbt_ids, sobol.runs.iter().map(|r| r.id.as_str()).collect());
    let members = pbt.search.as_ref().unwrap();
    assert_eq!(members.grid_budget(), full.runs.iter().map(|r| r.spec.episodes).sum::<usize>());
    let smoke = load_sweep(&sweeps.join("smoke.yaml")).unwrap();
    assert!(smoke.runs.iter().all(|r| r.spec.episodes * r.spec.episode_max_len <= 4000), "smoke stays small");
    // The gate covers every algorithm with both replays, with the gate's seed count.
    let gate = load_sweep(&sweeps.join("gate.yaml")).unwrap();
    assert_eq!(gate.runs.len(), rlsweep::spec::Algorithm::NAMES.len() * 2 * 40);
    for algorithm in rlsweep::spec::Algorithm::NAMES {
        for replay in rlsweep::spec::ReplayKind::NAMES {
            let label = format!("algorithm={algorithm} replay={replay}");
            assert_eq!(gate.runs.iter().filter(|r| r.config == label).count(), 40, "{label}");
        }
    }
    // Past the study: the faithful DDPG's (and on Pendulum SAC's) runs are the study sweeps' own,
    // the guard is DDPG's alone.
    for (beyond, study, shared) in
        [("beyond-pendulum.yaml", "pendulum.yaml", 40), ("beyond-mountaincar.yaml", "mountaincar.yaml", 40)]
    {
        let (beyond, study) = (load_sweep(&sweeps.join(beyond)).unwrap(), load_sweep(&sweeps.join(study)).unwrap());
        let ids: std::collections::BTreeSet<&str> = study.runs.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(beyond.runs.iter().filter(|r| ids.contains(r.id.as_str())).count(), shared, "{}", beyond.name);
        let guarded = beyond.runs.iter().filter(|r| r.spec.pre_activation_weight != 0.0);
        assert!(guarded.clone().count() > 0 && guarded.clone().all(|r| r.spec.algorithm == Algorithm::Ddpg));
        assert!(beyond.runs.iter().any(|r| r.spec.algorithm == Algorithm::D4pg));
    }
    // The study's table; SAC's learning rates and τ from the study's SAC code (pendulum.yaml), or
    // the table's (pendulum-sac-table.yaml), α = 0.2.
    let pendulum = load_sweep(&sweeps.join("pendulum.yaml")).unwrap();
    let sac_table = load_sweep(&sweeps.join("pendulum-sac-table.yaml")).unwrap();
    assert_eq!(sac_table.runs.len(), 2 * 2 * 20);
    for (run, from_code) in pendulum
        .runs
        .iter()
        .map(|r| (r, r.spec.algorithm != Algorithm::Ddpg))
        .chain(sac_table.runs.iter().map(|r| (r, false)))
    {
        assert_eq!((run.spec.episodes, run.spec.batch_size, run.spec.replay_min_size), (300, 30, 2500));
        assert_eq!(run.spec.replay_max_size, 1_000_000);
        let (lr, tau) = if from_code { (3e-4, 0.005) } else { (1e-4, 0.001) };
        assert_eq!((run.spec.actor_lr, run.spec.critic_lr, run.spec.soft_target_tau), (lr, lr, tau), "{}", run.config);
        assert_eq!(run.spec.alpha, 0.2);
    }
    assert!(sac_table.runs.iter().all(|r| r.spec.algorithm != Algorithm::Ddpg));
    // Both study sweeps say in their report how their settings were chosen.
    assert!(!pendulum.report.notes.is_empty());
    let mcc = load_sweep(&sweeps.join("mountaincar.yaml")).unwrap();
    assert!(mcc
        .runs
        .iter()
        .all(|r| r.spec.batch_size == 100 && r.spec.replay_min_size == 10_000 && r.spec.episode_max_len == 1000));
    // The study's code stored MountainCar's exploratory actions unclipped.
    let ddpg = pendulum.runs.iter().filter(|r| r.spec.algorithm == Algorithm::Ddpg);
    assert!(mcc.runs.iter().chain(ddpg).all(|r| !r.spec.clip_exploration));
    assert!(!mcc.report.notes.is_empty());
}

#[test]
fn malformed_sweeps_exit_2_with_located_messages() {
    let dir = data("bad_sweeps");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).collect();
    files.sort();
    assert!(files.len() >= 30, "only {} malformed sweeps", files.len());
    for file in files {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&file).unwrap();
        let expected: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("# expect: ")).collect();
        assert!(!expected.is_empty(), "{name} states no expectation");
        let out = rlsweep(&["plan", &name], &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        for e in expected {
            assert!(stderr.contains(&format!("{name}:{e}")), "{name}: `{name}:{e}` missing from:\n{stderr}");
        }
        let problems = stderr.lines().filter(|l| l.starts_with(&format!("{name}:"))).count();
        assert_eq!(
            problems,
            text.lines().filter(|l| l.starts_with("# expect: ")).count(),
            "{name}: every problem is expected:\n{stderr}"
        );
    }
}

/// A sweep file small enough to run several times in a test.
const TINY: &str = "
name: tiny
env: Pendulum-v0
seeds: 2
grid:
  algorithm: [ddpg, td3, sac]
params:
  episodes: 4
  episode_max_len: 30
  random_episodes: 1
  batch_size: 16
  replay_min_size: 40
  hidden: [16]
  test: {every_n_episode: 2, n_tests: 3}
";

/// (run id → (episodes.csv, tests.csv)) of a sweep folder.
fn all_csvs(out: &Path) -> BTreeMap<String, (Vec<u8>, Vec<u8>)> {
    std::fs::read_dir(out.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| {
            let dir = e.path();
            let id = e.file_name().to_string_lossy().into_owned();
            (id, (std::fs::read(dir.join("episodes.csv")).unwrap(), std::fs::read(dir.join("tests.csv")).unwrap()))
        })
        .collect()
}

#[test]
fn jobs_1_and_jobs_2_give_byte_identical_runs() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tiny.yaml"), TINY).unwrap();
    for jobs in ["1", "2"] {
        let out = rlsweep(&["sweep", "tiny.yaml", "--jobs", jobs, "--out", &format!("out{jobs}")], dir.path());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let (one, two) = (all_csvs(&dir.path().join("out1")), all_csvs(&dir.path().join("out2")));
    assert_eq!(one.len(), 6);
    assert_eq!(one, two);
    // The folder is a sweep folder: plan, copy of the input, status.
    let plan = std::fs::read_to_string(dir.path().join("out2/plan.json")).unwrap();
    assert!(plan.contains(one.keys().next().unwrap()));
    assert_eq!(std::fs::read_to_string(dir.path().join("out2/sweep.yaml")).unwrap(), TINY);
    let status = rlsweep(&["status", "out2"], dir.path());
    assert!(String::from_utf8_lossy(&status.stdout).contains("6 runs — 6 done, 0 failed, 0 running, 0 to do"));
    // Nothing left to do: a second sweep trains nothing.
    let again = rlsweep(&["sweep", "tiny.yaml", "--out", "out2"], dir.path());
    assert!(String::from_utf8_lossy(&again.stderr).contains("0 run(s) completed now, 6 already complete"));
}

#[test]
fn a_failing_run_is_recorded_and_the_sweep_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    // critic_lr 1e30 diverges within a few updates; the other configuration is fine.
    let sweep = TINY.replace("algorithm: [ddpg, td3, sac]", "critic_lr: [1e-3, 1e30]");
    std::fs::write(dir.path().join("fail.yaml"), sweep).unwrap();
    let out = rlsweep(&["sweep", "fail.yaml", "--jobs", "2", "--out", "out"], dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("2 run(s) failed") && stderr.contains("critic_lr=1e+30 seed 0: non-finite"), "{stderr}");
    let status = String::from_utf8_lossy(&rlsweep(&["status", "out"], dir.path()).stdout).into_owned();
    assert!(status.contains("4 runs — 2 done, 2 failed, 0 running, 0 to do"), "{status}");
    assert!(status.contains("failed (non-finite"), "{status}");
}

#[test]
fn a_killed_sweep_resumes_without_losing_or_redoing_runs() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let sweep = TINY.replace("seeds: 2", "seeds: 4").replace("episodes: 4", "episodes: 10");
    std::fs::write(dir.path().join("tiny.yaml"), &sweep).unwrap();
    // Reference: the same sweep uninterrupted.
    assert!(rlsweep(&["sweep", "tiny.yaml", "--jobs", "2", "--out", "ref"], dir.path()).status.success());

    let mut child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["sweep", "tiny.yaml", "--jobs", "2", "--out", "out"])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let runs = dir.path().join("out/runs");
    let complete = || -> Vec<String> {
        std::fs::read_dir(&runs)
            .map(|d| {
                // A run folder's name is its id; `<id>.partial.<host>-<pid>/` holds a
                // run.json for a moment before it is renamed into place.
                d.flatten()
                    .filter(|e| !e.file_name().to_string_lossy().contains('.'))
                    .filter(|e| e.path().join("run.json").is_file())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default()
    };
    let deadline = Instant::now() + Duration::from_secs(120);
    while complete().len() < 3 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before: BTreeMap<String, String> = complete()
        .into_iter()
        .map(|id| {
            let info = std::fs::read_to_string(runs.join(&id).join("run.json")).unwrap();
            (id, info)
        })
        .collect();
    assert!(before.len() >= 3 && before.len() < 12, "killed mid-way: {} runs complete", before.len());

    let resumed = rlsweep(&["sweep", "tiny.yaml", "--jobs", "2", "--out", "out"], dir.path());
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{stderr}");
    assert!(stderr.contains(&format!("{} run(s) already complete", before.len())), "{stderr}");
    // Runs complete before the kill were not run again (their run.json, start time included, is untouched) …
    for (id, info) in &before {
        assert_eq!(&std::fs::read_to_string(runs.join(id).join("run.json")).unwrap(), info, "run {id} was redone");
    }
    // … nothing half-made is left, and every run matches the uninterrupted sweep byte for byte.
    assert!(std::fs::read_dir(&runs).unwrap().flatten().all(|e| !e.file_name().to_string_lossy().contains('.')));
    assert_eq!(all_csvs(&dir.path().join("out")), all_csvs(&dir.path().join("ref")));
}

#[test]
fn run_by_id_trains_one_run_of_a_plan() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tiny.yaml"), TINY).unwrap();
    let sweep = load_sweep(&dir.path().join("tiny.yaml")).unwrap();
    let id = &sweep.runs[4].id;
    let out = rlsweep(&["run", "tiny.yaml", "--run", &id[..10], "--out", "out"], dir.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.path().join("out/runs").join(id).join("run.json").is_file());
    let unknown = rlsweep(&["run", "tiny.yaml", "--run", "zzzz"], dir.path());
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("no run has id `zzzz`"));
}

#[test]
fn ctrl_c_checkpoints_the_runs_in_flight_and_the_next_start_finishes_them_identically() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let sweep = TINY.replace("seeds: 2", "seeds: 4").replace("episodes: 4", "episodes: 30");
    std::fs::write(dir.path().join("tiny.yaml"), &sweep).unwrap();
    assert!(rlsweep(&["sweep", "tiny.yaml", "--jobs", "2", "--out", "ref"], dir.path()).status.success());
    let child = Command::new(env!("CARGO_BIN_EXE_rlsweep"))
        .args(["sweep", "tiny.yaml", "--jobs", "2", "--out", "out"])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let runs = dir.path().join("out/runs");
    let deadline = Instant::now() + Duration::from_secs(120);
    // Wait until runs are in flight (their .partial markers exist).
    while Instant::now() < deadline
        && !std::fs::read_dir(&runs)
            .is_ok_and(|d| d.flatten().any(|e| e.file_name().to_string_lossy().ends_with(".partial")))
    {
        std::thread::sleep(Duration::from_millis(10));
    }
    // SAFETY: plain kill(2) of our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "{stderr}");
    assert!(
        stderr.contains("stopped, checkpointed") && stderr.contains("checkpointed; run the same command"),
        "{stderr}"
    );
    let status = String::from_utf8_lossy(&rlsweep(&["status", "out"], dir.path()).stdout).into_owned();
    assert!(!status.contains("12 done"), "stopped before the end: {status}");
    assert!(status.contains("abandoned (checkpoint after episode"), "{status}");
    let resumed = rlsweep(&["sweep", "tiny.yaml", "--jobs", "2", "--out", "out"], dir.path());
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{stderr}");
    assert!(stderr.contains("resuming after episode"), "{stderr}");
    let status = String::from_utf8_lossy(&rlsweep(&["status", "out"], dir.path()).stdout).into_owned();
    assert!(status.contains("12 runs — 12 done"), "{status}");
    assert_eq!(all_csvs(&dir.path().join("out")), all_csvs(&dir.path().join("ref")));
}

#[test]
fn runs_of_another_trajectory_version_are_named_kept_and_redone_with_rerun_stale() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tiny.yaml"), TINY).unwrap();
    assert!(rlsweep(&["sweep", "tiny.yaml", "--out", "out"], dir.path()).status.success());
    let before = all_csvs(&dir.path().join("out"));
    // An older binary's run: its run.json records another trajectory version.
    let id = before.keys().next().unwrap().clone();
    let info_path = dir.path().join("out/runs").join(&id).join("run.json");
    let info = std::fs::read_to_string(&info_path).unwrap();
    let version = format!("\"trajectory\": {}", rlsweep::spec::TRAJECTORY_VERSION);
    assert!(info.contains(&version), "{info}");
    std::fs::write(&info_path, info.replace(&version, "\"trajectory\": 0")).unwrap();

    let again = rlsweep(&["sweep", "tiny.yaml", "--out", "out"], dir.path());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{stderr}");
    let line = format!(
        "1 complete run(s) were trained by trajectory version 0, this rlsweep computes {}",
        rlsweep::spec::TRAJECTORY_VERSION
    );
    assert!(stderr.contains(&line) && stderr.contains("--rerun-stale redoes them"), "{stderr}");
    assert!(stderr.contains("0 run(s) completed now"), "kept, not redone: {stderr}");
    assert!(rlsweep(&["report", "out"], dir.path()).status.success());
    let page = std::fs::read_to_string(dir.path().join("out/index.html")).unwrap();
    assert!(page.contains("id=\"stale-runs\"") && page.contains("1 by trajectory version 0"), "the report says so");
    let status = String::from_utf8_lossy(&rlsweep(&["status", "out"], dir.path()).stdout).into_owned();
    assert!(status.contains("(trajectory version 0"), "{status}");

    let redone = rlsweep(&["sweep", "tiny.yaml", "--out", "out", "--rerun-stale"], dir.path());
    let stderr = String::from_utf8_lossy(&redone.stderr);
    assert!(redone.status.success(), "{stderr}");
    assert!(stderr.contains("1 run(s) completed now, 5 already complete"), "{stderr}");
    assert!(std::fs::read_to_string(&info_path).unwrap().contains(&version));
    assert_eq!(all_csvs(&dir.path().join("out")), before, "the same code gives the same bytes");
}

#[test]
fn excluded_grid_points_are_left_out_before_the_overrides() {
    // DDPG with and without the guard beside SAC without it (SAC takes no guard).
    let text = "name: x\nseeds: 2\ngrid:\n  algorithm: [ddpg, sac]\n  replay: [uniform, prioritized]\n  \
                pre_activation_weight: [0, 1e-3]\nexclude:\n  - {algorithm: sac, pre_activation_weight: 1e-3}\n  \
                - {algorithm: ddpg, replay: uniform, pre_activation_weight: [1e-3]}\noverrides:\n  \
                - match: {algorithm: sac}\n    set: {alpha: 0.3}\n";
    let sweep = parse_sweep(text, Path::new("x.yaml")).unwrap();
    let configs: Vec<&str> = sweep.runs.iter().step_by(2).map(|r| r.config.as_str()).collect();
    assert_eq!(
        configs,
        [
            "algorithm=ddpg replay=uniform pre_activation_weight=0",
            "algorithm=ddpg replay=prioritized pre_activation_weight=0",
            "algorithm=ddpg replay=prioritized pre_activation_weight=0.001",
            "algorithm=sac replay=uniform pre_activation_weight=0",
            "algorithm=sac replay=prioritized pre_activation_weight=0",
        ]
    );
    assert!(sweep.runs.iter().filter(|r| r.spec.algorithm == Algorithm::Sac).all(|r| r.spec.alpha == 0.3));
    // The guard at 0 is the default: those runs keep the ids of a sweep without the axis.
    let plain =
        parse_sweep("name: x\nseeds: 2\ngrid:\n  algorithm: [ddpg]\n  replay: [uniform]\n", Path::new("x.yaml"));
    assert_eq!(plain.unwrap().runs[0].id, sweep.runs[0].id);
}
