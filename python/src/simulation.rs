//! `Simulation`: a world of a scene, stepped from Python with the GIL released; its state as
//! numpy arrays; checkpoints to bytes or a file and back (the averaging rides along, as in
//! `grains run`); the state digest `grains run` prints; the engine's averaging and its fields.

use crate::error::{io, to_py, InputError};
use crate::scene::Scene;
use grains::cg::averaging::{Averaging, AveragingPlan, ATTACHMENT};
use grains::state_check::MAX_STEP;
use grains::{Checkpoint, EngineError, SceneSpec, World};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::{Path, PathBuf};

/// A running world of a scene, with its averaging when one was started.
#[pyclass(module = "grains._engine")]
pub struct Simulation {
    spec: SceneSpec,
    world: World,
    averaging: Option<Averaging>,
}

impl Simulation {
    /// The simulation a checkpoint's bytes describe (`grains resume`'s restore: the world,
    /// and the averaging it carries, checked against its scene).
    fn from_bytes(bytes: &[u8]) -> Result<Simulation, grains::EngineError> {
        let ck = Checkpoint::decode(bytes)?;
        let world = World::restore(&ck)?;
        let averaging = ck
            .attachment(ATTACHMENT)
            .map(Averaging::decode)
            .transpose()?;
        if let Some(a) = &averaging {
            a.validate_for(&ck.spec)?;
        }
        Ok(Simulation {
            spec: ck.spec,
            world,
            averaging,
        })
    }

    fn checkpoint_bytes(&self) -> Vec<u8> {
        let attachments = self
            .averaging
            .iter()
            .map(|a| (ATTACHMENT.to_string(), a.encode()))
            .collect();
        self.world.checkpoint(&self.spec, attachments).encode()
    }

    fn averaging(&self) -> PyResult<&Averaging> {
        self.averaging
            .as_ref()
            .ok_or_else(|| InputError::new_err("no averaging: call start_averaging first"))
    }

    /// One column per particle (mobile first, then fixed), as a numpy array.
    fn column<'py, T: numpy::Element>(
        &self,
        py: Python<'py>,
        f: impl Fn(usize) -> T,
    ) -> Bound<'py, PyArray1<T>> {
        (0..self.world.particles().len())
            .map(f)
            .collect::<Vec<T>>()
            .into_pyarray(py)
    }

    /// An (N, 2) array of one vector per particle.
    fn pairs<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(usize) -> [f64; 2],
    ) -> Bound<'py, PyArray2<f64>> {
        let n = self.world.particles().len();
        let flat: Vec<f64> = (0..n).flat_map(f).collect();
        Array2::from_shape_vec((n, 2), flat)
            .expect("n rows of 2")
            .into_pyarray(py)
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename: a reader never sees half a
/// file.
fn write_atomic(path: &Path, bytes: &[u8]) -> PyResult<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io(path, e))
}

#[pymethods]
impl Simulation {
    /// Builds the scene's world at step 0 (its preparation, as `grains run --scene` does).
    #[new]
    fn new(scene: PyRef<'_, Scene>) -> PyResult<Simulation> {
        let spec = scene.spec.clone();
        let world = spec.build().map_err(to_py)?;
        Ok(Simulation {
            spec,
            world,
            averaging: None,
        })
    }

    /// The simulation a checkpoint's bytes hold (`checkpoint()` writes them), ready to continue
    /// bit for bit.
    #[staticmethod]
    fn restore(data: &[u8]) -> PyResult<Simulation> {
        Simulation::from_bytes(data).map_err(to_py)
    }

