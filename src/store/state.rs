//! Where a stored run stands: one type for every question asked of a run
//! folder (does it count, did it fail, can it be trusted, is it being trained).
//!
//! A finished run folder counts only when its run.json reads, names the
//! folder's id, and every file it hashes is there with that SHA-256. Anything
//! else — an edited, truncated or half-deleted folder — is *corrupt*: never
//! aggregated, listed, and redone by the next `rlsweep sweep`.

use super::files::sha256_hex;
use super::in_flight::{partial_dir, RUN_LOCK};
use super::run_folder::{run_dir, RunInfo, Status};
use super::{EPISODES_CSV, RUN_JSON, TESTS_CSV};
use crate::{checkpoint, lock, spec};
use std::fs;
use std::path::Path;

/// Where one run of a sweep folder stands.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// A completed run whose files match its run.json: counts as done.
    Done(RunInfo),
    /// A finished run with status failed (its run.json says why).
    Failed(RunInfo),
    /// A run folder that cannot be trusted, and why.
    Corrupt(String),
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

impl RunState {
    /// The short name `rlsweep status` prints.
    pub fn name(&self) -> &'static str {
        match self {
            RunState::Done(_) => "done",
            RunState::Failed(_) => "failed",
            RunState::Corrupt(_) => "corrupt",
            RunState::Running => "running",
            RunState::Abandoned { .. } => "abandoned",
            RunState::Todo => "todo",
        }
    }

    /// The run.json of a finished run that can be trusted.
    pub fn info(&self) -> Option<&RunInfo> {
        match self {
            RunState::Done(info) | RunState::Failed(info) => Some(info),
            _ => None,
        }
    }
}

/// What the run folder `<out>/runs/<id>/` holds, looking at nothing else:
/// [`Done`](RunState::Done), [`Failed`](RunState::Failed),
/// [`Corrupt`](RunState::Corrupt) or, without a folder, [`Todo`](RunState::Todo).
/// Reads run.json and checks the SHA-256 of every file it lists (episodes.csv
/// and tests.csv).
pub fn stored(out: &Path, id: &str) -> RunState {
    stored_read(out, id).0
}

/// The files [`stored_read`] read of a finished run, as they matched their SHA-256.
#[derive(Debug, Clone)]
pub struct CheckedFiles {
    /// run.json's bytes.
    pub run_json: Vec<u8>,
    /// episodes.csv's bytes.
    pub episodes: Vec<u8>,
    /// tests.csv's bytes.
    pub tests: Vec<u8>,
}

/// [`stored`], with the files it read when the run is finished and intact,
/// so that a caller reads each file once.
pub fn stored_read(out: &Path, id: &str) -> (RunState, Option<CheckedFiles>) {
    let corrupt = |reason: String| (RunState::Corrupt(reason), None);
    let dir = run_dir(out, id);
    if !dir.is_dir() {
        return (RunState::Todo, None);
    }
    let run_json = match fs::read(dir.join(RUN_JSON)) {
        Ok(bytes) => bytes,
        Err(e) => return corrupt(format!("{RUN_JSON} cannot be read ({e})")),
    };
    let info: RunInfo = match serde_json::from_slice(&run_json) {
        Ok(info) => info,
        Err(e) => return corrupt(format!("{RUN_JSON} is malformed ({e})")),
    };
    if info.id != id {
        return corrupt(format!("{RUN_JSON} names run {}, not the folder's", info.id));
    }
    let mut files = [Vec::new(), Vec::new()];
    for (file, bytes) in [EPISODES_CSV, TESTS_CSV].into_iter().zip(&mut files) {
        let Some(expected) = info.sha256.get(file) else {
            return corrupt(format!("{RUN_JSON} has no SHA-256 for {file}"));
        };
        match fs::read(dir.join(file)) {
            Ok(read) if sha256_hex(&read) == *expected => *bytes = read,
            Ok(_) => return corrupt(format!("{file} does not match its SHA-256 in {RUN_JSON}")),
            Err(e) => return corrupt(format!("{file} cannot be read ({e})")),
        }
    }
    let [episodes, tests] = files;
    let state = match info.status {
        Status::Completed => RunState::Done(info),
        Status::Failed => RunState::Failed(info),
    };
    (state, Some(CheckedFiles { run_json, episodes, tests }))
}

/// The state of run `id` in `out`: [`stored`], unless a run not done is
/// being trained ([`Running`](RunState::Running)) or was left mid-way
/// ([`Abandoned`](RunState::Abandoned)).
pub fn run_state(out: &Path, id: &str) -> RunState {
    match stored(out, id) {
        done @ RunState::Done(_) => done,
        _ if lock::is_held(&partial_dir(out, id).join(RUN_LOCK)) => RunState::Running,
        _ if partial_dir(out, id).is_dir() => {
            RunState::Abandoned { checkpoint: checkpoint::episode_in(&partial_dir(out, id)) }
        }
        other => other,
    }
}

/// Whether `<out>/runs/<id>` holds a completed run whose files match its run.json.
pub fn is_complete(out: &Path, id: &str) -> bool {
    matches!(stored(out, id), RunState::Done(_))
}

/// Whether `<out>/runs/<id>` holds a completed run made by another trajectory
/// version than this binary's (the number it was made with).
pub fn stale(out: &Path, id: &str) -> Option<u32> {
    match stored(out, id) {
        RunState::Done(info) if info.versions.trajectory != spec::TRAJECTORY_VERSION => Some(info.versions.trajectory),
        _ => None,
    }
}
