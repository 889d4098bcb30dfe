//! Run folders: `runs/<id>/{spec.json, episodes.csv, tests.csv, run.json}`.
//!
//! While a run trains, `runs/<id>.partial/` holds its lock (the trainer's
//! pid and host; see [`crate::lock`]) and its checkpoints, or a program run's
//! log and working folder. The finished run is written into
//! `runs/<id>.partial.<host>-<pid>/` (a program's working folder moved with
//! it) and renamed to `runs/<id>/` when all its files are on disk, then the
//! `.partial` folder is removed: a killed process leaves either no run folder
//! or `.partial` ones that never count, and a later start resumes from the
//! checkpoint there. episodes.csv and tests.csv hold no wall-clock time: they
//! are byte-identical when a run is repeated. Times, versions and the CPU go
//! to run.json, with the SHA-256 of both CSVs.

use crate::checkpoint;
use crate::integrity::{self, Stored};
use crate::lock::{self, Lock};
use crate::provenance::{self, Cpu};
use crate::spec::{self, RunSpec};
use crate::train::RunResult;
use crate::Error;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// File names inside a run folder.
pub const SPEC_JSON: &str = "spec.json";
/// Per-episode training records.
pub const EPISODES_CSV: &str = "episodes.csv";
/// Per-test-phase records.
pub const TESTS_CSV: &str = "tests.csv";
/// When each episode ended, in seconds since the run started (wall-clock: not hashed, not reproducible).
pub const TIMES_CSV: &str = "times.csv";
/// TensorBoard event files of a run, under `runs/<id>/`.
pub const TENSORBOARD_DIR: &str = "tb";
/// Status, times, hashes, provenance.
pub const RUN_JSON: &str = "run.json";

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every episode ran.
    Completed,
    /// Stopped early; `reason` says why.
    Failed,
}

/// Versions of what produced a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Versions {
    /// rlsweep's version.
    pub rlsweep: String,
    /// libtorch's version.
    pub libtorch: String,
    /// The stored format version (also hashed into the run id).
    pub format: u32,
    /// [`spec::TRAJECTORY_VERSION`] of the binary that trained the run (runs
    /// stored before it was recorded computed version 1).
    #[serde(default = "first_trajectory")]
    pub trajectory: u32,
}

fn first_trajectory() -> u32 {
    1
}

/// The contents of run.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The run id (SHA-256 of the canonical spec).
    pub id: String,
    /// How the run ended.
    pub status: Status,
    /// Why it failed (absent when completed).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub reason: Option<String>,
    /// Training episodes recorded.
    pub episodes_done: usize,
    /// Start time, RFC 3339 UTC.
    pub started: String,
    /// End time, RFC 3339 UTC.
    pub finished: String,
    /// Wall-clock duration of training, in seconds.
    pub duration_s: f64,
    /// SHA-256 (hex) of episodes.csv and tests.csv.
    pub sha256: BTreeMap<String, String>,
    /// What produced the run.
    pub versions: Versions,
    /// The machine's CPU.
    pub cpu: Cpu,
}

/// Wall-clock span of a run.
#[derive(Debug, Clone)]
pub struct Times {
    /// When training started.
    pub started: SystemTime,
    /// When it ended.
    pub finished: SystemTime,
    /// When each episode trained by this process ended (times.csv, TensorBoard's wall time).
    pub episode_ends: Vec<(usize, SystemTime)>,
}

/// `<out>/runs/<id>`.
pub fn run_dir(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(id)
}

