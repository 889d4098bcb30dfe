//! The library's error type, and the exit code each kind maps to.

/// Everything a command can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A subcommand that a later stage of the project fills in.
    #[error("`rlsweep {0}` is not implemented yet")]
    NotImplemented(&'static str),
    /// An unknown environment id.
    #[error("unknown environment `{given}`; valid choices: {}", crate::envs::EnvId::NAMES.join(", "))]
    UnknownEnv { given: String },
}

impl Error {
    /// Exit code: 2 for bad input (and commands not there yet), 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::NotImplemented(_) | Error::UnknownEnv { .. } => 2,
        }
    }
}
