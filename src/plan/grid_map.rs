//! Angles ↔ grid indices: thesis Eq. 3.6/3.7 (rounding to the nearest grid, wrap-aware on
//! full-turn axes) and Eq. 3.12 (back to angles, mod 360 on full-turn axes).
//!
//! The thesis indexes grids from 1 (`θ_in + (θ_g − 1)·δθ`); here indices start at 0, so
//! Eq. 3.12 reads `θ = θ_in + θ_g·δθ`, which is [`Axis::value`](crate::cspace::Axis::value).

use crate::cspace::{Bitmap, Grid};
use crate::error::{Error, Result};

/// Eq. 3.6/3.7: snap `angles` (one per axis) to grid indices. `what` names the point in errors
/// ("--start", "--target").
///
/// # Errors
/// [`Error::Input`] for a wrong number of angles or an angle outside a non-wrap axis's range.
pub fn to_grid(grid: &Grid, angles: &[f64], what: &str) -> Result<Vec<usize>> {
    if angles.len() != grid.dims() {
        return Err(Error::input(format!(
            "{what}: {} angles given, the C-space has {} axes ({})",
            angles.len(),
            grid.dims(),
            axis_names(grid).join(",")
        )));
    }
    grid.snap(angles).map_err(|k| {
        let ax = &grid.axes[k];
        Error::input(format!(
            "{what}: {} = {} is outside axis `{}` range [{}, {}] (it does not wrap)",
            ax.name,
            angles[k],
            ax.name,
            ax.min,
            ax.max()
        ))
    })
}

/// Eq. 3.12: grid indices → grid angles (deg); full-turn axes lie in `[min, min + 360)`.
pub fn to_angles(grid: &Grid, idx: &[usize]) -> Vec<f64> {
    grid.angles(idx)
}

/// Axis names, in order.
pub fn axis_names(grid: &Grid) -> Vec<String> {
    grid.axes.iter().map(|a| a.name.clone()).collect()
}

/// Wrap-aware Chebyshev distance in grid steps between two cells.
pub fn chebyshev(grid: &Grid, a: &[usize], b: &[usize]) -> usize {
    grid.axes
        .iter()
        .zip(a.iter().zip(b))
        .map(|(ax, (&x, &y))| ax.delta(x, y).unsigned_abs())
        .max()
        .unwrap_or(0)
}

/// The free cell nearest to `idx` (wrap-aware Euclidean distance in grid steps, ties to the
/// lowest index); `None` when every cell collides. Used in "start is in collision" errors.
pub fn nearest_free(grid: &Grid, occ: &Bitmap, idx: &[usize]) -> Option<Vec<usize>> {
    // Boxes of growing Chebyshev radius R first: a cell outside the box is at least R + 1 steps
    // away on some axis, so a free cell in the box with d² < (R + 1)² is the nearest (ties by
    // index, as the scan below). The 6-D grid has 1.3·10⁹ cells; the scan takes minutes there.
    let dims = grid.dims();
    let mut r = 1usize;
    loop {
        let side = (2 * r + 1) as f64;
        let wraps_onto_itself = grid.axes.iter().any(|a| a.wrap && 2 * r + 1 > a.count);
        if side.powi(dims as i32) > (1u64 << 22) as f64
            || side.powi(dims as i32) > grid.len() as f64
            || wraps_onto_itself
        {
            break;
        }
        let mut best: Option<(usize, usize)> = None;
        let mut cell = vec![0usize; dims];
        'boxes: for o in 0..(2 * r + 1).pow(dims as u32) {
            let mut rem = o;
            let mut d2 = 0;
            for k in 0..dims {
                let d = (rem % (2 * r + 1)) as isize - r as isize;
                rem /= 2 * r + 1;
                match grid.axes[k].offset(idx[k], d) {
                    Some(v) => cell[k] = v,
                    None => continue 'boxes,
                }
                d2 += d.unsigned_abs().pow(2);
            }
            let i = grid.index(&cell);
            if !occ.get(i) && best.is_none_or(|b| (d2, i) < b) {
                best = Some((d2, i));
            }
        }
        if let Some((d2, i)) = best {
            if d2 < (r + 1) * (r + 1) {
                return Some(grid.unindex(i));
            }
        }
        r += 1;
    }
    nearest_free_scan(grid, occ, idx)
}

