//! The library's error type, and the exit code each kind maps to.

use crate::spec::yaml::Mark;
use std::fmt;
use std::path::PathBuf;

/// A problem at a place in an input file.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Located {
    /// Where (line and column, from 1).
    pub mark: Mark,
    /// What is wrong, with the valid choices where there are some.
    pub message: String,
}

/// Problems listed one per line as `file:line:column: message`.
struct Listing<'a>(&'a std::path::Path, &'a [Located]);

impl fmt::Display for Listing<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.1.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}:{}:{}: {}", self.0.display(), p.mark.line, p.mark.column, p.message)?;
        }
        Ok(())
    }
}

/// Exit status of a command stopped by a signal after checkpointing its runs
/// (BSD's EX_TEMPFAIL: "try again later"); the Slurm script requeues on it.
pub const STOPPED_EXIT: u8 = 75;

/// Everything a command can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An unknown environment id.
    #[error("unknown environment `{given}`; valid choices: {}", crate::envs::EnvId::NAMES.join(", "))]
    UnknownEnv { given: String },
    /// A file that cannot be parsed (JSON or YAML), located by line and column (1-based).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse { path: PathBuf, line: usize, column: usize, message: String },
    /// A sweep file with problems, all of them located.
    #[error("{} problem(s) in {}:\n{}", problems.len(), path.display(), Listing(path, problems))]
    BadSweep { path: PathBuf, problems: Vec<Located> },
    /// A run id (or prefix) that names no run of the plan.
    #[error("{}: no run has id `{given}`{}", path.display(), if *ambiguous { " as a unique prefix" } else { "" })]
    UnknownRun { path: PathBuf, given: String, ambiguous: bool },
    /// Stopped by a signal (SIGINT, SIGTERM, SIGUSR1): runs in flight were
    /// checkpointed at the end of their current episode.
    #[error("stopped: {done} run(s) finished this time, {checkpointed} checkpointed; run the same command again to continue")]
    Stopped { done: usize, checkpointed: usize },
    /// Another live process writes this sweep folder.
    #[error("{} is in use by another rlsweep ({owner}); wait for it, or stop it (Ctrl-C checkpoints its runs) and run again", dir.display())]
    SweepBusy { dir: PathBuf, owner: String },
    /// Another live process trains this run.
    #[error("run {id} is being trained by another process ({owner})")]
    RunBusy { id: String, owner: String },
    /// A search that cannot go on: every configuration of a rung failed, or
    /// the objective does not tell them apart. What is stored is kept.
    #[error("the search in {} ended at rung {rung}: {message}", dir.display())]
    SearchEnded { dir: PathBuf, rung: usize, message: String },
    /// Some runs of a sweep failed (each is recorded in its run.json).
    #[error("{} run(s) failed:\n{}", failed.len(), failed.join("\n"))]
    RunsFailed { failed: Vec<String> },
    /// A sweep whose pixel runs, `jobs` at a time, would need more memory than the machine has.
    #[error(
        "sweep {sweep}: {jobs} pixel run(s) in parallel would need {:.1} GB (their replays' pictures and encoder \
         passes), more than this machine's {:.1} GB: lower --jobs, replay_max_size or pixels.size",
        *needed as f64 / 1e9, *available as f64 / 1e9
    )]
    TooMuchMemory { sweep: String, jobs: usize, needed: u64, available: u64 },
    /// A stored file that cannot be read as what it should be (a CSV with a
    /// non-numeric cell or a missing column, a malformed JSON).
    #[error("{}: {message}", path.display())]
    BadData { path: PathBuf, message: String },
    /// A run file that parses but cannot be run: one `file:line:column: message`
    /// per problem.
    #[error("{} problem(s) in {}:\n{}", problems.len(), path.display(), problems.join("\n"))]
    InvalidSpec { path: PathBuf, problems: Vec<String> },
    /// A folder without plan.json given where a sweep output folder is expected.
    #[error("{} is not a sweep output folder (it has no plan.json); give the folder `rlsweep sweep` wrote, e.g. reports/<name>", dir.display())]
    NotASweepFolder { dir: PathBuf },
    /// Stored runs whose files do not match their run.json (`id: reason` each);
    /// everything else was done.
    #[error("{} stored run(s) are corrupt and were left out (`rlsweep sweep` redoes them):\n{}", runs.len(), runs.iter().map(|r| format!("  {r}")).collect::<Vec<_>>().join("\n"))]
    Corrupt { runs: Vec<String> },
    /// The regression check found configurations that regressed.
    #[error("{configs} configuration(s) regressed against the baseline (see the table above and check.json)")]
    Regressed { configs: usize },
    /// A baseline too weak to gate on: the drops it could detect are too large.
    #[error("refusing to write {}: a regression check against it would be too weak (--force writes it anyway):\n{}", path.display(), problems.iter().map(|p| format!("  {p}")).collect::<Vec<_>>().join("\n"))]
    WeakBaseline { path: PathBuf, problems: Vec<String> },
    /// `verify` re-ran runs whose CSVs differ from the stored ones.
    #[error("{runs} run(s) did not reproduce (see above)")]
    NotReproduced { runs: usize },
    /// The Slurm backend cannot submit: no sbatch, sbatch refused the job, or
    /// the output folder is not writable.
    #[error("{message}")]
    Slurm { message: String },
    /// An input file that cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    ReadInput {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing an output failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `RLSWEEP_KERNEL` names no path of this CPU's (the message names the choices).
    #[error("{0}")]
    Kernel(String),
    /// A run stopped before its end (diverged, non-finite loss or return); its
    /// folder holds everything written up to then, with the reason in run.json.
    #[error("run {id} failed: {reason} (outputs in {})", dir.display())]
    RunFailed { id: String, reason: String, dir: PathBuf },
}

impl Error {
    /// Exit code: 2 for bad input, [`STOPPED_EXIT`] when stopped and
    /// checkpointed, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::UnknownEnv { .. }
            | Error::NotASweepFolder { .. }
            | Error::Slurm { .. }
            | Error::Parse { .. }
            | Error::InvalidSpec { .. }
            | Error::ReadInput { .. }
            | Error::BadSweep { .. }
            | Error::UnknownRun { .. }
            | Error::WeakBaseline { .. }
            | Error::SweepBusy { .. }
            | Error::Kernel(_)
            | Error::BadData { .. }
            | Error::TooMuchMemory { .. } => 2,
            Error::Stopped { .. } => STOPPED_EXIT,
            Error::Io { .. }
            | Error::RunFailed { .. }
            | Error::RunBusy { .. }
            | Error::RunsFailed { .. }
            | Error::SearchEnded { .. }
            | Error::Corrupt { .. }
            | Error::Regressed { .. }
            | Error::NotReproduced { .. } => 1,
        }
    }
}
