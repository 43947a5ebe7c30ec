//! The random runs of thesis §3.2.1: N random free start/target pairs (seeded), success per
//! sequence (Fig. 3.13) and per option of circular / torus / rectangular sections (Figs. 3.14,
//! 3.15), path length mean/std per converging option (Fig. 3.25), mean time per option
//! (Table 3.3), which sequences give the optimum and how many at once (Fig. 3.26), and the
//! exact `full` search beside them.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use super::rct::{self, Converge, RctOptions};
use super::section::Shape;
use super::{synth, FullPlanner};
use crate::cspace::{Bitmap, Grid};
use crate::error::{Error, Result};

/// Mean and (population) standard deviation; `(NaN, NaN)` → `null` in JSON for no samples.
fn mean_std(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64;
    (Some(m), Some(var.sqrt()))
}

/// Per-method lengths and times over the runs.
#[derive(Clone, Debug, Default)]
pub struct MethodRuns {
    /// Moves per query (None = no path).
    pub steps: Vec<Option<usize>>,
    /// Wall-clock seconds per query.
    pub seconds: Vec<f64>,
    /// Thread CPU seconds of the whole batch (Linux), immune to waiting for a busy CPU.
    pub cpu_seconds: Option<f64>,
}

/// CPU time of the calling thread (s) from `/proc/thread-self/schedstat` (Linux; `None`
/// elsewhere). Wall clocks on a loaded machine count the time spent waiting for a core.
pub fn thread_cpu_seconds() -> Option<f64> {
    // The kernel brings a running thread's total up to date when it schedules; yielding first
    // makes the figure exact instead of tick-granular.
    std::thread::yield_now();
    let s = crate::input::read_system("/proc/thread-self/schedstat")?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

impl MethodRuns {
    /// JSON summary: found count, mean/std moves over `common` queries, mean/std seconds.
    pub fn summary(&self, common: &[usize]) -> Value {
        let lens: Vec<f64> = common
            .iter()
            .filter_map(|&q| self.steps[q])
            .map(|s| s as f64)
            .collect();
        let (m, s) = mean_std(&lens);
        let (tm, ts) = mean_std(&self.seconds);
        let n = self.seconds.len();
        json!({
            "found": self.steps.iter().filter(|s| s.is_some()).count(),
            "mean_cpu_seconds": self.cpu_seconds.filter(|_| n > 0).map(|c| c / n as f64),
            "mean_steps": m, "std_steps": s,
            "mean_seconds": tm, "std_seconds": ts,
            "max_seconds": self.seconds.iter().cloned().fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x)))),
        })
    }
}

/// Everything the runs measured.
#[derive(Clone, Debug)]
pub struct RunsReport {
    pub runs: usize,
    pub seed: u64,
    pub dims: usize,
    /// fast, medium, optimum (rct) and full.
    pub fast: MethodRuns,
    pub medium: MethodRuns,
    pub optimum: MethodRuns,
    pub full: MethodRuns,
    pub json: Value,
}

