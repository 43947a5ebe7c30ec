//! `confmap.Scene`: a loaded scene ([`confmap::scene::Scene::load`]), shown as
//! `confmap scene --json` shows it.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;

use crate::errors::OrPy;

/// A scene: joints, bodies (sample points) and checked pairs, loaded and validated.
///
/// ``Scene.load(path)`` reads a scene TOML (contract §1) and every mesh, point cloud and URDF
/// robot it names (§7), with the checks and messages of ``confmap scene``; bad input raises
/// ``InputError``. ``.joints``, ``.bodies`` and ``.pairs`` are what ``confmap scene --json``
/// prints under those keys.
#[pyclass(frozen, module = "confmap")]
pub struct Scene {
    pub inner: Arc<confmap::scene::Scene>,
}

impl Scene {
    fn described<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let v = confmap::cli::scene::describe(&self.inner);
        crate::pyjson::to_py(py, &v[key])
    }
}

#[pymethods]
impl Scene {
    /// Load a scene TOML (str or os.PathLike). The GIL is released while meshes load.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        let s = py.detach(|| confmap::scene::Scene::load(&path)).py_err()?;
        Ok(Scene { inner: Arc::new(s) })
    }

    /// The scene's ``name`` (the default output is ``out/<name>.cspace``).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The scene file it was loaded from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    /// SHA-256 of the scene file (a ``.cspace`` header's ``scene_sha256``).
    #[getter]
    fn sha256(&self) -> &str {
        &self.inner.sha256
    }

    /// Joints in axis order: list of dicts ``name, parent, axis, pivot, grid``.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.described(py, "joints")
    }

    /// Bodies: list of dicts ``name, joint, points, source``.
    #[getter]
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.described(py, "bodies")
    }

    /// Checked pairs: list of ``[body_a, body_b]`` names.
    #[getter]
    fn pairs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.described(py, "pairs")
    }

    /// The ``[[cspace]]`` group names (``build(..., group=NAME)``); empty for most scenes.
    #[getter]
    fn groups(&self) -> Vec<String> {
        self.inner.groups.iter().map(|g| g.name.clone()).collect()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "<confmap.Scene {:?}: {} joints, {} bodies, {} checked pairs, {} configurations>",
            s.name,
            s.joints.len(),
            s.bodies.len(),
            s.pairs.len(),
            s.axes().iter().map(|a| a.count as u128).product::<u128>()
        )
    }
}

/// A `Scene`, or a path to load one from.
pub fn scene_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Arc<confmap::scene::Scene>> {
    if let Ok(s) = obj.cast::<Scene>() {
        return Ok(s.get().inner.clone());
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err("scene: expected a confmap.Scene or a path")
    })?;
    Ok(Scene::load(py, path)?.inner)
}
