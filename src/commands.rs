//! What each subcommand does, called by `main.rs` after parsing.

use crate::spec::{self, RunSpec};
use crate::store::{self, Times};
use crate::train::{self, Progress};
use crate::Error;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// Default output folder of `rlsweep run`.
pub const DEFAULT_RUN_OUT: &str = "reports/runs";

/// `rlsweep run SPEC [--out DIR] [--force]`: trains the run of a RunSpec file
/// (JSON or YAML) into `<out>/runs/<id>/`. A run already complete there is not
/// redone unless `force`. Returns the run folder; a run that fails is written
/// and reported as [`Error::RunFailed`].
pub fn run(spec_path: &Path, out: Option<&Path>, force: bool) -> Result<PathBuf, Error> {
    let spec = spec::load_run_spec(spec_path)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_RUN_OUT));
    let id = spec::run_id(&spec);
    if !force && store::is_complete(&out, &id) {
        eprintln!(
            "rlsweep: run {id} is already complete in {} (use --force to redo it)",
            out.display()
        );
        return Ok(store::run_dir(&out, &id));
    }
    eprintln!(
        "rlsweep: run {id}: {} {} {} seed {}",
        spec.algorithm, spec.replay, spec.env, spec.seed
    );
    train_and_store(&spec, &out, print_progress)
}

/// Trains `spec` and writes its folder under `out`; failures are written too.
pub fn train_and_store(spec: &RunSpec, out: &Path, progress: impl FnMut(Progress)) -> Result<PathBuf, Error> {
    let started = SystemTime::now();
    let result = train::train(spec, progress)?;
    let times = Times {
        started,
        finished: SystemTime::now(),
    };
    let dir = store::write_run(out, spec, &result, times)?;
    match result.failure {
        None => Ok(dir),
        Some(reason) => Err(Error::RunFailed {
            id: spec::run_id(spec),
            reason,
            dir,
        }),
    }
}

fn print_progress(p: Progress) {
    if let Some(test) = p.test_mean {
        eprintln!(
            "episode {:>4}/{}  return {:>10.2}  test mean {:>10.2}",
            p.episode, p.episodes, p.last_return, test
        );
    }
}
