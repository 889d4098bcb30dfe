//! The library's error type, and the exit code each kind maps to.

use std::path::PathBuf;

/// Everything a command can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A subcommand that a later stage of the project fills in.
    #[error("`rlsweep {0}` is not implemented yet")]
    NotImplemented(&'static str),
    /// An unknown environment id.
    #[error("unknown environment `{given}`; valid choices: {}", crate::envs::EnvId::NAMES.join(", "))]
    UnknownEnv { given: String },
    /// A file that cannot be parsed (JSON or YAML), located by line and column (1-based).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// A spec that parses but cannot be run.
    #[error("{}: invalid run spec:\n  - {}", path.display(), problems.join("\n  - "))]
    InvalidSpec { path: PathBuf, problems: Vec<String> },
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
    /// A libtorch call failed.
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    /// A run stopped before its end (diverged, non-finite loss or return); its
    /// folder holds everything written up to then, with the reason in run.json.
    #[error("run {id} failed: {reason} (outputs in {})", dir.display())]
    RunFailed { id: String, reason: String, dir: PathBuf },
}

impl Error {
    /// Exit code: 2 for bad input (and commands not there yet), 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::NotImplemented(_)
            | Error::UnknownEnv { .. }
            | Error::Parse { .. }
            | Error::InvalidSpec { .. }
            | Error::ReadInput { .. } => 2,
            Error::Io { .. } | Error::Torch(_) | Error::RunFailed { .. } => 1,
        }
    }
}
