//! One pass over a sweep's run folders: each run's files are read once, in
//! parallel — checked against run.json's SHA-256, validated cell by cell,
//! parsed into curves — and hashed there for the manifest
//! ([`READ_FILES`]), so none is read again. Whole configurations are read a
//! batch at a time, so that only a batch's curves are held.

use super::efficiency::{self, RunCurves};
use super::reduced::Batch;
use super::StoredRun;
use crate::error::Error;
use crate::integrity;
use crate::spec::sweep::Sweep;
use crate::store::{self, RunState};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What one pass over the run folders gives.
pub struct ReadRuns {
    /// Every planned run with what is stored of it (no final returns yet), in plan order.
    pub runs: Vec<StoredRun>,
    /// SHA-256 of the [`READ_FILES`] of the complete runs, by path.
    pub hashes: BTreeMap<PathBuf, String>,
}

/// The files of a complete run's folder that the pass reads (and hashes).
pub const READ_FILES: [&str; 4] = [store::RUN_JSON, store::EPISODES_CSV, store::TESTS_CSV, store::TIMES_CSV];

/// Reads every run of `sweep` stored in `dir`, a batch of whole configurations
/// of at most `batch_runs` runs at a time (more when one configuration has
/// more; each batch's runs in parallel): `each` gets every batch's complete
/// runs with their curves, which are dropped after it.
pub fn read_runs<'a>(
    dir: &Path,
    sweep: &'a Sweep,
    batch_runs: usize,
    each: &mut dyn FnMut(&Batch<'a>) -> Result<(), Error>,
) -> Result<ReadRuns, Error> {
    use rayon::prelude::*;
    // Each configuration's runs in plan order, the configurations in the order they first appear.
    let mut configs: Vec<Vec<usize>> = Vec::new();
    let mut of_key: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (i, r) in sweep.runs.iter().enumerate() {
        let at = *of_key.entry(r.config_key.as_str()).or_insert_with(|| {
            configs.push(Vec::new());
            configs.len() - 1
        });
        configs[at].push(i);
    }
    let mut batches: Vec<Vec<usize>> = vec![Vec::new()];
    for runs in configs {
        let last = batches.last_mut().expect("one batch");
        if !last.is_empty() && last.len() + runs.len() > batch_runs {
            batches.push(runs);
        } else {
            last.extend(runs);
        }
    }
    let mut runs: Vec<Option<StoredRun>> = vec![None; sweep.runs.len()];
    let mut hashes = BTreeMap::new();
    for batch in batches {
        type Read = (usize, StoredRun, Option<(RunCurves, Vec<(PathBuf, String)>)>);
        let read: Vec<Read> = batch
            .par_iter()
            .map(|&i| {
                let planned = &sweep.runs[i];
                let (state, files) = store::stored_read(dir, &planned.id);
                let complete = match (&state, files) {
                    (RunState::Done(info), Some(files)) => Some(read_complete(dir, &planned.id, info, files)?),
                    _ => None,
                };
                Ok((i, StoredRun { planned: planned.clone(), state, final_return: None, score: None }, complete))
            })
            .collect::<Result<_, Error>>()?;
        let mut complete = Vec::new();
        for (i, run, read) in read {
            if let Some((c, h)) = read {
                complete.push((&sweep.runs[i], c));
                hashes.extend(h);
            }
            runs[i] = Some(run);
        }
        each(&complete)?;
    }
    Ok(ReadRuns { runs: runs.into_iter().map(|r| r.expect("every run read")).collect(), hashes })
}

/// A complete run's curves, and the hashes of its [`READ_FILES`].
fn read_complete(
    dir: &Path,
    id: &str,
    info: &store::RunInfo,
    files: store::CheckedFiles,
) -> Result<(RunCurves, Vec<(PathBuf, String)>), Error> {
    let run = store::run_dir(dir, id);
    let (episodes_path, tests_path) = (run.join(store::EPISODES_CSV), run.join(store::TESTS_CSV));
    let text = |path: &Path, bytes: Vec<u8>| {
        String::from_utf8(bytes).map_err(|_| Error::BadData { path: path.to_owned(), message: "not UTF-8 text".into() })
    };
    let (episodes, tests) = (text(&episodes_path, files.episodes)?, text(&tests_path, files.tests)?);
    // Hashes match, so these are the files as written; a CSV rlsweep did not
    // write (a hand-made folder) still gets a located error (file, line, column).
    integrity::check_csv_text(
        &episodes_path,
        &episodes,
        &["episode", "steps", "return", "running_mean_100"],
        "episode",
    )?;
    integrity::check_csv_text(&tests_path, &tests, &["episode", "mean", "std", "min", "max", "mean_steps"], "episode")?;
    let mut hashes = vec![(run.join(store::RUN_JSON), store::sha256_hex(&files.run_json))];
    for (path, file) in [(&episodes_path, store::EPISODES_CSV), (&tests_path, store::TESTS_CSV)] {
        // Equal to the file's own hash: stored_read checked it.
        hashes.push((path.clone(), info.sha256[file].clone()));
    }
    let times_path = run.join(store::TIMES_CSV);
    let times = std::fs::read(&times_path).ok().map(|bytes| {
        hashes.push((times_path.clone(), store::sha256_hex(&bytes)));
        String::from_utf8(bytes).ok()
    });
    let curves = efficiency::curves_of(&episodes_path, &episodes, &tests_path, &tests, times.flatten().as_deref())?;
    Ok((curves, hashes))
}
