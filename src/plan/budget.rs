//! Memory and work the planners need, estimated from a file's axes before anything is
//! allocated (contract §1 *Resources*), so `plan` and `stats` on a huge file refuse up front.

use crate::cspace::Grid;
use crate::error::Result;
use crate::resources::{check_memory, estimate};

/// Most word operations one `--method full` query may spend (a word is 64 cells of one bit
/// plane; one BFS layer costs about `dims + 1` passes over the words its wavefront reaches, one
/// pass on the slab layout of large grids, whose passes run in cache: see `full.rs`).
/// It stops a corner-to-corner query on an empty 20000×20000 grid after 93 s on the loaded
/// 2-core dev machine (5·10¹⁰ took 961 s), and allows ~1200 layers on the whole
/// 180×36×180×36 W1 grid, far beyond its longest paths. A query beyond it stops with exit 2 instead of running for hours.
pub const FULL_MAX_WORK: u64 = 4_000_000_000;

/// Most random pairs `stats --runs` accepts.
pub const MAX_RUNS: u64 = 10_000_000;

/// Largest grid `stats` accepts: it runs thousands of queries with every method, so its time
/// grows with runs × grid; single queries on larger grids go through `plan`.
pub const STATS_MAX_CONFIGS: u64 = 1 << 27;

/// Bytes per run that `stats` keeps (two start/target cells, four methods' lengths and times).
const PER_RUN: f64 = 320.0;

/// Peak bytes of [`crate::plan::FullPlanner`]: [`crate::plan::FullPlanner::planes`] bit planes.
pub fn full_bytes(grid: &Grid) -> u64 {
    let planes = crate::plan::FullPlanner::planes(grid) as f64;
    estimate(grid.len() as u64, planes / 8.0, 1 << 20)
}

/// Peak bytes of rct (Alg. 3.1/3.2): its largest 2-D section, tiled 3× along each full-turn
/// axis, with one map byte and four u32 A* arrays per tiled cell, plus the section itself.
pub fn rct_bytes(grid: &Grid) -> u64 {
    let ax = &grid.axes;
    let tiles = |k: usize| {
        if ax[k].wrap && ax[k].count > 1 {
            3.0
        } else {
            1.0
        }
    };
    let mut worst = 0u64;
    for i in 0..ax.len() {
        let one = estimate(ax[i].count as u64, 1.0 + tiles(i) * 17.0, 0);
        worst = worst.max(one);
        for j in i + 1..ax.len() {
            let cells = (ax[i].count as u64).saturating_mul(ax[j].count as u64);
            worst = worst.max(estimate(cells, 1.0 + tiles(i) * tiles(j) * 17.0, 0));
        }
    }
    worst.saturating_add(1 << 20)
}

/// Refuse a `plan` whose planner would not fit in memory (`what` names the file).
pub fn check_plan(what: &str, grid: &Grid, full: bool) -> Result<()> {
    let need = if full {
        full_bytes(grid)
    } else {
        rct_bytes(grid)
    };
    check_memory(
        &format!(
            "{what}: planning on a grid of {} configurations ({})",
            grid.len(),
            if full {
                "--method full"
            } else {
                "--method rct"
            }
        ),
        need,
    )
}

/// Refuse `stats --runs` beyond [`MAX_RUNS`] or beyond memory (both planners are built).
pub fn check_stats(what: &str, grid: &Grid, runs: u64) -> Result<()> {
    crate::resources::check_work("stats --runs", runs, MAX_RUNS)?;
    crate::resources::check_work(
        &format!("{what}: grid configurations for stats"),
        grid.len() as u64,
        STATS_MAX_CONFIGS,
    )?;
    let need = full_bytes(grid)
        .saturating_add(rct_bytes(grid))
        .saturating_add(estimate(runs, PER_RUN, 0));
    check_memory(
        &format!(
            "{what}: {runs} random runs on a grid of {} configurations",
            grid.len()
        ),
        need,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cspace::Axis;

    fn ax(count: usize, wrap: bool) -> Axis {
        Axis {
            name: "a".into(),
            min: 0.0,
            step: if wrap { 360.0 / count as f64 } else { 1.0 },
            count,
            wrap,
        }
    }

    #[test]
    fn huge_grids_estimate_high() {
        let g = Grid::new(vec![ax(20000, false), ax(20000, false)]);
        assert!(full_bytes(&g) > 700 << 20);
        assert!(rct_bytes(&g) > 6 << 30);
        let t = Grid::new(vec![ax(180, true), ax(36, false)]);
        assert!(rct_bytes(&t) < 2 << 20);
        assert!(crate::resources::check_work("stats --runs", u64::MAX, MAX_RUNS).is_err());
    }
}
