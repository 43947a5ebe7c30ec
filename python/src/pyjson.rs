//! JSON values of the library (the objects `--json` prints) as Python objects, through the
//! standard `json` module, so a dict from here is exactly what `json.loads` of the command
//! line's output gives.

use pyo3::prelude::*;

pub fn to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).expect("a serde_json::Value serializes");
    py.import("json")?.call_method1("loads", (text,))
}
