//! The store: a sweep folder and its run folders,
//! `runs/<id>/{spec.json, episodes.csv, tests.csv, times.csv, run.json, tb/}`
//! (and `diagnostics.csv` where the agent records some).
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
//!
//! The module owns both folders and how they are written: [`run_folder`]
//! (a finished run), [`in_flight`] (a run while it trains), [`run_clock`] (its
//! time across the processes that train it), [`sweep_folder`]
//! (plan, lock, manifest), [`files`] (synced and atomic writes), and
//! [`state`] (the one [`RunState`] of a stored run, hash checks included).

pub mod files;
pub mod in_flight;
pub mod run_clock;
pub mod run_folder;
pub mod state;
pub mod sweep_folder;

pub use files::{sha256_hex, write_atomic, AtomicFile};
pub use in_flight::{begin_run, kept_checkpoint, kept_dir, partial_dir, Begun, InFlight, RUN_LOCK};
pub use run_clock::{RunClock, TimeRow};
pub use run_folder::{
    episodes_csv, read_info, run_dir, tests_csv, times_csv, write_run, EpisodeEnd, Existing, RunInfo, Status, Times,
    Versions,
};
pub use state::{is_complete, run_state, stale, stored, stored_read, CheckedFiles, RunState};
pub use sweep_folder::{
    hash_run_files, lock_sweep, prepare_sweep_dir, read_plan, write_manifest, write_manifest_with, MANIFEST_JSON,
    PLAN_JSON, SWEEP_LOCK, SWEEP_YAML,
};

/// File names inside a run folder.
pub const SPEC_JSON: &str = "spec.json";
/// Per-episode training records.
pub const EPISODES_CSV: &str = "episodes.csv";
/// Per-test-phase records.
pub const TESTS_CSV: &str = "tests.csv";
/// When each episode ended, in seconds since the run started (wall-clock: not hashed, not reproducible).
pub const TIMES_CSV: &str = "times.csv";
/// What a run recorded beside its trajectory ([`crate::diagnostics`]; D4PG runs only, not hashed).
pub const DIAGNOSTICS_CSV: &str = "diagnostics.csv";
/// TensorBoard event files of a run, under `runs/<id>/`.
pub const TENSORBOARD_DIR: &str = "tb";
/// Status, times, hashes, provenance.
pub const RUN_JSON: &str = "run.json";