/// [`nearest_free`] by scanning every free cell.
pub fn nearest_free_scan(grid: &Grid, occ: &Bitmap, idx: &[usize]) -> Option<Vec<usize>> {
    let mut best: Option<(usize, usize)> = None;
    let mut cell = vec![0usize; grid.dims()];
    for (w, &word) in occ.words().iter().enumerate() {
        let mut free = !word;
        if w == occ.words().len() - 1 && !occ.len().is_multiple_of(64) {
            free &= (1u64 << (occ.len() % 64)) - 1;
        }
        while free != 0 {
            let i = w * 64 + free.trailing_zeros() as usize;
            free &= free - 1;
            let mut r = i;
            for (k, c) in cell.iter_mut().enumerate() {
                *c = r / grid.stride(k);
                r %= grid.stride(k);
            }
            let d2: usize = grid
                .axes
                .iter()
                .zip(cell.iter().zip(idx))
                .map(|(ax, (&x, &y))| ax.delta(y, x).unsigned_abs().pow(2))
                .sum();
            if best.is_none_or(|(bd, _)| d2 < bd) {
                best = Some((d2, i));
            }
        }
    }
    best.map(|(_, i)| grid.unindex(i))
}

/// Format angles compactly for messages: `[40, -10, 320, 50]`.
pub fn fmt_angles(a: &[f64]) -> String {
    let s: Vec<String> = a.iter().map(|v| format!("{v}")).collect();
    format!("[{}]", s.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cspace::Axis;

    fn grid() -> Grid {
        Grid::new(vec![
            Axis {
                name: "t1".into(),
                min: 0.0,
                step: 5.0,
                count: 72,
                wrap: true,
            },
            Axis {
                name: "e1".into(),
                min: -10.0,
                step: 5.0,
                count: 15,
                wrap: false,
            },
        ])
    }

    #[test]
    fn eq_3_6_rounds_and_wraps() {
        let g = grid();
        assert_eq!(to_grid(&g, &[362.4, -10.0], "s").unwrap(), vec![0, 0]);
        assert_eq!(to_grid(&g, &[-5.0, 2.6], "s").unwrap(), vec![71, 3]);
        assert!(to_grid(&g, &[0.0, 61.0], "s").is_err());
        assert!(to_grid(&g, &[0.0], "s").is_err());
        assert_eq!(to_angles(&g, &[71, 14]), vec![355.0, 60.0]);
    }

    #[test]
    fn nearest_free_boxes_match_the_scan() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..300 {
            let dims = rng.random_range(1..=4);
            let axes: Vec<_> = (0..dims)
                .map(|k| {
                    crate::plan::synth::axis(
                        &format!("a{k}"),
                        rng.random_range(1..12),
                        rng.random_bool(0.5),
                    )
                })
                .collect();
            let g = Grid::new(axes);
            let mut occ = Bitmap::new(g.len());
            let p = rng.random_range(0.5..1.0);
            for i in 0..g.len() {
                occ.set(i, rng.random_bool(p));
            }
            let at = g.unindex(rng.random_range(0..g.len()));
            assert_eq!(
                nearest_free(&g, &occ, &at),
                nearest_free_scan(&g, &occ, &at)
            );
        }
    }

    #[test]
    fn nearest_free_wraps() {
        let g = grid();
        let mut occ = Bitmap::new(g.len());
        for i in 0..g.len() {
            occ.set(i, true);
        }
        occ.set(g.index(&[70, 5]), false);
        assert_eq!(nearest_free(&g, &occ, &[1, 5]), Some(vec![70, 5]));
        occ.set(g.index(&[70, 5]), true);
        assert_eq!(nearest_free(&g, &occ, &[1, 5]), None);
    }
}