    /// The simulation a checkpoint file holds (a run's state.ckpt, or one `save` wrote).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Simulation> {
        let bytes = std::fs::read(&path).map_err(|e| io(&path, e))?;
        Simulation::from_bytes(&bytes)
            .map_err(|e| InputError::new_err(format!("{}: {e}", path.display())))
    }

    /// Advances `n` steps with the GIL released (sampling on schedule while averaging). On a
    /// fault FaultError is raised and the state is the one found faulty.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        // The step bound every checkpoint keeps (a state past it is refused on restore).
        let from = self.world.step_number();
        if from.checked_add(n).is_none_or(|end| end > MAX_STEP) {
            return Err(to_py(EngineError::input(
                "steps",
                n,
                &format!("a run ending at step 2^53 ({MAX_STEP}) or before (now at step {from})"),
            )));
        }
        let world = &mut self.world;
        let averaging = self.averaging.as_mut();
        py.detach(move || match averaging {
            Some(a) => a.run(world, n),
            None => world.run(n),
        })
        .map_err(to_py)
    }

    /// Steps taken since step 0.
    #[getter]
    fn step_number(&self) -> u64 {
        self.world.step_number()
    }

    /// Simulated time, step × dt, in sqrt(d/g).
    #[getter]
    fn time(&self) -> f64 {
        self.world.time()
    }

    /// The timestep, in sqrt(d/g).
    #[getter]
    fn dt(&self) -> f64 {
        self.world.dt()
    }

    /// Number of mobile grains (the first `n_mobile` rows of every array).
    #[getter]
    fn n_mobile(&self) -> usize {
        self.world.particles().n_mobile
    }

    /// Grains discharged and reinserted since step 0 (the silo).
    #[getter]
    fn discharged(&self) -> u64 {
        self.world.discharged()
    }

    /// The scene this simulation runs.
    #[getter]
    fn scene(&self) -> Scene {
        Scene {
            spec: self.spec.clone(),
        }
    }

    /// Centres, (N, 2), in d (x not wrapped into the periodic cell).
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let b = &self.world.particles().bodies;
        self.pairs(py, |k| b[k].pos.to_array())
    }

    /// Velocities, (N, 2), in sqrt(g d).
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let b = &self.world.particles().bodies;
        self.pairs(py, |k| b[k].vel.to_array())
    }

    /// Angular velocities, (N,), in sqrt(g/d).
    fn omega<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = &self.world.particles().bodies;
        self.column(py, |k| b[k].omega)
    }

    /// Radii, (N,), in d.
    fn radius<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b = &self.world.particles().bodies;
        self.column(py, |k| b[k].radius)
    }

    /// Stable particle ids from 1, as in every file grains writes, (N,).
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let ids = &self.world.particles().ids;
        self.column(py, |k| ids[k] + 1)
    }

    /// Whether each particle is fixed (the rows from `n_mobile` on), (N,).
    fn fixed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let n_mobile = self.world.particles().n_mobile;
        self.column(py, |k| k >= n_mobile)
    }

    /// The state digest (64 hex characters): what `grains run` prints after `digest`, and
    /// `grains digest` of the checkpoint.
    fn digest(&self) -> String {
        self.world.digest()
    }

    /// The checkpoint's bytes (a state.ckpt; the averaging attached when one runs).
    fn checkpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.checkpoint_bytes())
    }

    /// Writes the checkpoint to `path` (readable by `grains resume`, `grains digest`).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        write_atomic(&path, &self.checkpoint_bytes())
    }

    /// Starts the engine's averaging at the current step (`grains run --settle --average`):
    /// `settle` then `average` units of simulated time, a snapshot every `sample_every`, on
    /// a kernel of width `cg_width` d (`kernel`: "box", "gaussian" or "lucy"; nodes `spacing`
    /// apart, default the width: `--kernel`, `--spacing`), errors from `time_blocks` time blocks.
    #[pyo3(signature = (average, settle = 0.0, sample_every = 0.1, cg_width = 1.0, time_blocks = 10, kernel = "box", spacing = None))]
    #[allow(clippy::too_many_arguments)]
    fn start_averaging(
        &mut self,
        average: f64,
        settle: f64,
        sample_every: f64,
        cg_width: f64,
        time_blocks: u64,
        kernel: &str,
        spacing: Option<f64>,
    ) -> PyResult<()> {
        if self.averaging.is_some() {
            return Err(InputError::new_err(
                "already averaging: one averaging per simulation (as a run's cg.acc)",
            ));
        }
        let plan = AveragingPlan {
            settle_time: settle,
            average_time: average,
            sample_every,
            cg_width,
            kernel: grains::cg::kernel::KernelShape::parse(kernel).map_err(to_py)?,
            spacing,
            time_blocks,
            steady: None,
            steady_reference: None,
        };
        let averaging = Averaging::new(&self.spec, &self.world, &plan).map_err(to_py)?;
        self.averaging = Some(averaging);
        Ok(())
    }

    /// Steps left to the end of the averaging (None: no averaging started).
    #[getter]
    fn averaging_steps_left(&self) -> Option<u64> {
        self.averaging
            .as_ref()
            .map(|a| a.remaining_steps(&self.world))
    }

    /// The accumulator's bytes (a cg.acc, readable by `grains fields`).
    fn accumulator<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(py, &self.averaging()?.acc.encode()))
    }

    /// Writes the accumulator to `path` (a cg.acc).
    fn save_accumulator(&self, path: PathBuf) -> PyResult<()> {
        write_atomic(&path, &self.averaging()?.acc.encode())
    }

    /// The averaged fields so far, as `grains.Fields` (the columns of fields.csv but `keep`).
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::fields::to_python(py, &self.averaging()?.acc, self.spec.material.density)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(kind={:?}, step={}, grains={})",
            self.spec.kind().name(),
            self.world.step_number(),
            self.world.particles().n_mobile
        )
    }
}