/// The run.json of a finished run folder, if there is a readable one.
pub fn read_info(out: &Path, id: &str) -> Option<RunInfo> {
    let text = fs::read_to_string(run_dir(out, id).join(RUN_JSON)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Whether `<out>/runs/<id>` holds a completed run made by another trajectory
/// version than this binary's (the number it was made with).
pub fn stale(out: &Path, id: &str) -> Option<u32> {
    match integrity::inspect(out, id) {
        Stored::Intact(info)
            if info.status == Status::Completed && info.versions.trajectory != spec::TRAJECTORY_VERSION =>
        {
            Some(info.versions.trajectory)
        }
        _ => None,
    }
}

/// Whether `<out>/runs/<id>` holds a completed run whose files match its run.json.
pub fn is_complete(out: &Path, id: &str) -> bool {
    matches!(integrity::inspect(out, id), Stored::Intact(info) if info.status == Status::Completed)
}

/// episodes.csv: `episode,steps,return,running_mean_100` and the agent's metric
/// columns (empty where an episode had no update).
pub fn episodes_csv(result: &RunResult) -> String {
    let mut out = String::from("episode,steps,return,running_mean_100");
    for name in &result.metric_names {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    for e in &result.episodes {
        let _ = write!(out, "{},{},{},{}", e.episode, e.steps, e.ret, e.running_mean_100);
        for m in &e.metrics {
            out.push(',');
            if let Some(m) = m {
                let _ = write!(out, "{m}");
            }
        }
        out.push('\n');
    }
    out
}

/// times.csv: `episode,elapsed_s`, for the episodes this process trained
/// (a resumed run has none for the episodes before its checkpoint).
pub fn times_csv(times: &Times) -> String {
    let mut out = String::from("episode,elapsed_s\n");
    for (episode, t) in &times.episode_ends {
        let elapsed = t.duration_since(times.started).unwrap_or_default().as_secs_f64();
        let _ = writeln!(out, "{episode},{elapsed:.3}");
    }
    out
}

/// tests.csv: `episode,mean,std,min,max,mean_steps`, one row per test phase.
pub fn tests_csv(result: &RunResult) -> String {
    let mut out = String::from("episode,mean,std,min,max,mean_steps\n");
    for t in &result.tests {
        let _ = writeln!(out, "{},{},{},{},{},{}", t.episode, t.mean, t.std, t.min, t.max, t.mean_steps);
    }
    out
}

/// Hex SHA-256 of some bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_owned(), source }
}

/// Writes `contents` to `path` and flushes it to disk.
fn write_synced(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let mut file = File::create(path).map_err(io_err(path))?;
    file.write_all(contents).map_err(io_err(path))?;
    file.sync_all().map_err(io_err(path))
}

/// What [`write_run`] does when `<out>/runs/<id>/` already holds a complete run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Replace it (`--force`).
    Replace,
    /// Keep it and discard the new copy: another process (a requeued or
    /// duplicate Slurm task) finished the same run first. Failed or corrupt
    /// folders are still replaced.
    Keep,
}

impl Existing {
    /// [`Replace`](Self::Replace) with `--force`, else [`Keep`](Self::Keep).
    pub fn from_force(force: bool) -> Self {
        if force {
            Existing::Replace
        } else {
            Existing::Keep
        }
    }
}

/// Writes a finished run (completed or failed) to `<out>/runs/<id>/`: into a
/// folder of this process's own, then renamed into place, so two processes
/// writing the same run never mix files. Returns the run folder.
pub fn write_run(
    out: &Path,
    spec: &RunSpec,
    result: &RunResult,
    times: Times,
    existing: Existing,
) -> Result<PathBuf, Error> {
    let id = spec::run_id(spec);
    let runs = out.join("runs");
    fs::create_dir_all(&runs).map_err(io_err(&runs))?;
    let partial = runs.join(format!("{id}.partial.{}-{}", lock::hostname(), std::process::id()));
    if partial.exists() {
        fs::remove_dir_all(&partial).map_err(io_err(&partial))?;
    }
    fs::create_dir(&partial).map_err(io_err(&partial))?;

    let spec_value: serde_json::Value =
        serde_json::from_str(&spec::canonical_json(spec)).expect("canonical JSON parses");
    let mut spec_json = serde_json::to_string_pretty(&spec_value).expect("JSON serialises");
    spec_json.push('\n');
    write_synced(&partial.join(SPEC_JSON), spec_json.as_bytes())?;

    let episodes = episodes_csv(result);
    let tests = tests_csv(result);
    write_synced(&partial.join(EPISODES_CSV), episodes.as_bytes())?;
    write_synced(&partial.join(TESTS_CSV), tests.as_bytes())?;
    write_synced(&partial.join(TIMES_CSV), times_csv(&times).as_bytes())?;
    if let Some(log) = &result.log {
        write_synced(&partial.join(crate::program::LOG_FILE), log.as_bytes())?;
    }
    // A program's working folder, with what it wrote, goes with its run.
    let work = partial_dir(out, &id).join(crate::program::WORK_DIR);
    if work.is_dir() {
        fs::rename(&work, partial.join(crate::program::WORK_DIR)).map_err(io_err(&work))?;
    }
    let tb = partial.join(TENSORBOARD_DIR);
    fs::create_dir(&tb).map_err(io_err(&tb))?;
    let events = crate::tensorboard::run_events(result, times.started, &times.episode_ends);
    write_synced(&tb.join(crate::tensorboard::file_name(times.started)), &events)?;

    let elapsed = times.finished.duration_since(times.started).unwrap_or_default();
    let info = RunInfo {
        id: id.clone(),
        status: if result.failure.is_none() { Status::Completed } else { Status::Failed },
        reason: result.failure.clone(),
        episodes_done: result.episodes.len(),
        started: humantime::format_rfc3339_millis(times.started).to_string(),
        finished: humantime::format_rfc3339_millis(times.finished).to_string(),
        duration_s: elapsed.as_secs_f64(),
        sha256: BTreeMap::from([
            (EPISODES_CSV.to_owned(), sha256_hex(episodes.as_bytes())),
            (TESTS_CSV.to_owned(), sha256_hex(tests.as_bytes())),
        ]),
        versions: Versions {
            rlsweep: provenance::RLSWEEP_VERSION.to_owned(),
            libtorch: provenance::LIBTORCH_VERSION.to_owned(),
            format: spec::FORMAT_VERSION,
            trajectory: spec::TRAJECTORY_VERSION,
        },
        cpu: provenance::cpu(),
    };
    let mut info_json = serde_json::to_string_pretty(&info).expect("run info serialises");
    info_json.push('\n');
    write_synced(&partial.join(RUN_JSON), info_json.as_bytes())?;

    let dir = run_dir(out, &id);
    // A rename onto a non-empty folder fails: exactly one of two writers wins.
    if fs::rename(&partial, &dir).is_err() {
        if existing == Existing::Keep && is_complete(out, &id) {
            fs::remove_dir_all(&partial).map_err(io_err(&partial))?;
        } else {
            // Move the old folder aside first, then put ours in its place.
            let old = runs.join(format!("{id}.replaced-{}", std::process::id()));
            fs::rename(&dir, &old).map_err(io_err(&dir))?;
            fs::rename(&partial, &dir).map_err(io_err(&dir))?;
            fs::remove_dir_all(&old).map_err(io_err(&old))?;
        }
    }
    // The in-flight folder (lock, checkpoints) of begin_run has done its work.
    let _ = fs::remove_dir_all(partial_dir(out, &id));
    // Make the rename itself durable.
    if let Ok(d) = File::open(&runs) {
        let _ = d.sync_all();
    }
    Ok(dir)
}

/// The copy of the sweep file in a sweep folder.
pub const SWEEP_YAML: &str = "sweep.yaml";
/// Every planned run with its id and resolved spec.
pub const PLAN_JSON: &str = "plan.json";

/// Writes `contents` to `path` through a temporary file and a rename, so a
/// reader never sees half a file.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    write_synced(&tmp, contents)?;
    fs::rename(&tmp, path).map_err(io_err(path))
}

