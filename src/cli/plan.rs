//! `confmap plan` (contract §3, §4): a thin layer over [`crate::plan`].

use std::path::PathBuf;
use std::time::Instant;

use serde_json::{json, Value};

use crate::cspace::{CSpaceFile, Grid};
use crate::error::{write_atomic, Error, Result};
use crate::plan::chain::{BlockMethod, Chain};
use crate::plan::grid_map::{fmt_angles, nearest_free, to_grid};
use crate::plan::rct::{self, Converge, RctOptions};
use crate::plan::{output, FullPlanner, Path};

/// Plan a collision-free path.
///
/// Exit codes: 0 path found, 1 no path (JSON `found: false`), 2 bad input.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// `.cspace` file, or comma-separated 4-D pair files of an aligned chain
    /// (FILE_A,FILE_B,…; contract §4, thesis §3.3).
    pub file: String,
    /// Start angles [deg], comma-separated, one per axis (all turrets' axes for a chain).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Target angles [deg], comma-separated, one per axis.
    #[arg(long, allow_hyphen_values = true)]
    pub target: String,
    /// Converging option of `--method rct` (thesis §3.2.1): fast | medium | optimum.
    #[arg(long, default_value = "optimum")]
    pub converge: String,
    /// `full` (default): exact minimum-move search over the whole n-D grid;
    /// `rct`: the thesis's 2-D + 2-D method (Alg. 3.1/3.2).
    #[arg(long, default_value = "full")]
    pub method: String,
    /// rct sequence search order, e.g. `1,2,5,4,3,6` (default: thesis §3.2.1 for 4 axes).
    #[arg(long)]
    pub sequences: Option<String>,
    /// rct circular option order (default `2,1,3`, thesis §3.2.1).
    #[arg(long)]
    pub circular_order: Option<String>,
    /// rct torus option order (default `5,6,2,8,4,7,3,1,9`, thesis §3.2.1).
    #[arg(long)]
    pub torus_order: Option<String>,
    /// Axis speed for CSV times [deg/s] (thesis §3.2.2: 5 °/s).
    #[arg(long, default_value_t = 5.0, value_parser = crate::cli::numbers::speed)]
    pub speed: f64,
    /// Write the path as CSV (`t_s,<axis names>`).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// CSV positions relative to the start (unwrapped), as the thesis drives the turrets.
    #[arg(long)]
    pub incremental: bool,
    /// Follow the planned motion against the surfaces of this scene (contract §8) and add
    /// `verified_min_clearance_mm`, `verified_collides` to the report.
    #[arg(long, value_name = "SCENE")]
    pub verify: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn parse_order(flag: &str, s: &Option<String>) -> Result<Option<Vec<usize>>> {
    let Some(s) = s else { return Ok(None) };
    s.split(',')
        .map(|t| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| Error::input(format!("{flag}: `{t}` is not a whole number")))
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// rct options from the flags, for a `dims`-axis C-space.
pub fn rct_options(a: &Args, dims: usize, converge: Converge) -> Result<RctOptions> {
    let mut o = RctOptions::thesis(dims, converge);
    if let Some(v) = parse_order("--sequences", &a.sequences)? {
        o.sequence_order = v;
    }
    if let Some(v) = parse_order("--circular-order", &a.circular_order)? {
        o.circular_order = v;
    }
    if let Some(v) = parse_order("--torus-order", &a.torus_order)? {
        o.torus_order = v;
    }
    o.validate(dims)?;
    Ok(o)
}

/// The planned outcome, whatever the input kind.
struct Outcome {
    grid: Grid,
    path: Option<Path>,
    extra: serde_json::Map<String, Value>,
    clearance: Option<f32>,
    seconds: f64,
}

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

fn plan_single(a: &Args, path: &str, method: &str, converge: Converge) -> Result<Outcome> {
    let f = CSpaceFile::read(std::path::Path::new(path))?;
    let grid = f.grid();
    crate::plan::budget::check_plan(path, &grid, method == "full")?;
    let sa = crate::cli::parse_angles("--start", &a.start)?;
    let ta = crate::cli::parse_angles("--target", &a.target)?;
    let s = to_grid(&grid, &sa, "--start")?;
    let t = to_grid(&grid, &ta, "--target")?;
    crate::cli::snap_notice("--start", &grid, &sa, &s);
    crate::cli::snap_notice("--target", &grid, &ta, &t);
    for (what, ang, c) in [("start", &sa, &s), ("target", &ta, &t)] {
        if f.occupancy.get(grid.index(c)) {
            return Err(collision_error(
                what,
                ang,
                c,
                &grid,
                nearest_free(&grid, &f.occupancy, c),
                path,
            ));
        }
    }
    let mut extra = serde_json::Map::new();
    let t0 = Instant::now();
    let p = if method == "full" {
        extra.insert("converge".into(), Value::Null);
        extra.insert("sequence".into(), Value::Null);
        full_bounded(&grid, &f.occupancy, &s, &t, path)?
    } else {
        let o = rct_options(a, grid.dims(), converge)?;
        let r = rct::plan(&grid, &f.occupancy, &s, &t, &o)?;
        extra.insert("converge".into(), json!(converge.name()));
        extra.insert("sequence".into(), json!(r.sequence));
        extra.insert("options".into(), json!(r.options));
        if let Some(n) = r.sequence {
            let q = &rct::sequences(grid.dims())?[n - 1];
            let names = |ax: &[usize]| {
                ax.iter()
                    .map(|&k| grid.axes[k].name.clone())
                    .collect::<Vec<_>>()
            };
            extra.insert("driven".into(), json!([names(&q.first), names(&q.second)]));
        }
        r.path
    };
    let seconds = t0.elapsed().as_secs_f64();
    if let Some(p) = &p {
        p.check_bitmap(&grid, &f.occupancy, &s, &t)
            .map_err(|e| Error::runtime(format!("planner bug: {e}")))?;
    }
    let clearance = p.as_ref().and_then(|p| {
        p.cells
            .iter()
            .map(|c| f.clearance_at(grid.index(c)))
            .try_fold(f32::INFINITY, |m, c| c.map(|c| m.min(c)))
    });
    Ok(Outcome {
        grid,
        path: p,
        extra,
        clearance,
        seconds,
    })
}

/// `--method full` with a progress bar (BFS layers; the bar's length is the Chebyshev distance,
/// the fewest layers a path needs) and the work bound [`crate::plan::budget::FULL_MAX_WORK`].
fn full_bounded(
    grid: &Grid,
    occ: &crate::cspace::Bitmap,
    s: &[usize],
    t: &[usize],
    file: &str,
) -> Result<Option<Path>> {
    use crate::plan::budget::FULL_MAX_WORK;
    let cheb = (0..grid.dims())
        .map(|k| grid.axes[k].delta(s[k], t[k]).unsigned_abs())
        .max()
        .unwrap_or(0);
    let pb = crate::cli::progress(cheb as u64, "BFS layers");
    let t0 = Instant::now();
    let planner = FullPlanner::new(grid, occ);
    let t1 = Instant::now();
    let r = planner.plan_bounded(s, t, FULL_MAX_WORK, &mut |l| {
        if l > cheb {
            pb.set_length(l as u64);
        }
        pb.set_position(l as u64)
    });
    pb.finish_and_clear();
    if crate::engine::trace() {
        let layers = r.as_ref().map(|(_, st)| st.layers).unwrap_or(0);
        eprintln!(
            "plan: full setup {:.3} s, search {:.3} s, {layers} layers",
            (t1 - t0).as_secs_f64(),
            t1.elapsed().as_secs_f64()
        );
    }
    match r {
        Ok((p, _)) => Ok(p),
        Err(w) => Err(Error::input(format!(
            "{file}: --method full gave up after {w} word operations (its bound is \
             {FULL_MAX_WORK}, one to two minutes): the grid of {} configurations is too large for \
             an exact search between these ends; try --method rct",
            grid.len()
        ))),
    }
}

fn plan_chain(a: &Args, paths: &[&str], method: &str, converge: Converge) -> Result<Outcome> {
    let files = paths
        .iter()
        .map(|p| CSpaceFile::read(std::path::Path::new(p)).map(|f| (p.to_string(), f)))
        .collect::<Result<Vec<_>>>()?;
    for (p, f) in &files {
        crate::plan::budget::check_plan(p, &f.grid(), method == "full")?;
    }
    let chain = Chain::new(files)?;
    let grid = chain.grid.clone();
    let sa = crate::cli::parse_angles("--start", &a.start)?;
    let ta = crate::cli::parse_angles("--target", &a.target)?;
    let s = to_grid(&grid, &sa, "--start")?;
    let t = to_grid(&grid, &ta, "--target")?;
    crate::cli::snap_notice("--start", &grid, &sa, &s);
    crate::cli::snap_notice("--target", &grid, &ta, &t);
    for (what, ang, c) in [("start", &sa, &s), ("target", &ta, &t)] {
        if let Some(&p) = chain.colliding(c).first() {
            let (name, f) = &chain.files[p];
            let g = f.grid();
            let sub = &c[2 * p..2 * p + 4];
            let near = nearest_free(&g, &f.occupancy, sub);
            return Err(Error::input(format!(
                "{what} {} is in collision in {name} (axes {}): its pair cell {} (grid {sub:?}) collides; nearest free cell of that pair: {}",
                fmt_angles(ang),
                g.axes.iter().map(|x| x.name.as_str()).collect::<Vec<_>>().join(","),
                fmt_angles(&g.angles(sub)),
                near.map_or("none".into(), |n| format!("{} (grid {n:?})", fmt_angles(&g.angles(&n))))
            )));
        }
    }
    let m = if method == "full" {
        BlockMethod::Full
    } else {
        BlockMethod::Rct {
            converge,
            orders: Some(rct_options(a, 4, converge)?),
        }
    };
    let t0 = Instant::now();
    let r = chain.plan(&s, &t, &m)?;
    let seconds = t0.elapsed().as_secs_f64();
    if let Some(p) = &r.path {
        p.check(&grid, |c| chain.is_free(c), &s, &t)
            .map_err(|e| Error::runtime(format!("planner bug: {e}")))?;
    }
    let mut extra = serde_json::Map::new();
    extra.insert(
        "converge".into(),
        if method == "full" {
            Value::Null
        } else {
            json!(converge.name())
        },
    );
    extra.insert("upper_sequence".into(), json!(r.upper_sequence));
    extra.insert(
        "sequence".into(),
        json!(r.blocks.iter().map(|(_, q)| *q).collect::<Vec<_>>()),
    );
    extra.insert(
        "blocks".into(),
        json!(r
            .blocks
            .iter()
            .map(|(b, _)| b.iter().map(|t| t + 1).collect::<Vec<_>>())
            .collect::<Vec<_>>()),
    );
    let clearance = r.path.as_ref().and_then(|p| {
        p.cells
            .iter()
            .map(|c| chain.clearance(c))
            .try_fold(f32::INFINITY, |m, c| c.map(|c| m.min(c)))
    });
    Ok(Outcome {
        grid,
        path: r.path,
        extra,
        clearance,
        seconds,
    })
}

pub fn run(a: Args) -> Result<u8> {
    let method = a.method.as_str();
    if method != "full" && method != "rct" {
        return Err(Error::input(format!(
            "--method: `{method}` is not one of full, rct"
        )));
    }
    let converge = Converge::parse(&a.converge)?;
    output::check_speed(a.speed)?;
    let files: Vec<&str> = a.file.split(',').map(str::trim).collect();
    if files.iter().any(|f| f.is_empty()) {
        return Err(Error::input(format!(
            "FILE: `{}` has an empty file name",
            a.file
        )));
    }
    if let Some(out) = &a.output {
        let inputs: Vec<&std::path::Path> = files.iter().map(std::path::Path::new).collect();
        crate::output::check_output(out, &inputs)?;
    }
    let o = if files.len() == 1 {
        plan_single(&a, files[0], method, converge)?
    } else {
        plan_chain(&a, &files, method, converge)?
    };
    let found = o.path.is_some();
    let verified = match (&o.path, &a.verify) {
        (Some(p), Some(scene)) => Some(crate::verify::path::check_plan(
            scene,
            &o.grid,
            output::times(&o.grid, p, a.speed),
            &p.angles(&o.grid),
            !a.json,
        )?),
        _ => None,
    };
    if let (Some(p), Some(out)) = (&o.path, &a.output) {
        write_atomic(
            out,
            output::csv(&o.grid, p, a.speed, a.incremental).as_bytes(),
        )?;
    }
    let message = if found {
        None
    } else {
        Some(format!(
            "no collision-free path from --start {} to --target {} with --method {method}{}",
            a.start,
            a.target,
            if method == "rct" {
                format!(" --converge {}", converge.name())
            } else {
                String::new()
            }
        ))
    };
    if a.json {
        let mut v = json!({
            "found": found,
            "method": method,
            "grid_steps": o.path.as_ref().map(|p| p.steps()),
            "seconds": o.seconds,
            "min_clearance_mm": o.clearance,
            "axes": o.grid.axes.iter().map(|x| x.name.clone()).collect::<Vec<_>>(),
            "path": o.path.as_ref().map_or(vec![], |p| p.angles(&o.grid).into_iter()
                .map(|r| r.into_iter().map(output::tidy).collect::<Vec<_>>()).collect()),
            "output": a.output.as_ref().filter(|_| found).map(|p| crate::term::shown(&p).to_string()),
        });
        for (k, x) in o.extra {
            v[k] = x;
        }
        if let Some(m) = &message {
            v["message"] = json!(m);
        }
        if let Some(r) = &verified {
            v["verified_min_clearance_mm"] = json!(r.min_clearance_mm);
            v["verified_collides"] = json!(r.collides);
            v["verified_at_t_s"] = json!(r.at_t_s);
            v["verified_pair"] = json!(r.pair);
        }
        crate::cli::emit_json(&v);
    } else if let Some(p) = &o.path {
        let extra: Vec<String> = o
            .extra
            .iter()
            .filter(|(_, v)| !v.is_null())
            .map(|(k, v)| match v.as_str() {
                Some(s) => format!("{k} {s}"),
                None => format!("{k} {v}"),
            })
            .collect();
        crate::cli::outln!(
            "path found: {} grid steps, {:.3} ms, method {method}{}{}",
            p.steps(),
            o.seconds * 1e3,
            if extra.is_empty() {
                String::new()
            } else {
                format!(", {}", extra.join(", "))
            },
            o.clearance
                .map_or(String::new(), |c| format!(", min clearance {c} mm"))
        );
        // With -o the CSV is the result; without, the path's rows are (one per line).
        if let Some(out) = &a.output {
            crate::cli::outln!(
                "wrote {} ({} rows)",
                crate::term::shown(&out),
                p.steps() + 1
            );
        } else {
            for r in p.angles(&o.grid) {
                crate::cli::outln!(
                    "{}",
                    r.into_iter()
                        .map(|v| output::tidy(v).to_string())
                        .collect::<Vec<_>>()
                        .join(",")
                );
            }
        }
        if let Some(r) = &verified {
            crate::cli::outln!(
                "verified against the surfaces: min clearance {:.4} mm at t = {:.3} s{}",
                r.min_clearance_mm,
                r.at_t_s,
                if r.collides { ", COLLIDES" } else { ", clear" }
            );
        }
    }
    if let Some(m) = message {
        eprintln!("{m}");
        return Ok(1);
    }
    Ok(0)
}
