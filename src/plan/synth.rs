//! Synthetic C-spaces for tests and benchmarks: random blob obstacles on a grid of chosen axes
//! (the bundled scenes come from the build engine; these let the planner be measured alone).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cspace::{Axis, Bitmap, Grid};

/// An axis of `count` cells: full turn (`step = 360/count`, min 0) or bounded (`min = −10`,
/// `step = 5`), named `name`.
pub fn axis(name: &str, count: usize, wrap: bool) -> Axis {
    if wrap {
        Axis {
            name: name.into(),
            min: 0.0,
            step: 360.0 / count as f64,
            count,
            wrap,
        }
    } else {
        Axis {
            name: name.into(),
            min: -10.0,
            step: 5.0,
            count,
            wrap,
        }
    }
}

/// The thesis's 5° double-turret grid shape: t1, e1, t2, e2 = 72 × 15 × 72 × 15 (Table 3.1).
pub fn double_turret_axes() -> Vec<Axis> {
    vec![
        axis("t1", 72, true),
        axis("e1", 15, false),
        axis("t2", 72, true),
        axis("e2", 15, false),
    ]
}

/// Random blobs: `blobs` ellipsoids (wrap-aware), each with per-axis radii drawn from
/// `radius_frac` of the axis length (at least 0.5 cell), until about `occupied` of the grid is
/// blocked. Deterministic in `seed`.
pub fn blobs(grid: &Grid, occupied: f64, radius_frac: (f64, f64), seed: u64) -> Bitmap {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut occ = Bitmap::new(grid.len());
    let target = (occupied * grid.len() as f64) as usize;
    let dims = grid.dims();
    let mut idx = vec![0usize; dims];
    let mut guard = 0;
    while occ.count_ones() < target && guard < 10_000 {
        guard += 1;
        let c: Vec<f64> = grid
            .axes
            .iter()
            .map(|a| rng.random_range(0.0..a.count as f64))
            .collect();
        let r: Vec<f64> = grid
            .axes
            .iter()
            .map(|a| (rng.random_range(radius_frac.0..radius_frac.1) * a.count as f64).max(0.5))
            .collect();
        // Visit the bounding box of the blob only.
        let lo: Vec<isize> = (0..dims).map(|k| (c[k] - r[k]).floor() as isize).collect();
        let hi: Vec<isize> = (0..dims).map(|k| (c[k] + r[k]).ceil() as isize).collect();
        let mut cur = lo.clone();
        'walk: loop {
            let mut d2 = 0.0;
            let mut inside = true;
            for k in 0..dims {
                let a = &grid.axes[k];
                let v = if a.wrap {
                    cur[k].rem_euclid(a.count as isize) as usize
                } else if cur[k] < 0 || cur[k] >= a.count as isize {
                    inside = false;
                    0
                } else {
                    cur[k] as usize
                };
                idx[k] = v;
                let d = (cur[k] as f64 - c[k]) / r[k];
                d2 += d * d;
            }
            if inside && d2 <= 1.0 {
                occ.set(grid.index(&idx), true);
            }
            for k in (0..dims).rev() {
                cur[k] += 1;
                if cur[k] <= hi[k] {
                    continue 'walk;
                }
                cur[k] = lo[k];
            }
            break;
        }
    }
    occ
}

/// `n` random free cells, deterministic in `rng`; panics-free: gives up (returns fewer) when
/// the grid has no free cell.
pub fn random_free(grid: &Grid, occ: &Bitmap, rng: &mut ChaCha8Rng, n: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::with_capacity(n);
    if occ.count_ones() == occ.len() {
        return out;
    }
    while out.len() < n {
        let i = rng.random_range(0..grid.len());
        if !occ.get(i) {
            out.push(grid.unindex(i));
        }
    }
    out
}
