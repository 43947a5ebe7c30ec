//! The library's two error kinds as Python exceptions: [`confmap::Error::Input`] (the command
//! line's exit 2) is an `InputError`, a `ValueError`; [`confmap::Error::Runtime`] (exit 1) is a
//! `Failure`, a `RuntimeError`, or the subclass that names where it came from. The message is
//! the library's, the one the command line prints after `error: `.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    confmap,
    InputError,
    PyValueError,
    "Bad input: a scene, a .cspace file or an argument (the command line's exit code 2). The message names the file, field or value."
);
create_exception!(
    confmap,
    Failure,
    PyRuntimeError,
    "A failure while doing valid work (the command line's exit code 1)."
);
create_exception!(
    confmap,
    GpuError,
    Failure,
    "backend=\"gpu\" found no usable adapter, or the GPU failed during the build."
);
create_exception!(
    confmap,
    NoPath,
    Failure,
    "CSpace.plan found no collision-free path between start and target."
);
create_exception!(
    confmap,
    WriteError,
    Failure,
    "Writing an output file failed (nothing is left under its name)."
);

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("Failure", py.get_type::<Failure>())?;
    m.add("GpuError", py.get_type::<GpuError>())?;
    m.add("NoPath", py.get_type::<NoPath>())?;
    m.add("WriteError", py.get_type::<WriteError>())?;
    Ok(())
}

/// Which `Failure` subclass a runtime error of one call site becomes.
#[derive(Clone, Copy)]
pub enum Kind {
    Plain,
    Gpu,
    Write,
}

/// A library error as a Python exception; runtime errors become `kind`.
pub fn to_py_as(e: confmap::Error, kind: Kind) -> PyErr {
    match e {
        confmap::Error::Input(m) => InputError::new_err(m),
        confmap::Error::Runtime(m) => match kind {
            Kind::Plain => Failure::new_err(m),
            Kind::Gpu => GpuError::new_err(m),
            Kind::Write => WriteError::new_err(m),
        },
    }
}

/// A library error as a Python exception (`InputError` or `Failure`).
pub fn to_py(e: confmap::Error) -> PyErr {
    to_py_as(e, Kind::Plain)
}

/// `map_err(to_py)` in one word.
pub trait OrPy<T> {
    fn py_err(self) -> PyResult<T>;
}

impl<T> OrPy<T> for confmap::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}