/// Makes `out` a sweep folder: writes sweep.yaml and plan.json, and removes
/// what killed runs left behind — `.partial` folders of runs nobody trains
/// (kept when they hold a checkpoint: the run resumes from it), half-written
/// run folders, folders a replacement moved aside.
pub fn prepare_sweep_dir(out: &Path, sweep: &crate::spec::sweep::Sweep, source: &str) -> Result<(), Error> {
    let runs = out.join("runs");
    fs::create_dir_all(&runs).map_err(io_err(&runs))?;
    write_atomic(&out.join(SWEEP_YAML), source.as_bytes())?;
    let mut plan = serde_json::to_string_pretty(sweep).expect("a sweep serialises");
    plan.push('\n');
    write_atomic(&out.join(PLAN_JSON), plan.as_bytes())?;
    for entry in fs::read_dir(&runs).map_err(io_err(&runs))?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if !(name.contains(".partial") || name.contains(".replaced-")) {
            continue;
        }
        let id = name.split('.').next().unwrap_or_default();
        if lock::is_held(&partial_dir(out, id).join(RUN_LOCK)) {
            continue; // trained right now (another process, another node)
        }
        let path = entry.path();
        if name.ends_with(".partial") && checkpoint::episode_in(&path).is_some() {
            continue;
        }
        fs::remove_dir_all(&path).map_err(io_err(&path))?;
    }
    Ok(())
}

/// Reads the plan of a sweep folder ([`Error::NotASweepFolder`] without one).
pub fn read_plan(out: &Path) -> Result<crate::spec::sweep::Sweep, Error> {
    let path = out.join(PLAN_JSON);
    let text = fs::read_to_string(&path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => Error::NotASweepFolder { dir: out.to_owned() },
        _ => Error::ReadInput { path: path.clone(), source },
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Parse {
        path,
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })
}

/// The lock file in a run's `.partial` folder.
pub const RUN_LOCK: &str = "lock";

/// `<out>/runs/<id>.partial`: the in-flight folder of a run (lock, checkpoints).
pub fn partial_dir(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(format!("{id}.partial"))
}

/// A run this process trains: its `.partial` folder, locked until dropped.
#[derive(Debug)]
pub struct InFlight {
    dir: PathBuf,
    _lock: Lock,
}

