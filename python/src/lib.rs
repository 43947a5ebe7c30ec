//! `import confmap`: the confmap library as a Python module (issue 23). Every function here is
//! a thin door onto the library (`confmap::scene`, `confmap::engine`, `confmap::cspace`,
//! `confmap::plan`, `confmap::verify`): nothing is computed twice, so the bits, the files and
//! the error messages are the command line's.

use pyo3::prelude::*;

mod build;
mod cspace;
mod errors;
mod plan;
mod pyjson;
mod scene;

/// confmap: robot configuration spaces (C-spaces) from point clouds, path planning on them.
///
/// The same engine and files as the `confmap` command line:
///
/// - ``Scene.load(path)``: a scene TOML (URDF robots included), as ``confmap scene``.
/// - ``build(scene, backend="auto", clearance=False, certified=False, shard=None,
///   group=None, progress=None) -> CSpace``, as ``confmap build`` (the GIL is released).
/// - ``open(path) -> CSpace``: a ``.cspace`` file, memory-mapped (nothing read but the header).
/// - ``CSpace``: ``.axes .shape .occupancy .packed .clearance .header .query() .plan()
///   .save()``.
/// - ``verify(scene, cspace, samples=1000, seed=1) -> dict``, as ``confmap verify --json``.
///
/// Errors: ``InputError`` (a ``ValueError``) where the command line exits 2 (bad input),
/// ``Failure`` (a ``RuntimeError``) and its subclasses ``GpuError``, ``NoPath``, ``WriteError``
/// where it exits 1; the messages are the command line's.
#[pymodule]
#[pyo3(name = "confmap")]
fn confmap_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<cspace::CSpace>()?;
    m.add_function(wrap_pyfunction!(build::build, m)?)?;
    m.add_function(wrap_pyfunction!(cspace::open, m)?)?;
    m.add_function(wrap_pyfunction!(plan::verify, m)?)?;
    Ok(())
}
