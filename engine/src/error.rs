//! The engine's one error type. Every message is a single line that names what is wrong, the
//! offending value and what is allowed, so the CLI can print it as is.

use std::fmt;

#[derive(Clone, Debug, PartialEq)]
pub enum EngineError {
    /// A parameter outside its allowed range.
    Input {
        field: String,
        value: String,
        allowed: String,
    },
    /// A scene or initial packing that cannot be simulated (overlaps, grains outside the domain…).
    Scene(String),
    /// The run became unphysical; the state before `step` is the last good one.
    Fault {
        step: u64,
        particle: u32,
        cause: String,
    },
    /// A checkpoint or accumulator file that cannot be read.
    File(String),
    /// An analysis that cannot give an answer from valid data (a fit that does not converge).
    Analysis(String),
}

impl EngineError {
    pub fn input(field: &str, value: impl fmt::Display, allowed: &str) -> Self {
        EngineError::Input {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// True for errors caused by what the user gave (CLI exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            EngineError::Input { .. } | EngineError::Scene(_) | EngineError::File(_)
        )
    }
}

impl fmt::Display for EngineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EngineError::Input {
                field,
                value,
                allowed,
            } => write!(f, "invalid {field} = {value}: allowed {allowed}"),
            EngineError::Scene(msg) => write!(f, "invalid scene: {msg}"),
            EngineError::Fault {
                step,
                particle,
                cause,
            } => write!(
                f,
                "run stopped at step {step}: particle {particle}: {cause}"
            ),
            EngineError::File(msg) | EngineError::Analysis(msg) => write!(f, "{msg}"),
        }
    }
}

impl std::error::Error for EngineError {}
