//! The engine's fields of an accumulator (`grains::cg::fields::Fields`) as a `grains.Fields`:
//! the columns `grains fields` writes to fields.csv (cell centres, samples, every field and its
//! standard error), one value per cell, cell-major (ix fastest).

use grains::cg::fields::{Fields, FIELD_NAMES, NF};
use grains::cg::Accumulator;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `grains.Fields(columns, nx, ny, blocks)` of `acc`, for grains of areal density `density`.
pub fn to_python<'py>(
    py: Python<'py>,
    acc: &Accumulator,
    density: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let f = Fields::from_accumulator(acc, density);
    let g = &f.grid;
    let cells = g.cells();
    let columns = PyDict::new(py);
    let centres: Vec<(f64, f64)> = (0..cells as u32)
        .map(|c| g.center(c % g.nx, c / g.nx))
        .collect();
    columns.set_item(
        "x",
        centres
            .iter()
            .map(|c| c.0)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    columns.set_item(
        "y",
        centres
            .iter()
            .map(|c| c.1)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    columns.set_item("samples", vec![f.samples as f64; cells].into_pyarray(py))?;
    for (k, name) in FIELD_NAMES.iter().enumerate() {
        let of = |v: &[f64]| (0..cells).map(|c| v[c * NF + k]).collect::<Vec<f64>>();
        columns.set_item(*name, of(&f.value).into_pyarray(py))?;
        columns.set_item(format!("{name}_err"), of(&f.error).into_pyarray(py))?;
    }
    py.import("grains.io")?
        .getattr("Fields")?
        .call1((columns, g.nx, g.ny, f.blocks))
}
