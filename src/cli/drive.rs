//! `confmap drive SCENARIO [-o RUN.csv] [--json]` (contract §3, §5): simulate End Damping
//! (thesis ch. 4) on a scenario file.

use std::io::Write;
use std::path::PathBuf;

use serde_json::json;

use crate::damp::sim::{self, Row, RunOptions, CSV_HEADER};
use crate::damp::Scenario;
use crate::error::{write_atomic_with, Result};

/// Simulate End Damping on a scenario.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario TOML (contract §5).
    pub scenario: PathBuf,
    /// Write one CSV row per control step.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// PNG (SVG when the name ends in .svg): the C-space trajectory over the obstacles and
    /// speed/acceleration/jerk per axis.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Run Algorithm 4.1 exactly as the thesis writes it, without the braking guard.
    #[arg(long)]
    pub thesis_only: bool,
}

/// Memory per control step kept for `--plot`: the `Row` (72 B) and the plot's per-curve
/// copies (time and one quantity per axis at a time, 8 B each), rounded up.
pub const PLOT_BYTES_PER_STEP: f64 = 128.0;

fn write_row(w: &mut dyn Write, r: &Row) -> std::io::Result<()> {
    writeln!(
        w,
        "{},{},{},{},{},{},{},{},{}",
        r.t, r.cmd[0], r.cmd[1], r.vel[0], r.vel[1], r.acc[0], r.acc[1], r.pos[0], r.pos[1]
    )
}

pub fn run(a: Args) -> Result<u8> {
    let sc = Scenario::load(&a.scenario)?;
    // Outputs checked before the simulation: not an input, not a folder/device/FIFO/symlink,
    // not the same file twice (contract §2).
    let mut inputs: Vec<&std::path::Path> = vec![&a.scenario];
    if let Some(m) = &sc.master {
        inputs.push(&m.cspace);
    }
    let outs: Vec<&std::path::Path> = a
        .output
        .iter()
        .chain(a.plot.iter())
        .map(|p| p.as_path())
        .collect();
    for o in &outs {
        crate::output::check_output(o, &inputs)?;
    }
    crate::output::check_distinct(&outs)?;
    let opts = RunOptions {
        guard: !a.thesis_only,
    };
    // The CSV streams row by row; only `--plot` keeps the rows, so only it needs memory per
    // step (a `Row` and the plot's per-curve copies): estimated and refused up front.
    let n_steps = sim::step_count(&sc);
    if a.plot.is_some() {
        crate::resources::check_memory(
            &format!(
                "{}: --plot of {n_steps} control steps",
                crate::term::shown(&a.scenario)
            ),
            crate::resources::estimate(n_steps as u64, PLOT_BYTES_PER_STEP, 0),
        )?;
    }
    let mut rows: Vec<Row> = Vec::new();
    if a.plot.is_some() {
        rows.reserve_exact(n_steps);
    }
    let t0 = std::time::Instant::now();
    let mut run_err = None;
    let mut simulate = |w: Option<&mut dyn Write>| -> std::io::Result<Option<sim::Summary>> {
        let mut w = w;
        let mut io_err: Option<std::io::Error> = None;
        if let Some(w) = w.as_deref_mut() {
            writeln!(w, "{CSV_HEADER}")?;
        }
        let res = sim::run(&sc, opts, |r| {
            if let Some(w) = w.as_deref_mut() {
                if io_err.is_none() {
                    if let Err(e) = write_row(w, r) {
                        io_err = Some(e);
                    }
                }
            }
            if a.plot.is_some() {
                rows.push(*r)
            }
        });
        if let Some(e) = io_err {
            return Err(e);
        }
        match res {
            Ok(s) => Ok(Some(s)),
            Err(e) => {
                run_err = Some(e);
                Err(std::io::Error::other("the run was refused"))
            }
        }
    };
    let s = match &a.output {
        Some(out) => {
            let mut s = None;
            let r = write_atomic_with(out, |w| {
                s = simulate(Some(w))?;
                Ok(())
            });
            if let Some(e) = run_err.take() {
                return Err(e);
            }
            r?;
            s
        }
        None => match simulate(None) {
            Ok(s) => s,
            Err(_) => return Err(run_err.take().expect("the run's error")),
        },
    }
    .expect("a finished run");
    let seconds = t0.elapsed().as_secs_f64();
    if let Some(png) = &a.plot {
        crate::damp::plot::plot(&sc, &s.rects, &rows, png)?;
    }
    let v = json!({
        "scenario": crate::term::shown(&a.scenario).to_string(),
        "collided": s.collided,
        "first_collision_s": s.first_collision,
        "steps": s.steps,
        "max_abs_velocity": s.max_abs_velocity,
        "max_abs_acceleration": s.max_abs_acceleration,
        "max_abs_jerk": s.max_abs_jerk,
        "n_c": s.n_c,
        "seconds": seconds,
        "final_position": s.final_pos,
        "emergency_steps": s.emergency_steps,
        "guarded_steps": s.guarded_steps,
        "regroups": s.regroups,
        "obstacles": s.obstacles,
        "conv_opt_steps": s.conv_opt_steps,
        "avoiding_steps": s.avoiding_steps,
        "guard": opts.guard,
        "output": a.output.as_ref().map(|p| crate::term::shown(&p).to_string()),
        "plot": a.plot.as_ref().map(|p| crate::term::shown(&p).to_string()),
    });
    if a.json {
        crate::cli::emit_json(&v);
    } else {
        crate::cli::outln!(
            "{}: {} steps in {:.3} s, collided = {}, n_c = {}, max |v| = [{:.3}, {:.3}] deg/s, max |a| = [{:.3}, {:.3}] deg/s², max |j| = [{:.1}, {:.1}] deg/s³",
            crate::term::shown(&a.scenario),
            s.steps,
            seconds,
            s.collided,
            s.n_c,
            s.max_abs_velocity[0],
            s.max_abs_velocity[1],
            s.max_abs_acceleration[0],
            s.max_abs_acceleration[1],
            s.max_abs_jerk[0],
            s.max_abs_jerk[1]
        );
    }
    Ok(0)
}
