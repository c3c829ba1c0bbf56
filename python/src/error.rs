//! The engine's errors as Python exceptions: `InputError` for what the caller gave (a bad key or
//! value, a corrupt file: the CLI's exit 2), `FaultError` for a run that became unphysical or
//! an analysis without an answer; both derive from `GrainsError`. The message is the engine's
//! one line, unchanged.

use grains::EngineError;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::PyErr;

create_exception!(
    _engine,
    GrainsError,
    PyException,
    "Any error of the grains engine."
);
create_exception!(
    _engine,
    InputError,
    GrainsError,
    "A bad parameter, scene or file (the CLI's exit 2)."
);
create_exception!(
    _engine,
    FaultError,
    GrainsError,
    "A run became unphysical, or an analysis has no answer."
);

/// The Python exception of an engine error.
pub fn to_py(e: EngineError) -> PyErr {
    if e.is_bad_input() {
        InputError::new_err(e.to_string())
    } else {
        FaultError::new_err(e.to_string())
    }
}

/// An error of the binding's own file I/O, named by its path (as the CLI names it).
pub fn io(path: &std::path::Path, e: std::io::Error) -> PyErr {
    InputError::new_err(format!("{}: {e}", path.display()))
}