/// Run the §3.2.1 experiment on `grid`/`occ` with the thesis orders (or `orders`).
///
/// # Errors
/// [`Error::Input`] when the grid has no free cell or more than 4 axes (rct's limit).
pub fn random_runs(
    grid: &Grid,
    occ: &Bitmap,
    runs: usize,
    seed: u64,
    orders: Option<&RctOptions>,
) -> Result<RunsReport> {
    let dims = grid.dims();
    let seqs = rct::sequences(dims)?;
    if occ.count_ones() == occ.len() {
        return Err(Error::input(
            "the C-space has no free configuration: no random runs possible",
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cells = synth::random_free(grid, occ, &mut rng, 2 * runs);
    let base = orders
        .cloned()
        .unwrap_or_else(|| RctOptions::thesis(dims, Converge::Optimum));
    let with = |c: Converge| RctOptions {
        converge: c,
        ..base.clone()
    };
    let full = FullPlanner::new(grid, occ);
    let mut m = [
        MethodRuns::default(),
        MethodRuns::default(),
        MethodRuns::default(),
        MethodRuns::default(),
    ];
    let mut seq_success = vec![0usize; seqs.len()];
    let mut seq_optimal = vec![0usize; seqs.len()];
    let mut multiplicity = vec![0usize; seqs.len() + 1];
    // (success, tried) per option, per shape.
    let opt_counts = |shape: Shape| -> Vec<[usize; 2]> {
        vec![
            [0, 0];
            match shape {
                Shape::Rectangular => 1,
                Shape::Circular => 3,
                Shape::Torus => 9,
            }
        ]
    };
    let mut circ = opt_counts(Shape::Circular);
    let mut torus = opt_counts(Shape::Torus);
    let mut rect = opt_counts(Shape::Rectangular);
    let pb = crate::progress::bar(4 * runs as u64, "random runs");
    // One method at a time over all queries, so that each batch's thread CPU time can be read.
    for (k, c) in Converge::ALL
        .into_iter()
        .map(Some)
        .chain([None])
        .enumerate()
    {
        let cpu0 = thread_cpu_seconds();
        for q in cells.chunks(2) {
            let (s, t) = (&q[0], &q[1]);
            let Some(c) = c else {
                let t0 = Instant::now();
                let (p, _) = full.plan(s, t);
                m[3].seconds.push(t0.elapsed().as_secs_f64());
                m[3].steps.push(p.map(|p| p.steps()));
                pb.inc(1);
                continue;
            };
            let t0 = Instant::now();
            let r = rct::plan(grid, occ, s, t, &with(c))?;
            m[k].seconds.push(t0.elapsed().as_secs_f64());
            m[k].steps.push(r.path.as_ref().map(|p| p.steps()));
            pb.inc(1);
            if c != Converge::Optimum {
                continue;
            }
            // Optimum scans every sequence and option: the per-sequence/option tallies.
            let best = r.tried.iter().filter_map(|x| x.steps).min();
            let mut at_best = 0;
            for rec in &r.tried {
                if rec.steps.is_some() {
                    seq_success[rec.number - 1] += 1;
                }
                if rec.steps.is_some() && rec.steps == best {
                    seq_optimal[rec.number - 1] += 1;
                    at_best += 1;
                }
                for g in &rec.groups {
                    let tab = match g.shape {
                        Shape::Rectangular => &mut rect,
                        Shape::Circular => &mut circ,
                        Shape::Torus => &mut torus,
                    };
                    for o in &g.options {
                        tab[o.option - 1][1] += 1;
                        tab[o.option - 1][0] += o.steps.is_some() as usize;
                    }
                }
            }
            if best.is_some() {
                multiplicity[at_best] += 1;
            }
        }
        m[k].cpu_seconds = cpu0.zip(thread_cpu_seconds()).map(|(a, b)| b - a);
    }
    pb.finish_and_clear();
    let names = |axes: &[usize]| -> Vec<String> {
        axes.iter().map(|&k| grid.axes[k].name.clone()).collect()
    };
    let common: Vec<usize> = (0..runs.min(m[2].steps.len()))
        .filter(|&q| m[2].steps[q].is_some())
        .collect();
    let opt_json = |tab: &Vec<[usize; 2]>| -> Value {
        Value::from(
            tab.iter()
                .enumerate()
                .map(|(i, [s, n])| json!({"option": i + 1, "success": s, "tried": n}))
                .collect::<Vec<_>>(),
        )
    };
    let json = json!({
        "runs": runs,
        "seed": seed,
        "axes": grid.axes.iter().map(|a| a.name.clone()).collect::<Vec<_>>(),
        "connected": m[3].steps.iter().filter(|s| s.is_some()).count(),
        "rct_found": common.len(),
        "sequence_order": base.sequence_order,
        "circular_order": base.circular_order,
        "torus_order": base.torus_order,
        "sequences": seqs.iter().map(|q| json!({
            "number": q.number, "first": names(&q.first), "second": names(&q.second),
            "success": seq_success[q.number - 1], "optimal": seq_optimal[q.number - 1],
        })).collect::<Vec<_>>(),
        "options": { "circular": opt_json(&circ), "torus": opt_json(&torus), "rectangular": opt_json(&rect) },
        "optimum_multiplicity": multiplicity.iter().enumerate().skip(1)
            .map(|(k, n)| json!({"sequences": k, "queries": n})).collect::<Vec<_>>(),
        "converge": {
            "fast": m[0].summary(&common), "medium": m[1].summary(&common),
            "optimum": m[2].summary(&common), "full": m[3].summary(&common),
        },
        "note": "mean/std steps are over the queries rct found (rct_found); full's `found` counts every connected pair",
    });
    let [fast, medium, optimum, full] = m;
    Ok(RunsReport {
        runs,
        seed,
        dims,
        fast,
        medium,
        optimum,
        full,
        json,
    })
}
