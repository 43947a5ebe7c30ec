//! `CSpace.plan` (as `confmap plan` on one file) and `confmap.verify` (as `confmap verify
//! SCENE FILE`): the library's planners and checker, with the command line's messages.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use confmap::cspace::{Bitmap, Grid};
use confmap::error::{Error, Result};
use confmap::plan::budget::FULL_MAX_WORK;
use confmap::plan::grid_map::{fmt_angles, nearest_free, to_grid};
use confmap::plan::rct::{self, Converge, RctOptions};
use confmap::plan::{output, FullPlanner, Path};
use confmap::verify::{sample, Model};

use crate::cspace::CSpace;
use crate::errors::{NoPath, OrPy};

/// The body of `CSpace.plan` (see its docstring in `cspace.rs`).
pub fn plan<'py>(
    cs: &CSpace,
    py: Python<'py>,
    start: Vec<f64>,
    target: Vec<f64>,
    method: &str,
    converge: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if method != "full" && method != "rct" {
        return Err(crate::errors::InputError::new_err(format!(
            "--method: `{method}` is not one of full, rct"
        )));
    }
    let converge = Converge::parse(converge).py_err()?;
    let grid = cs.grid();
    confmap::plan::budget::check_plan(cs.label(), grid, method == "full").py_err()?;
    let s = to_grid(grid, &start, "--start").py_err()?;
    let t = to_grid(grid, &target, "--target").py_err()?;
    let path = py
        .detach(|| {
            cs.with_bitmap(|occ| -> Result<Option<Path>> {
                for (what, ang, c) in [("start", &start, &s), ("target", &target, &t)] {
                    if occ.get(grid.index(c)) {
                        return Err(collision_error(
                            what,
                            ang,
                            c,
                            grid,
                            nearest_free(grid, occ, c),
                            cs.label(),
                        ));
                    }
                }
                let p = if method == "full" {
                    full_bounded(grid, occ, &s, &t, cs.label())?
                } else {
                    let o = RctOptions::thesis(grid.dims(), converge);
                    rct::plan(grid, occ, &s, &t, &o)?.path
                };
                if let Some(p) = &p {
                    p.check_bitmap(grid, occ, &s, &t)
                        .map_err(|e| Error::runtime(format!("planner bug: {e}")))?;
                }
                Ok(p)
            })?
        })
        .py_err()?;
    let Some(p) = path else {
        let csv = |a: &[f64]| a.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
        return Err(NoPath::new_err(format!(
            "no collision-free path from --start {} to --target {} with --method {method}{}",
            csv(&start),
            csv(&target),
            if method == "rct" {
                format!(" --converge {}", converge.name())
            } else {
                String::new()
            }
        )));
    };
    let rows = p.angles(grid);
    let flat: Vec<f64> = rows.iter().flatten().map(|&v| output::tidy(v)).collect();
    PyArray1::from_vec(py, flat).reshape([rows.len(), grid.dims()])
}

/// `confmap plan`'s message for an end in collision.
fn collision_error(
    what: &str,
    angles: &[f64],
    cell: &[usize],
    grid: &Grid,
    near: Option<Vec<usize>>,
    file: &str,
) -> Error {
    let near = match near {
        Some(n) => format!(
            "nearest free cell: {} (grid {:?})",
            fmt_angles(&grid.angles(&n)),
            n
        ),
        None => "the C-space has no free cell".into(),
    };
    Error::input(format!(
        "{what} {} (grid {} = {cell:?}) is in collision in {file}; {near}",
        fmt_angles(angles),
        fmt_angles(&grid.angles(cell))
    ))
}

/// `--method full` bounded by [`FULL_MAX_WORK`], with `confmap plan`'s message past it.
fn full_bounded(
    grid: &Grid,
    occ: &Bitmap,
    s: &[usize],
    t: &[usize],
    file: &str,
) -> Result<Option<Path>> {
    match FullPlanner::new(grid, occ).plan_bounded(s, t, FULL_MAX_WORK, &mut |_| {}) {
        Ok((p, _)) => Ok(p),
        Err(w) => Err(Error::input(format!(
            "{file}: --method full gave up after {w} word operations (its bound is \
             {FULL_MAX_WORK}, one to two minutes): the grid of {} configurations is too large for \
             an exact search between these ends; try --method rct",
            grid.len()
        ))),
    }
}

/// Check a C-space against the true surfaces of its scene (contract §8), as ``confmap verify
/// SCENE FILE --json``: at ``samples`` random grid configurations (or ``"all"``), the exact
/// surface distance of every checked pair against the bit. Returns that command's JSON object
/// as a dict (``samples, agree, band, violations, worst, seconds``, …); violations are counted
/// there, not raised.
///
/// Arguments:
///     scene: a ``Scene`` or the path of its TOML (the one the C-space was built from).
///     cspace: a ``CSpace`` or the path of a ``.cspace`` file (read in full, checked).
///     samples: how many random configurations, or ``"all"``.
///     seed: seed of the random configurations.
///     cell_points: random points checked inside each free cell of a certified C-space.
///
/// The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (scene, cspace, samples = None, seed = 1, cell_points = 2))]
pub fn verify<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    cspace: &Bound<'py, PyAny>,
    samples: Option<&Bound<'py, PyAny>>,
    seed: u64,
    cell_points: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = match samples {
        None => "1000".to_string(),
        Some(s) => s.str()?.to_string(),
    };
    let count = match text.as_str() {
        "all" => sample::Count::All,
        t => match t.parse::<u64>() {
            Ok(n) if n > 0 => sample::Count::N(n),
            _ => {
                return Err(crate::errors::InputError::new_err(format!(
                    "--samples: `{t}` is not a positive whole number or `all`"
                )))
            }
        },
    };
    let scene = crate::scene::scene_arg(py, scene)?;
    let opened;
    let cs: &CSpace = match cspace.cast::<CSpace>() {
        Ok(c) => c.get(),
        Err(_) => {
            let path: PathBuf = cspace.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(
                    "cspace: expected a confmap.CSpace or a path",
                )
            })?;
            opened = crate::cspace::open(py, path, false)?;
            &opened
        }
    };
    let file = cs
        .source()
        .map_or_else(|| PathBuf::from(cs.label()), |p| p.to_path_buf());
    let opts = sample::Options {
        count,
        seed,
        cell_points,
        progress: false,
    };
    let report = py
        .detach(|| {
            cs.with_file(|f| {
                let sub = Model::scene_for_file(&scene, &f.header, &file)?;
                let model = Model::new(&sub)?;
                sample::check(&model, f, &opts)
            })?
        })
        .py_err()?;
    crate::pyjson::to_py(py, &report.to_json())
}
