//! The engine's one error type. Every message is a single line that names what is wrong, the
//! offending value and what is allowed, so the CLI can print it as is.

use std::fmt;

/// Every way the engine can refuse or stop; each message is one line.
#[derive(Clone, Debug, PartialEq)]
pub enum EngineError {
    /// A parameter outside its allowed range.
    Input {
        /// The parameter's name (as in scene files or on the command line).
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A scene or initial packing that cannot be simulated (overlaps, grains outside the domain…).
    Scene(String),
    /// The run became unphysical; the state before `step` is the last good one.
    Fault {
        /// The step the fault was found at.
        step: u64,
        /// Stable id of the offending disk (`Particles::ids`, not its array index).
        particle: u32,
        /// What went wrong, in words.
        cause: String,
    },
    /// A checkpoint or accumulator file that cannot be read.
    File(String),
    /// An analysis that cannot give an answer from valid data (a fit that does not converge).
    Analysis(String),
}

impl EngineError {
    /// An `Input` error: `field` had `value`, `allowed` says what it may be.
    pub fn input(field: &str, value: impl fmt::Display, allowed: &str) -> Self {
        let mut value = value.to_string();
        // A huge or tiny number written out in full (1e300 has 301 digits): in exponent form.
        if value.len() > 24 {
            if let Ok(x) = value.parse::<f64>() {
                value = format!("{x:e}");
            }
        }
        EngineError::Input {
            field: field.to_string(),
            value,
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
