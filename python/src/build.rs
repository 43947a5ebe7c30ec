//! `confmap.build`: `confmap build` without the command line. The build runs on a thread of
//! its own with the GIL released; the calling thread wakes every 100 ms to report progress and
//! to notice Ctrl-C.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use pyo3::prelude::*;
use serde_json::json;

use confmap::cspace::{Bitmap, CSpaceFile};
use confmap::engine::{self, shard, slab, Backend, BuildOptions, BuildOutput};
use confmap::error::Error;
use confmap::scene::Scene;

use crate::cspace::CSpace;
use crate::errors::{to_py_as, InputError, Kind, OrPy};

/// Build the C-space of a scene, as ``confmap build`` does: the same backends, bits, clearance
/// and header; nothing is written (``CSpace.save(path)`` writes the file).
///
/// Arguments:
///     scene: a ``Scene`` or the path of a scene TOML.
///     backend: ``"auto"`` (a hardware GPU if there is one, else the CPU), ``"gpu"`` (any
///         adapter, software ones too; ``GpuError`` when there is none), ``"cpu"`` or
///         ``"reference"`` (the thesis algorithm as written: slow).
///     clearance: also compute the clearance (distance minimum, float16, mm).
///     certified: a bit is set when the pair could come within δ anywhere in the grid cell.
///     shard: ``(I, N)`` or ``"I/N"``: only shard I of N of the first axis (contract §9).
///     group: for a scene with ``[[cspace]]`` groups, the group to build (required there).
///     progress: ``None``/``False`` for silence, ``True`` for a tqdm bar (a plain line on
///         stderr without tqdm), or a callable ``progress(done, total)``, called from this
///         thread about every 100 ms; ``total`` grows as stages start (pairs, fold, slabs).
///
/// The GIL is released during the build, so other Python threads run. Ctrl-C raises
/// ``KeyboardInterrupt`` at once and nothing is written; the engine has no cancellation
/// points, so a build that was not cut into slabs finishes its work on a background thread and
/// its result is dropped (a slabbed one stops after the current slab).
///
/// Raises ``InputError`` for bad input (scene, options, a grid too large for memory) with the
/// messages of ``confmap build``, ``GpuError`` for GPU failures, ``Failure`` for others.
#[pyfunction]
#[pyo3(signature = (scene, backend = "auto", clearance = false, certified = false, shard = None, group = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn build(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    backend: &str,
    clearance: bool,
    certified: bool,
    shard: Option<&Bound<'_, PyAny>>,
    group: Option<String>,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<CSpace> {
    let backend: Backend = backend.parse().py_err()?;
    let shard = shard.map(shard_arg).transpose()?;
    let slab_mode = slab::SlabMode::from_option(None).py_err()?;
    let scene = crate::scene::scene_arg(py, scene)?;
    let sc = pick_group(&scene, group.as_deref())?;
    let (sc, shard_of) = match shard {
        None => (sc, None),
        Some(s) => (s.scene(&sc).py_err()?, Some(s.of(&sc))),
    };
    let opts = BuildOptions {
        clearance,
        certified,
        // Bars are made (and tapped for `progress`) but never drawn: the module never turns
        // the library's bars on.
        progress: true,
    };
    let mut report = Progress::new(py, progress)?;
    let tap = confmap::progress::Tap::default();
    let cancel = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    {
        let (tap, cancel) = (tap.clone(), cancel.clone());
        let scene_path = scene.path.clone();
        std::thread::Builder::new()
            .name("confmap-build".into())
            .spawn(move || {
                confmap::progress::set_tap(Some(tap));
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run(
                        &scene_path,
                        &sc,
                        backend,
                        &opts,
                        slab_mode,
                        shard_of.as_ref(),
                        &cancel,
                    )
                }))
                .unwrap_or_else(|p| Err((Kind::Plain, Error::runtime(panic_text(p)))));
                // Nobody listens after Ctrl-C: the result is dropped here.
                let _ = tx.send(r);
            })
            .map_err(|e| {
                crate::errors::Failure::new_err(format!("build: cannot start a thread: {e}"))
            })?;
    }
    let rx = std::sync::Mutex::new(rx); // shared with the GIL-free closure below
    let result = loop {
        let got = py.detach(|| {
            rx.lock()
                .unwrap_or_else(|p| p.into_inner())
                .recv_timeout(Duration::from_millis(100))
        });
        match got {
            Ok(r) => break r,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let polled = py
                    .check_signals()
                    .and_then(|()| report.update(py, tap.totals()));
                if let Err(e) = polled {
                    cancel.store(true, Ordering::Relaxed);
                    report.close(py);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                break Err((
                    Kind::Plain,
                    Error::runtime("build: the build thread ended without a result"),
                ))
            }
        }
    };
    let (done, total) = tap.totals();
    if result.is_ok() {
        report.update(py, (done.max(total), total))?;
    }
    report.close(py);
    // A Ctrl-C that came after the last poll (from the progress callback itself: a signal
    // is only acted on at Python's next check, which a returning callback may not reach)
    // wins over the result, as it would have a moment earlier.
    py.check_signals()?;
    result.map_err(|(kind, e)| to_py_as(e, kind))
}

