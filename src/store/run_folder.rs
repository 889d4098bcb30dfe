//! A finished run's folder: `runs/<id>/{spec.json, episodes.csv, tests.csv,
//! times.csv, run.json, tb/}` and how it is written.

use super::files::{io_err, sha256_hex, write_synced};
use super::in_flight::partial_dir;
use super::run_clock::TimeRow;
use super::{DIAGNOSTICS_CSV, EPISODES_CSV, RUN_JSON, SPEC_JSON, TENSORBOARD_DIR, TESTS_CSV, TIMES_CSV};
use crate::lock;
use crate::provenance::{self, Cpu};
use crate::spec::{self, RunSpec};
use crate::train::{Progress, RunResult, UpdateClock};
use crate::Error;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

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
    /// The libtorch whose BLAS computed the products (runs of numerics version 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub libtorch: Option<String>,
    /// [`provenance::NUMERICS_VERSION`] of the binary that trained the run (0,
    /// absent: the CPU's BLAS, whose bytes depend on the processor).
    #[serde(default)]
    pub numerics: u32,
    /// The path of the products that trained it (`scalar`, `avx2`, `avx512`):
    /// every path gives the same bytes, so this only says which one ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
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
    /// Wall-clock duration of training, in seconds: every process's, for a resumed run.
    pub duration_s: f64,
    /// Processes that trained the run, when more than one (it was resumed).
    #[serde(skip_serializing_if = "is_one", default = "one")]
    pub processes: usize,
    /// SHA-256 (hex) of episodes.csv and tests.csv.
    pub sha256: BTreeMap<String, String>,
    /// What the run's diagnostics warn of ([`crate::diagnostics::warnings`]), absent when nothing.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub warnings: Vec<String>,
    /// What produced the run.
    pub versions: Versions,
    /// The machine's CPU.
    pub cpu: Cpu,
}

/// Wall-clock span of a run.
#[derive(Debug, Clone)]
pub struct Times {
    /// When this process started training it.
    pub started: SystemTime,
    /// When it ended.
    pub finished: SystemTime,
    /// When each episode trained by this process ended (TensorBoard's wall time).
    pub episode_ends: Vec<EpisodeEnd>,
    /// times.csv's rows, every process's ([`super::RunClock`]).
    pub rows: Vec<TimeRow>,
    /// Seconds the earlier processes spent on the episodes this one continued from.
    pub earlier_s: f64,
    /// Processes that trained the run (1 unless it was resumed).
    pub processes: usize,
}

impl Times {
    /// The times of a run one process trained from its first episode, ending now.
    pub fn of_one_process(started: SystemTime, episode_ends: Vec<EpisodeEnd>) -> Self {
        let rows = episode_ends
            .iter()
            .map(|e| TimeRow {
                episode: e.episode,
                elapsed_s: e.at.duration_since(started).unwrap_or_default().as_secs_f64(),
                updates: e.updates.map(|u| (u.updates, u.seconds)),
            })
            .collect();
        Times { started, finished: SystemTime::now(), episode_ends, rows, earlier_s: 0.0, processes: 1 }
    }

    /// Seconds of training, every process's.
    pub fn duration_s(&self) -> f64 {
        self.earlier_s + self.finished.duration_since(self.started).unwrap_or_default().as_secs_f64()
    }
}

/// The end of one episode trained by this process.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeEnd {
    /// The episode.
    pub episode: usize,
    /// When it ended.
    pub at: SystemTime,
    /// This process's updates by then and their time (`None` for a program run).
    pub updates: Option<UpdateClock>,
}

impl EpisodeEnd {
    /// The episode `progress` reports, ending now.
    pub fn now(progress: &Progress) -> Self {
        EpisodeEnd { episode: progress.episode, at: SystemTime::now(), updates: progress.updates }
    }
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

fn one() -> usize {
    1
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

/// times.csv's header.
pub const TIMES_HEADER: &str = "episode,elapsed_s,updates,update_s\n";

/// times.csv: `episode,elapsed_s,updates,update_s`, a row for every episode
/// (a resumed run's earlier processes' included): seconds of training by its
/// end, and the updates done and seconds spent in them by then (empty for a
/// program run).
pub fn times_csv(times: &Times) -> String {
    let mut out = String::from(TIMES_HEADER);
    times.rows.iter().for_each(|r| out.push_str(&r.csv()));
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
    if !result.diagnostics.is_empty() {
        write_synced(&partial.join(DIAGNOSTICS_CSV), result.diagnostics.csv().as_bytes())?;
    }
    let warnings = crate::diagnostics::warnings(&result.diagnostics, spec);
    for w in &warnings {
        eprintln!("rlsweep: warning: run {}: {w}", &id[..12]);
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

    let info = RunInfo {
        id: id.clone(),
        status: if result.failure.is_none() { Status::Completed } else { Status::Failed },
        reason: result.failure.clone(),
        episodes_done: result.episodes.len(),
        started: humantime::format_rfc3339_millis(times.started).to_string(),
        finished: humantime::format_rfc3339_millis(times.finished).to_string(),
        duration_s: times.duration_s(),
        processes: times.processes,
        sha256: BTreeMap::from([
            (EPISODES_CSV.to_owned(), sha256_hex(episodes.as_bytes())),
            (TESTS_CSV.to_owned(), sha256_hex(tests.as_bytes())),
        ]),
        warnings,
        versions: Versions {
            rlsweep: provenance::RLSWEEP_VERSION.to_owned(),
            libtorch: None,
            numerics: provenance::NUMERICS_VERSION,
            kernel: Some(crate::agents::nn::gemm::kernel().name().to_owned()),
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
        if existing == Existing::Keep && super::is_complete(out, &id) {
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
