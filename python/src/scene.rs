//! `Scene`: a scene spec, as `grains run --scene` builds it (a built-in by name, or a TOML
//! spec), changed through the engine's typed settings table (`grains::scene::settings`: the
//! keys `--set` takes, each checked against its type and range by the engine).

use crate::error::{io, to_py};
use grains::scene::settings::PARAMETERS;
use grains::scene::NumericsPreset;
use grains::{SceneKind, SceneSpec};
use pyo3::prelude::*;
use pyo3::types::PyBool;
use std::path::PathBuf;

/// A scene spec: what a run is made of (kind, grains, material, numerics, geometry, seed).
#[pyclass(module = "grains._engine", from_py_object)]
#[derive(Clone)]
pub struct Scene {
    pub spec: SceneSpec,
}

#[pymethods]
impl Scene {
    /// The built-in scene `name` (box | incline | intruder | silo | plane-shear).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Scene> {
        SceneSpec::builtin(name)
            .map(|spec| Scene { spec })
            .map_err(to_py)
    }

    /// A scene from the text of a scene TOML file (`grains scene show` writes one).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Scene> {
        SceneSpec::from_toml(text)
            .map(|spec| Scene { spec })
            .map_err(to_py)
    }

    /// A scene from a scene TOML file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Scene> {
        let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
        SceneSpec::from_toml(&text)
            .map(|spec| Scene { spec })
            .map_err(|e| crate::error::InputError::new_err(format!("{}: {e}", path.display())))
    }

    /// The names of the built-in scenes.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        SceneKind::ALL.iter().map(|k| k.name()).collect()
    }

    /// Every key `set` takes, with what it takes (the table `grains scene show --keys` prints).
    #[staticmethod]
    fn keys() -> Vec<(&'static str, &'static str)> {
        PARAMETERS.iter().map(|p| (p.key, p.allowed)).collect()
    }

    /// Sets one parameter, as `--set KEY=VALUE` does; the value may be a str, int, float or
    /// bool. A bad key or value raises InputError and leaves the scene as it was.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        // Python spells booleans True/False; the table takes true/false.
        let text = if value.is_instance_of::<PyBool>() {
            value.extract::<bool>()?.to_string()
        } else {
            value.str()?.to_string()
        };
        self.spec.set(key, &text).map_err(to_py)
    }

    /// The value of parameter `key` as `--set` spells it (None: unset, or not a parameter of
    /// this kind of scene); an unknown key raises InputError.
    fn get(&self, key: &str) -> PyResult<Option<String>> {
        let p = grains::scene::settings::parameter(key).map_err(to_py)?;
        Ok(p.current(&self.spec))
    }

    /// Applies a numerics preset (`--numerics`: fast | paper | …), then validates.
    fn numerics(&mut self, preset: &str) -> PyResult<()> {
        let preset = NumericsPreset::parse(preset).map_err(to_py)?;
        self.spec.apply_numerics(preset).map_err(to_py)
    }

    /// The kind of scene (its built-in name).
    #[getter]
    fn kind(&self) -> &'static str {
        self.spec.kind().name()
    }

    /// The spec as scene TOML (what `Scene.from_toml` reads back to the same spec).
    fn to_toml(&self) -> String {
        self.spec.to_toml()
    }

    fn __eq__(&self, other: &Scene) -> bool {
        self.spec == other.spec
    }

    fn __repr__(&self) -> String {
        format!("Scene(kind={:?}, n={})", self.kind(), self.spec.n)
    }
}
