//! `stats FILE --chain A,B,…` (issue 13, W5): the exact joint plan (`full` over every axis of
//! the joint C-space of all turrets) against the thesis's aligned chain of pair files
//! (Alg. 3.3, §3.3) on the same random pairs, free in the joint map: moves and time.
//!
//! The chain only sees each pair of neighbouring turrets (turret 1 against turret 3 is left out,
//! §3.3), so its path is also checked cell by cell in the joint map (`chain_free_in_joint`).

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use super::budget::FULL_MAX_WORK;
use super::chain::{fmt_axes, same_axis, BlockMethod, Chain};
use super::rct::Converge;
use super::stats::MethodRuns;
use super::{synth, FullPlanner, Path};
use crate::cspace::{Bitmap, Grid};
use crate::error::{Error, Result};

/// The comparison's per-method runs and its JSON report.
#[derive(Clone, Debug)]
pub struct ChainComparison {
    /// `full` on the joint grid (one planner, built once: see `full_setup_seconds`).
    pub full: MethodRuns,
    /// The chain with rct blocks (converge optimum, the thesis's Table 3.4 setting).
    pub chain_rct: MethodRuns,
    /// The chain with exact (`full`) blocks.
    pub chain_full: MethodRuns,
    pub json: Value,
}

/// Method keys, in table order.
pub const METHODS: [&str; 3] = ["full", "chain_rct", "chain_full"];

/// Compare on `runs` random pairs (seeded) free in the joint map `occ` of `grid` (`what` names
/// its file in messages).
///
/// # Errors
/// [`Error::Input`] when the joint grid is not the chain's grid (axis by axis), has no free
/// cell, or a `full` query exceeds [`FULL_MAX_WORK`].
pub fn compare_chain(
    what: &str,
    grid: &Grid,
    occ: &Bitmap,
    chain: &Chain,
    runs: usize,
    seed: u64,
) -> Result<ChainComparison> {
    let names: Vec<&str> = chain.files.iter().map(|(n, _)| n.as_str()).collect();
    let same = grid.dims() == chain.grid.dims()
        && grid
            .axes
            .iter()
            .zip(&chain.grid.axes)
            .all(|(a, b)| same_axis(a, b));
    if !same {
        return Err(Error::input(format!(
            "{what}: its axes [{}] are not the chain's [{}] (from {})",
            fmt_axes(&grid.axes),
            fmt_axes(&chain.grid.axes),
            names.join(",")
        )));
    }
    if occ.count_ones() == occ.len() {
        return Err(Error::input(format!(
            "{what}: the C-space has no free configuration: no random pairs possible"
        )));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cells = synth::random_free(grid, occ, &mut rng, 2 * runs);
    let pb = crate::progress::bar(3 * runs as u64, "joint vs chain");
    let t0 = Instant::now();
    let planner = FullPlanner::new(grid, occ);
    let setup = t0.elapsed().as_secs_f64();
    let mut m: [MethodRuns; 3] = Default::default();
    let mut joint_free = [0usize; 3];
    let in_joint = |p: &Path| p.cells.iter().all(|c| !occ.get(grid.index(c)));
    for q in cells.chunks(2) {
        let t0 = Instant::now();
        let r = planner.plan_bounded(&q[0], &q[1], FULL_MAX_WORK, &mut |_| {});
        let p = r.map_err(|w| {
            Error::input(format!(
                "{what}: --method full gave up after {w} word operations between {:?} and {:?} \
                 (its bound is {FULL_MAX_WORK})",
                grid.angles(&q[0]),
                grid.angles(&q[1])
            ))
        })?;
        m[0].seconds.push(t0.elapsed().as_secs_f64());
        m[0].steps.push(p.0.map(|p| p.steps()));
        pb.inc(1);
    }
    let methods = [
        BlockMethod::Rct {
            converge: Converge::Optimum,
            orders: None,
        },
        BlockMethod::Full,
    ];
    for (k, method) in methods.iter().enumerate() {
        for q in cells.chunks(2) {
            let t0 = Instant::now();
            let r = chain.plan(&q[0], &q[1], method)?;
            m[k + 1].seconds.push(t0.elapsed().as_secs_f64());
            if let Some(p) = &r.path {
                joint_free[k + 1] += in_joint(p) as usize;
            }
            m[k + 1].steps.push(r.path.map(|p| p.steps()));
            pb.inc(1);
        }
    }
    pb.finish_and_clear();
    let n = cells.len() / 2;
    let common: Vec<usize> = (0..n)
        .filter(|&q| m.iter().all(|r| r.steps[q].is_some()))
        .collect();
    let mean = |r: &MethodRuns| {
        common.iter().filter_map(|&q| r.steps[q]).sum::<usize>() as f64 / common.len() as f64
    };
    let ratio = |r: &MethodRuns| (!common.is_empty()).then(|| mean(r) / mean(&m[0]));
    let queries: Vec<Value> = (0..n)
        .map(|q| {
            let mut v = json!({
                "start": grid.angles(&cells[2 * q]),
                "target": grid.angles(&cells[2 * q + 1]),
            });
            for (k, key) in METHODS.iter().enumerate() {
                v[*key] = json!(m[k].steps[q]);
                v[format!("{key}_seconds")] = json!(m[k].seconds[q]);
            }
            v
        })
        .collect();
    let json = json!({
        "runs": n,
        "seed": seed,
        "axes": grid.axes.iter().map(|a| a.name.clone()).collect::<Vec<_>>(),
        "chain": names,
        "full_setup_seconds": setup,
        "methods": {
            "full": m[0].summary(&common),
            "chain_rct": m[1].summary(&common),
            "chain_full": m[2].summary(&common),
        },
        "common": common.len(),
        "chain_free_in_joint": { "chain_rct": joint_free[1], "chain_full": joint_free[2] },
        "moves_ratio_to_full": { "chain_rct": ratio(&m[1]), "chain_full": ratio(&m[2]) },
        "queries": queries,
        "note": "mean/std steps are over the `common` queries every method found; full's seconds \
                 exclude full_setup_seconds (one planner for all queries); chain_rct converges \
                 with `optimum`",
    });
    let [full, chain_rct, chain_full] = m;
    Ok(ChainComparison {
        full,
        chain_rct,
        chain_full,
        json,
    })
}
