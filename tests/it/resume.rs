//! Preemption: runs killed (SIGKILL) at random episodes and started again
//! resume from their checkpoints and write the same bytes as an uninterrupted
//! run; SIGTERM checkpoints and exits 75; sweeps on one folder exclude each
//! other; abandoned runs are listed as such.

use rand::{Rng as _, SeedableRng};
use rlsweep::checkpoint;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rlsweep");

/// A Pendulum run of 30 short episodes that updates from its second episode;
/// `every` = the checkpoint interval (0: none). D4PG's (5-step returns)
/// with prioritized replay has two actors exploring with the study's OU
/// noise, a process each, whose rounds of two episodes are checkpointed
/// every `2·every`.
///
/// `extra` adds fields: a pixel run's (16 × 16 pictures, short episodes, a
/// replay small enough that pictures are released before the end).
fn spec(algorithm: &str, replay: &str, every: usize, extra: &str) -> String {
    let (every, d4pg) = match (algorithm, replay) {
        ("d4pg", "prioritized") => (2 * every, r#""d4pg":{"actors":2,"v_min":-1500,"v_max":0,"exploration":"ou"},"#),
        ("d4pg", _) => (every, r#""d4pg":{"v_min":-1500,"v_max":0},"#),
        _ => (every, ""),
    };
    format!(
        r#"{{"algorithm":"{algorithm}","replay":"{replay}","seed":7,"episodes":30,"random_episodes":1,{d4pg}{extra}
"replay_min_size":200,"batch_size":64,"hidden":[64,64],"n_updates_per_step":2,
"test":{{"every_n_episode":4,"n_tests":3}},"checkpoint":{{"every_n_episodes":{every}}}}}"#
    )
}

/// The pixel fields of [`spec`].
const PIXELS: &str = r#""observation":"pixels","pixels":{"size":16},"episode_max_len":60,"replay_max_size":300,"#;

fn run_folder(out: &Path) -> PathBuf {
    let runs: Vec<PathBuf> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().contains('.'))
        .collect();
    assert_eq!(runs.len(), 1, "one run folder in {}", out.display());
    runs[0].clone()
}

fn csvs(dir: &Path) -> (String, String) {
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    (read("episodes.csv"), read("tests.csv"))
}

