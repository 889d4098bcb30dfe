//! A run while it trains: `runs/<id>.partial/`, holding its lock (the
//! trainer's pid and host; see [`crate::lock`]) and its checkpoints, or a
//! program run's log and working folder.

use super::files::io_err;
use crate::checkpoint;
use crate::lock::{self, Lock};
use crate::spec;
use crate::Error;
use std::fs;
use std::path::{Path, PathBuf};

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

/// `<out>/runs/<id>.last.partial/`: where a finished rung run of a search
/// keeps the checkpoint it wrote after its last episode, for the longer run
/// that continues it. Like an in-flight folder it is neither hashed, nor in
/// the manifest, nor committed, and a sweep's clean-up keeps it.
pub fn kept_dir(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(format!("{id}.last.partial"))
}

/// Moves the checkpoint written after the last episode from `in_flight` to
/// [`kept_dir`] (before [`super::write_run`] removes the in-flight folder).
pub fn keep_last_checkpoint(out: &Path, id: &str, in_flight: &InFlight) -> Result<(), Error> {
    let from = in_flight.dir.join(checkpoint::FILE);
    let dir = kept_dir(out, id);
    fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let to = dir.join(checkpoint::FILE);
    fs::rename(&from, &to).map_err(io_err(&from))
}

/// The checkpoint run `id` kept after its last episode, if any.
pub fn kept_checkpoint(out: &Path, id: &str) -> Option<Vec<u8>> {
    fs::read(kept_dir(out, id).join(checkpoint::FILE)).ok()
}
