//! `grains._engine`: the engine driven from Python. A scene (`Scene`: a built-in or a TOML
//! spec, set through the engine's typed settings table), a world stepped with the GIL released
//! (`Simulation`), its state as numpy arrays, checkpoints as bytes or files, the state digest
//! the CLI prints, and the engine's averaging with its fields. Every engine error becomes a
//! Python exception carrying the engine's one-line message (`error.rs`).

mod error;
mod fields;
mod readers;
mod scene;
mod simulation;

use pyo3::prelude::*;

#[pymodule]
fn _engine(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GrainsError", py.get_type::<error::GrainsError>())?;
    m.add("InputError", py.get_type::<error::InputError>())?;
    m.add("FaultError", py.get_type::<error::FaultError>())?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_function(wrap_pyfunction!(readers::checkpoint_clock, m)?)?;
    m.add_function(wrap_pyfunction!(readers::check_accumulator, m)?)?;
    m.add("FIELD_NAMES", grains::cg::fields::FIELD_NAMES.to_vec())?;
    Ok(())
}
