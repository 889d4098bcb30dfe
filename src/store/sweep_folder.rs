//! A sweep folder: its copy of the sweep file, its plan, its writer lock and
//! its manifest, and the clean-up of what killed runs left in `runs/`.

use super::files::{io_err, sha256_hex, write_atomic};
use super::in_flight::{partial_dir, RUN_LOCK};
use crate::checkpoint;
use crate::lock::{self, Lock};
use crate::Error;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The copy of the sweep file in a sweep folder.
pub const SWEEP_YAML: &str = "sweep.yaml";
/// Every planned run with its id and resolved spec.
pub const PLAN_JSON: &str = "plan.json";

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

/// The integrity record of a sweep folder.
pub const MANIFEST_JSON: &str = "manifest.json";

/// Writes manifest.json: the SHA-256 of every file of the folder (but itself),
/// by path relative to the folder, sorted.
pub fn write_manifest(out: &Path) -> Result<(), Error> {
    write_manifest_with(out, &BTreeMap::new())
}

/// SHA-256 of every file of the run folders (`runs/<id>/…`, in-flight
/// `.partial` folders left out) but those named in `skip` directly in a run
/// folder, by path; hashed in parallel.
pub fn hash_run_files(out: &Path, skip: &[&str]) -> Result<BTreeMap<PathBuf, String>, Error> {
    use rayon::prelude::*;
    let runs = out.join("runs");
    let folders: Vec<PathBuf> = match fs::read_dir(&runs) {
        Ok(entries) => entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir() && !p.to_string_lossy().ends_with(".partial"))
            .collect(),
        Err(_) => return Ok(BTreeMap::new()),
    };
    let hashed = folders
        .par_iter()
        .map(|folder| {
            let mut hashes = Vec::new();
            let mut stack = vec![folder.clone()];
            while let Some(dir) = stack.pop() {
                for entry in fs::read_dir(&dir).map_err(io_err(&dir))?.flatten() {
                    let (path, name) = (entry.path(), entry.file_name().to_string_lossy().into_owned());
                    if path.is_dir() {
                        stack.push(path);
                    } else if (dir != *folder || !skip.contains(&name.as_str())) && !name.contains(".tmp-") {
                        let bytes = fs::read(&path).map_err(io_err(&path))?;
                        hashes.push((path, sha256_hex(&bytes)));
                    }
                }
            }
            Ok(hashes)
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(hashed.into_iter().flatten().collect())
}

/// [`write_manifest`], taking the SHA-256 of the files in `known` (by path)
/// as given rather than reading them again.
pub fn write_manifest_with(out: &Path, known: &BTreeMap<PathBuf, String>) -> Result<(), Error> {
    use rayon::prelude::*;
    let mut paths = Vec::new();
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
                paths.push(path);
            }
        }
    }
    // Hashed in parallel; the map orders them.
    let files = paths
        .par_iter()
        .map(|path| {
            let rel = path.strip_prefix(out).unwrap_or(path).to_string_lossy().into_owned();
            if let Some(hash) = known.get(path) {
                return Ok((rel, hash.clone()));
            }
            let bytes = fs::read(path).map_err(io_err(path))?;
            Ok((rel, sha256_hex(&bytes)))
        })
        .collect::<Result<BTreeMap<String, String>, Error>>()?;
    #[derive(serde::Serialize)]
    struct Manifest<'a> {
        sha256: &'a BTreeMap<String, String>,
    }
    let mut json = serde_json::to_string_pretty(&Manifest { sha256: &files }).expect("serialises");
    json.push('\n');
    write_atomic(&out.join(MANIFEST_JSON), json.as_bytes())
}
