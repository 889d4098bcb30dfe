//! Training one run into a sweep folder — the one path of `rlsweep run` and
//! of a sweep's workers: take the run's lock, resume from its checkpoint,
//! time every episode (times.csv), keep the checkpoint after the last episode
//! for a longer run to continue from (a search's rung), and write its folder.
//! A training error or a panic is the run's failure, written with its reason.

use crate::spec::{run_id, short_id, RunSpec};
use crate::store::{self, Existing};
use crate::train::{self, Control, Ended, Progress, RunResult};
use crate::Error;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};

/// How training a stored run ended.
#[derive(Debug)]
pub enum Trained {
    /// Its folder is written: complete, or failed with `failure`; `seconds` of training in all processes.
    Written { dir: PathBuf, seconds: f64, failure: Option<String> },
    /// Stopped by a signal after `episode`, with the checkpoint it wrote, if any.
    Stopped { episode: usize, checkpoint: Option<PathBuf> },
    /// Another process holds its lock (who, as the lock says).
    Busy(String),
}

/// Trains `spec` into `out` (written over a stored run as `existing` says),
/// keeping the last checkpoint when `keep_checkpoint`. `started` hears the
/// episode it resumes after (`None`: from the first), `progress` every episode.
pub fn train(
    spec: &RunSpec,
    out: &Path,
    existing: Existing,
    keep_checkpoint: bool,
    started: impl FnOnce(Option<usize>),
    mut progress: impl FnMut(Progress),
) -> Result<Trained, Error> {
    let id = run_id(spec);
    let in_flight = match store::begin_run(out, &id)? {
        store::Begun::Mine(in_flight) => in_flight,
        store::Begun::Busy(owner) => return Ok(Trained::Busy(owner)),
    };
    let resume = in_flight.resume(&id);
    started(resume.as_ref().and_then(|r| crate::checkpoint::decode(&r.bytes).ok()).map(|(h, _)| h.episode));
    let mut clock = store::RunClock::start(in_flight.dir());
    let trained = std::panic::catch_unwind(AssertUnwindSafe(|| {
        let control = Control {
            stop: crate::signals::stop_flag(),
            checkpoints: Some(in_flight.dir()),
            resume,
            checkpoint_last: keep_checkpoint,
        };
        let timed = |p: Progress| {
            clock.episode(&p);
            progress(p)
        };
        train::train_with(spec, timed, control)
    }));
    let result = match trained {
        Ok(Ok(Ended::Finished(result))) => result,
        Ok(Ok(Ended::Stopped { episode, checkpoint })) => return Ok(Trained::Stopped { episode, checkpoint }),
        Ok(Err(e)) => failed(e.to_string()),
        Err(panic) => failed(format!("panicked: {}", panic_message(&panic))),
    };
    if keep_checkpoint && result.failure.is_none() {
        if let Err(e) = store::in_flight::keep_last_checkpoint(out, &id, &in_flight) {
            // The longer run that would continue it trains from the start instead.
            eprintln!("rlsweep: run {}: its last checkpoint is not kept: {e}", short_id(&id));
        }
    }
    let times = clock.finish();
    let seconds = times.duration_s();
    let failure = result.failure.clone();
    let dir = store::write_run(out, spec, &result, times, existing)?;
    Ok(Trained::Written { dir, seconds, failure })
}

fn failed(reason: String) -> RunResult {
    RunResult { failure: Some(reason), ..RunResult::default() }
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}
