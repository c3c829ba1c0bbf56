//! CLI errors and their exit codes: 2 for bad input, 1 for any other failure.

use grains::EngineError;
use std::fmt;

#[derive(Debug)]
pub enum CliError {
    BadInput(String),
    Failure(String),
    /// An `--until-steady` run that ended without meeting its criterion (a failure, exit 1;
    /// `--make-steady` records such a case instead of stopping).
    NotSteady(String),
    /// Stopped by a signal after writing a checkpoint: the message says where and how to
    /// resume; the exit code is the shell's convention, 128 + the signal's number.
    Interrupted {
        signal: i32,
        message: String,
    },
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failure(_) | CliError::NotSteady(_) => 1,
            CliError::Interrupted { signal, .. } => 128 + signal,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::BadInput(m)
            | CliError::Failure(m)
            | CliError::NotSteady(m)
            | CliError::Interrupted { message: m, .. } => write!(f, "{m}"),
        }
    }
}

impl From<EngineError> for CliError {
    fn from(e: EngineError) -> Self {
        if e.is_bad_input() {
            CliError::BadInput(e.to_string())
        } else {
            CliError::Failure(e.to_string())
        }
    }
}

pub type CliResult<T> = Result<T, CliError>;

/// An I/O failure on `path`, as a failure (exit 1).
pub fn io_failure(path: &std::path::Path, e: std::io::Error) -> CliError {
    CliError::Failure(format!("{}: {e}", path.display()))
}