impl InFlight {
    /// The `.partial` folder, where checkpoints go.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The newest usable checkpoint of run `id` here; each unusable one is
    /// reported on stderr (and the one before it, or a fresh start, is used).
    pub fn resume(&self, id: &str) -> Option<crate::train::Resume> {
        let (_, bytes) = checkpoint::newest(&self.dir, id, spec::TRAJECTORY_VERSION, |path, why| {
            eprintln!("rlsweep: ignoring checkpoint {}: {why}", path.display());
        })?;
        let path = self.dir.join(checkpoint::FILE);
        Some(crate::train::Resume { path, bytes })
    }
}

/// What [`begin_run`] found.
#[derive(Debug)]
pub enum Begun {
    /// The run is this process's to train.
    Mine(InFlight),
    /// Another live process trains it (the lock's holder, as it wrote itself).
    Busy(String),
}

/// Marks a run as in flight: creates `runs/<id>.partial/` and takes its lock
/// (the folder goes with [`write_run`]; an abandoned one is cleaned, or
/// resumed from, by the next start).
pub fn begin_run(out: &Path, id: &str) -> Result<Begun, Error> {
    let partial = partial_dir(out, id);
    let path = partial.join(RUN_LOCK);
    let mut attempts = 0;
    let locked = loop {
        fs::create_dir_all(&partial).map_err(io_err(&partial))?;
        match lock::try_lock(&path) {
            // Another process's clean-up removed the folder between the two calls: again.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && attempts < 3 => attempts += 1,
            other => break other.map_err(io_err(&path))?,
        }
    };
    Ok(match locked {
        Ok(lock) => Begun::Mine(InFlight { dir: partial, _lock: lock }),
        Err(owner) => Begun::Busy(owner),
    })
}

/// The sweep folder's writer lock.
pub const SWEEP_LOCK: &str = "sweep.lock";

/// Takes `out`'s writer lock (creating `out`): one `rlsweep sweep` per folder.
/// [`Error::SweepBusy`] names the live holder; a killed holder leaves no lock.
pub fn lock_sweep(out: &Path) -> Result<Lock, Error> {
    fs::create_dir_all(out).map_err(io_err(out))?;
    let path = out.join(SWEEP_LOCK);
    match lock::try_lock(&path).map_err(io_err(&path))? {
        Ok(lock) => Ok(lock),
        Err(owner) => Err(Error::SweepBusy { dir: out.to_owned(), owner }),
    }
}

/// Where a run of a sweep folder stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// Complete: counts as done.
    Done,
    /// Finished with status failed.
    Failed,
    /// A run folder whose files do not match its run.json (see [`integrity`]).
    Corrupt,
    /// Being trained: its `.partial` folder is locked by a live process.
    Running,
    /// Started and left: a `.partial` folder nobody holds, with the episode of
    /// its newest checkpoint (the next start resumes there) or none.
    Abandoned {
        /// Episodes done in the newest checkpoint.
        checkpoint: Option<usize>,
    },
    /// Not started.
    Todo,
}

/// The state of run `id` in `out`.
pub fn run_state(out: &Path, id: &str) -> RunState {
    match integrity::inspect(out, id) {
        Stored::Intact(info) if info.status == Status::Completed => RunState::Done,
        _ if lock::is_held(&partial_dir(out, id).join(RUN_LOCK)) => RunState::Running,
        _ if partial_dir(out, id).is_dir() => {
            RunState::Abandoned { checkpoint: checkpoint::episode_in(&partial_dir(out, id)) }
        }
        Stored::Intact(_) => RunState::Failed,
        Stored::Corrupt(_) => RunState::Corrupt,
        Stored::Absent => RunState::Todo,
    }
}

/// The integrity record of a sweep folder.
pub const MANIFEST_JSON: &str = "manifest.json";

/// Writes manifest.json: the SHA-256 of every file of the folder (but itself),
/// by path relative to the folder, sorted.
pub fn write_manifest(out: &Path) -> Result<(), Error> {
    let mut files = BTreeMap::new();
    let mut stack = vec![out.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in fs::read_dir(&dir).map_err(io_err(&dir))?.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            if path.is_dir() {
                if !name.ends_with(".partial") {
                    stack.push(path);
                }
            } else if path != out.join(MANIFEST_JSON) && path != out.join(SWEEP_LOCK) && !name.contains(".tmp-") {
                let bytes = fs::read(&path).map_err(io_err(&path))?;
                let rel = path.strip_prefix(out).unwrap_or(&path).to_string_lossy().into_owned();
                files.insert(rel, sha256_hex(&bytes));
            }
        }
    }
    let mut json = serde_json::to_string_pretty(&serde_json::json!({ "sha256": files })).expect("serialises");
    json.push('\n');
    write_atomic(&out.join(MANIFEST_JSON), json.as_bytes())
}
