//! What the Python readers (`grains.io`) ask the engine: a checkpoint's clock (its dt comes from
//! the lightest mobile pair's collision time, so only a restored world knows it) and the
//! engine's checks of a file (its seal and content validators), so Python never re-implements
//! either.

use crate::error::to_py;
use grains::cg::Accumulator;
use grains::{Checkpoint, World};
use pyo3::prelude::*;

/// A checkpoint's (step, time, dt), from the world it restores to (refusing, with the
/// engine's message, a file `grains resume` would refuse).
#[pyfunction]
pub fn checkpoint_clock(data: &[u8]) -> PyResult<(u64, f64, f64)> {
    let ck = Checkpoint::decode(data).map_err(to_py)?;
    let world = World::restore(&ck).map_err(to_py)?;
    Ok((world.step_number(), world.time(), world.dt()))
}

/// Refuses (InputError, the engine's message) an accumulator `grains fields` would refuse.
#[pyfunction]
pub fn check_accumulator(data: &[u8]) -> PyResult<()> {
    Accumulator::decode(data).map(|_| ()).map_err(to_py)
}