/// `(I, N)` or `"I/N"`, checked by the library's `--shard` parser.
fn shard_arg(obj: &Bound<'_, PyAny>) -> PyResult<shard::Shard> {
    let text = match obj.extract::<(i64, i64)>() {
        Ok((i, n)) => format!("{i}/{n}"),
        Err(_) => obj
            .extract::<String>()
            .map_err(|_| InputError::new_err("--shard: expected (I, N) or \"I/N\""))?,
    };
    text.parse().py_err()
}

/// The scene, or its `[[cspace]]` group `group` (contract §4).
fn pick_group(scene: &Scene, group: Option<&str>) -> PyResult<Scene> {
    let names = || {
        scene
            .groups
            .iter()
            .map(|g| g.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match group {
        None if scene.groups.is_empty() => Ok(scene.clone()),
        None => Err(InputError::new_err(format!(
            "{}: the scene has [[cspace]] groups ({}): pass group=NAME to build one",
            confmap::term::shown(&scene.path),
            names()
        ))),
        Some(g) => match scene.groups.iter().find(|x| x.name == g) {
            Some(x) => Ok(scene.group_scene(x)),
            None if scene.groups.is_empty() => Err(InputError::new_err(format!(
                "{}: group `{g}`: the scene has no [[cspace]] groups",
                confmap::term::shown(&scene.path)
            ))),
            None => Err(InputError::new_err(format!(
                "{}: no [[cspace]] group `{g}` (groups: {})",
                confmap::term::shown(&scene.path),
                names()
            ))),
        },
    }
}

type Outcome = std::result::Result<CSpace, (Kind, Error)>;

/// The build on the worker thread: the steps of `confmap build` for one target (memory check,
/// backend or slabs, cross-check on an auto GPU build), then the file it would write.
fn run(
    scene_path: &std::path::Path,
    sc: &Scene,
    backend: Backend,
    opts: &BuildOptions,
    slab_mode: slab::SlabMode,
    shard_of: Option<&shard::ShardOf>,
    cancel: &AtomicBool,
) -> Outcome {
    let plain = |e: Error| (Kind::Plain, e);
    let backend_kind = if backend == Backend::Gpu {
        Kind::Gpu
    } else {
        Kind::Plain
    };
    let res = match slab_mode.rows(sc, opts) {
        None => {
            confmap::cli::build::check_memory(scene_path, sc, backend, opts, None, shard_of)
                .map_err(plain)?;
            confmap::cli::build::run_backend(sc, backend, opts).map_err(|e| (backend_kind, e))?
        }
        Some(rows) => {
            confmap::cli::build::check_memory(scene_path, sc, backend, opts, Some(rows), shard_of)
                .map_err(plain)?;
            let held = slab::held_bytes(sc, opts);
            let mut first = true;
            // As `confmap build`: once the cpu runs, its pairs without the first joint are
            // computed once for all slabs.
            let mut cpu = (backend == Backend::Cpu).then(|| slab::cpu_eval(sc, opts));
            slab::build_slabbed(sc, opts, rows, |s, o| {
                if cancel.load(Ordering::Relaxed) {
                    return Err(Error::runtime("build: interrupted"));
                }
                if let Some(eval) = cpu.as_mut() {
                    return eval(s, o);
                }
                let r = confmap::cli::build::run_backend_held(s, backend, o, held, first)?;
                first = false;
                if backend == Backend::Auto && r.backend == "cpu" {
                    cpu = Some(slab::cpu_eval(sc, opts));
                }
                Ok(r)
            })
            .map_err(|e| (backend_kind, e))?
        }
    };
    if backend == Backend::Auto && res.backend == "gpu" {
        let c =
            engine::cross_check::run(sc, opts, &res, engine::cross_check::AUTO_SAMPLES, 0x9c0ffee);
        c.verdict(res.backend).map_err(|e| (Kind::Gpu, e))?;
    }
    let label = format!("C-space of scene `{}`", sc.name);
    Ok(CSpace::owned(to_file(sc, res, opts, shard_of), label))
}

/// The file `confmap build` writes for this build (`cli::build::write_file_shard`'s header).
fn to_file(
    sc: &Scene,
    mut res: BuildOutput,
    opts: &BuildOptions,
    shard_of: Option<&shard::ShardOf>,
) -> CSpaceFile {
    let disp = engine::certify::displacement_per_step(sc);
    let mut f = CSpaceFile::new(
        &sc.name,
        &sc.sha256,
        sc.safe_distance,
        sc.point_spacing,
        sc.clearance_cap,
        sc.axes(),
        std::mem::replace(&mut res.occupancy, Bitmap::new(0)),
        res.clearance.take(),
    );
    let h = &mut f.header;
    h.certified = opts.certified;
    h.extra.insert("backend".into(), json!(res.backend));
    h.extra.insert("band".into(), json!(res.band));
    h.extra.insert(
        "displacement_per_step_mm".into(),
        serde_json::Value::Object(disp.iter().map(|(n, v)| (n.clone(), json!(v))).collect()),
    );
    h.extra.insert(
        "bodies".into(),
        json!(sc
            .bodies
            .iter()
            .map(|b| json!({"name": b.name, "points": b.points.len()}))
            .collect::<Vec<_>>()),
    );
    if let Some(s) = shard_of {
        h.extra.insert(shard::KEY.into(), s.header_value());
        h.extra.insert(
            shard::KEY_AXIS0.into(),
            serde_json::to_value(&s.axis0).expect("axis"),
        );
    }
    f
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    let m = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into());
    format!("build: internal error (a panic in the library, please report it): {m}")
}

/// Where progress goes: nowhere, a callable, or a tqdm bar.
enum Progress<'py> {
    Off,
    Call(Bound<'py, PyAny>, (u64, u64)),
    Bar(Bound<'py, PyAny>, (u64, u64)),
    /// No tqdm: a line on `sys.stderr`, rewritten in place.
    Text(Bound<'py, PyAny>, (u64, u64)),
}

impl<'py> Progress<'py> {
    fn new(py: Python<'py>, arg: Option<Bound<'py, PyAny>>) -> PyResult<Self> {
        let Some(arg) = arg.filter(|a| !a.is_none()) else {
            return Ok(Progress::Off);
        };
        if let Ok(on) = arg.extract::<bool>() {
            if !on {
                return Ok(Progress::Off);
            }
            let Ok(m) = py.import("tqdm.auto") else {
                return Ok(Progress::Text(
                    py.import("sys")?.getattr("stderr")?,
                    (u64::MAX, 0),
                ));
            };
            let kw = pyo3::types::PyDict::new(py);
            kw.set_item("desc", "build")?;
            kw.set_item("unit", "config")?;
            let bar = m.getattr("tqdm")?.call((), Some(&kw))?;
            return Ok(Progress::Bar(bar, (u64::MAX, 0)));
        }
        if !arg.is_callable() {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "progress: expected None, a bool or a callable progress(done, total)",
            ));
        }
        Ok(Progress::Call(arg, (u64::MAX, 0)))
    }

    /// Report `(done, total)` when it changed.
    fn update(&mut self, _py: Python<'py>, now: (u64, u64)) -> PyResult<()> {
        match self {
            Progress::Off => Ok(()),
            Progress::Call(f, last) => {
                if *last != now {
                    *last = now;
                    f.call1(now)?;
                }
                Ok(())
            }
            Progress::Bar(b, last) => {
                if *last != now {
                    *last = now;
                    b.setattr("total", now.1)?;
                    b.setattr("n", now.0)?;
                    b.call_method0("refresh")?;
                }
                Ok(())
            }
            Progress::Text(err, last) => {
                if *last != now {
                    *last = now;
                    let pct = 100.0 * now.0 as f64 / now.1.max(1) as f64;
                    err.call_method1(
                        "write",
                        (format!("\rbuild: {}/{} ({pct:.0} %)", now.0, now.1),),
                    )?;
                }
                Ok(())
            }
        }
    }

    fn close(&mut self, _py: Python<'py>) {
        match self {
            Progress::Bar(b, _) => {
                let _ = b.call_method0("close");
            }
            Progress::Text(err, _) => {
                let _ = err.call_method1("write", ("\n",));
            }
            _ => {}
        }
    }
}