fn start(spec: &Path, out: &Path) -> Child {
    Command::new(BIN)
        .args(["run", spec.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The episode of the newest checkpoint in `out`'s only `.partial` folder.
fn checkpoint_episode(out: &Path) -> Option<usize> {
    let runs = std::fs::read_dir(out.join("runs")).ok()?;
    runs.flatten().filter(|e| e.file_name().to_string_lossy().ends_with(".partial")).find_map(|e| {
        let bytes = std::fs::read(e.path().join(checkpoint::FILE)).ok()?;
        checkpoint::decode(&bytes).ok().map(|(h, _)| h.episode)
    })
}

/// Waits until the run has checkpointed episode `target` (true), or has ended (false).
fn wait_for_checkpoint(child: &mut Child, out: &Path, target: usize) -> bool {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if checkpoint_episode(out).is_some_and(|e| e >= target) {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(Instant::now() < deadline, "no checkpoint of episode {target} within 120 s");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Trains `algorithm` × `replay` once uninterrupted (checkpoints off) and once
/// killed with SIGKILL at three random episodes, stopped with SIGTERM once and
/// resumed from the checkpoint before a torn newest one, and compares the CSVs
/// byte for byte.
fn killed_and_resumed_run_is_byte_identical(algorithm: &str, replay: &str, seed: u64, extra: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let (plain, every) = (tmp.path().join("plain.json"), tmp.path().join("every.json"));
    std::fs::write(&plain, spec(algorithm, replay, 0, extra)).unwrap();
    std::fs::write(&every, spec(algorithm, replay, 1, extra)).unwrap();
    let (reference, resumed) = (tmp.path().join("reference"), tmp.path().join("resumed"));
    let status = Command::new(BIN)
        .args(["run", plain.to_str().unwrap(), "--out", reference.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));

    // Three SIGKILLs at distinct random episodes, then a SIGTERM, then to the end.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut targets: Vec<usize> = Vec::new();
    while targets.len() < 4 {
        let t = rng.random_range(2..28);
        if !targets.contains(&t) {
            targets.push(t);
        }
    }
    targets.sort();
    let mut kills = 0;
    for (k, &target) in targets.iter().enumerate() {
        let mut child = start(&every, &resumed);
        assert!(wait_for_checkpoint(&mut child, &resumed, target), "the run ended before episode {target}");
        if k < 3 {
            child.kill().unwrap(); // SIGKILL: no chance to clean up
            child.wait().unwrap();
            kills += 1;
        } else {
            // SIGTERM: checkpoint at the end of the current episode, exit 75.
            // SAFETY: signals a child process this test spawned and has not reaped.
            unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
            let out = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(75), "{stderr}");
            assert!(stderr.contains("stopped after episode") && stderr.contains("checkpointed"), "{stderr}");
        }
        assert!(checkpoint_episode(&resumed).is_some_and(|e| e >= target));
    }
    // The newest checkpoint torn (as by a crash mid-write where renames are not
    // atomic): skipped with a message naming why, and the previous one is used.
    let partial = std::fs::read_dir(resumed.join("runs"))
        .unwrap()
        .flatten()
        .find(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .unwrap()
        .path();
    let newest = std::fs::read(partial.join(checkpoint::FILE)).unwrap();
    std::fs::write(partial.join(checkpoint::FILE), &newest[..newest.len() / 2]).unwrap();
    let last =
        Command::new(BIN).args(["run", every.to_str().unwrap(), "--out", resumed.to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&last.stderr);
    assert!(last.status.success(), "{stderr}");
    assert!(stderr.contains("ignoring checkpoint") && stderr.contains("SHA-256"), "the torn one is named: {stderr}");
    assert!(stderr.contains("resuming run"), "the last start resumes from the previous one: {stderr}");
    assert_eq!(kills, 3);
    let (want, got) = (csvs(&run_folder(&reference)), csvs(&run_folder(&resumed)));
    assert!(want.0 == got.0, "{algorithm} {replay}: episodes.csv differs after kills at {targets:?}");
    assert!(want.1 == got.1, "{algorithm} {replay}: tests.csv differs after kills at {targets:?}");
    // Its time is every process's: a times.csv row for each episode, counted on across the five
    // processes, the updates as many as the uninterrupted run's, and run.json's duration their sum.
    let rows = |dir: &Path| -> Vec<Vec<f64>> {
        let text = std::fs::read_to_string(dir.join("times.csv")).unwrap();
        text.lines().skip(1).map(|l| l.split(',').map(|c| c.parse().unwrap()).collect()).collect()
    };
    let (plain_rows, resumed_rows) = (rows(&run_folder(&reference)), rows(&run_folder(&resumed)));
    let episodes: Vec<f64> = resumed_rows.iter().map(|r| r[0]).collect();
    assert_eq!(episodes, (1..=30).map(f64::from).collect::<Vec<_>>(), "a row for every episode");
    assert!(resumed_rows.windows(2).all(|w| w[1][1] >= w[0][1] && w[1][2] >= w[0][2]), "{resumed_rows:?}");
    assert_eq!(resumed_rows[29][2], plain_rows[29][2], "the updates of every process");
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_folder(&resumed).join("run.json")).unwrap()).unwrap();
    assert_eq!(info["processes"], 5, "four starts stopped, the fifth finished");
    assert!(info["duration_s"].as_f64().unwrap() + 1e-3 >= resumed_rows[29][1], "{info} (rows to the ms)");
    // Nothing is left behind once the run is complete.
    let leftovers: Vec<String> = std::fs::read_dir(resumed.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

macro_rules! resume_tests {
    ($($name:ident: $algorithm:literal, $replay:literal, $seed:literal $(, $extra:expr)?;)*) => {$(
        #[test]
        fn $name() {
            killed_and_resumed_run_is_byte_identical($algorithm, $replay, $seed, &(String::new() $(+ $extra)?));
        }
    )*};
}

resume_tests! {
    ddpg_uniform_resumes_to_the_same_bytes: "ddpg", "uniform", 1;
    ddpg_prioritized_resumes_to_the_same_bytes: "ddpg", "prioritized", 2;
    td3_uniform_resumes_to_the_same_bytes: "td3", "uniform", 3;
    td3_prioritized_resumes_to_the_same_bytes: "td3", "prioritized", 4;
    sac_uniform_resumes_to_the_same_bytes: "sac", "uniform", 5;
    sac_prioritized_resumes_to_the_same_bytes: "sac", "prioritized", 6;
    sac_autotune_uniform_resumes_to_the_same_bytes: "sac_autotune", "uniform", 7;
    sac_autotune_prioritized_resumes_to_the_same_bytes: "sac_autotune", "prioritized", 8;
    d4pg_uniform_resumes_to_the_same_bytes: "d4pg", "uniform", 9;
    d4pg_prioritized_with_two_ou_actors_resumes_to_the_same_bytes: "d4pg", "prioritized", 10;
    sac_autotune_on_pixels_resumes_to_the_same_bytes: "sac_autotune", "prioritized", 11, PIXELS;
}

const SWEEP: &str = "name: lockme\nseeds: 2\nparams: {episodes: 30, random_episodes: 1, replay_min_size: 200, \
batch_size: 64, hidden: [64, 64], n_updates_per_step: 2, test: {every_n_episode: 5, n_tests: 2}}\n";

#[test]
fn a_second_sweep_on_a_live_folder_is_refused_and_nothing_is_corrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let (file, out) = (tmp.path().join("lockme.yaml"), tmp.path().join("out"));
    std::fs::write(&file, SWEEP).unwrap();
    let sweep = |extra: &[&str]| {
        let mut c = Command::new(BIN);
        c.args(["sweep", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "1"]).args(extra);
        c
    };
    let mut first = sweep(&[]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let in_flight = || {
        std::fs::read_dir(out.join("runs"))
            .is_ok_and(|d| d.flatten().any(|e| e.file_name().to_string_lossy().ends_with(".partial")))
    };
    while !in_flight() {
        assert!(Instant::now() < deadline && first.try_wait().unwrap().is_none(), "the first sweep started");
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = sweep(&[]).output().unwrap();
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("in use by another rlsweep") && stderr.contains(&format!("pid {}", first.id())),
        "{stderr}"
    );
    // status still reads the folder while it is in use.
    let status = Command::new(BIN).args(["status", out.to_str().unwrap()]).output().unwrap();
    assert!(status.status.success() && String::from_utf8_lossy(&status.stdout).contains("running"));

    // Kill the first (SIGKILL: the lock goes with it); its run in flight is abandoned.
    first.kill().unwrap();
    first.wait().unwrap();
    let status = Command::new(BIN).args(["status", out.to_str().unwrap()]).output().unwrap();
    let listing = String::from_utf8_lossy(&status.stdout);
    assert!(listing.contains("abandoned"), "{listing}");
    // The next sweep takes over and completes both runs, which verify.
    let third = sweep(&[]).output().unwrap();
    assert!(third.status.success(), "{}", String::from_utf8_lossy(&third.stderr));
    let verify = Command::new(BIN).args(["verify", out.to_str().unwrap(), "--sample", "all"]).output().unwrap();
    assert!(verify.status.success(), "{}", String::from_utf8_lossy(&verify.stdout));
}
