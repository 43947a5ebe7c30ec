//! A path on the grid and its invariant checker (house style: checkers live in the library).

use crate::cspace::{Bitmap, Grid};

/// A sequence of grid cells (indices per axis), start first and target last. Each pair of
/// consecutive cells is one move: every axis changes by −1, 0 or +1 grid step (wrap-aware).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Path {
    pub cells: Vec<Vec<usize>>,
}

impl Path {
    /// A path from its cells.
    pub fn new(cells: Vec<Vec<usize>>) -> Self {
        Path { cells }
    }

    /// Number of moves (the path's cost): `cells.len() − 1`.
    pub fn steps(&self) -> usize {
        self.cells.len().saturating_sub(1)
    }

    /// Grid angles of every cell (Eq. 3.12).
    pub fn angles(&self, grid: &Grid) -> Vec<Vec<f64>> {
        self.cells.iter().map(|c| grid.angles(c)).collect()
    }

    /// Invariant checker. Holds iff the path is non-empty, starts at `start`, ends at
    /// `target`, every cell is inside the grid and free (`is_free`), and consecutive cells
    /// differ by at most one grid step on every axis (wrap-aware on full-turn axes) and are not
    /// equal (no zero moves).
    ///
    /// # Returns
    /// `Err` with a message naming the first offending cell.
    pub fn check(
        &self,
        grid: &Grid,
        is_free: impl Fn(&[usize]) -> bool,
        start: &[usize],
        target: &[usize],
    ) -> Result<(), String> {
        let (Some(first), Some(last)) = (self.cells.first(), self.cells.last()) else {
            return Err("path is empty".into());
        };
        if first.as_slice() != start {
            return Err(format!(
                "path starts at {first:?}, not at the start {start:?}"
            ));
        }
        if last.as_slice() != target {
            return Err(format!(
                "path ends at {last:?}, not at the target {target:?}"
            ));
        }
        for (n, c) in self.cells.iter().enumerate() {
            if c.len() != grid.dims() || c.iter().zip(&grid.axes).any(|(&i, a)| i >= a.count) {
                return Err(format!("cell {n} {c:?} is outside the grid"));
            }
            if !is_free(c) {
                return Err(format!("cell {n} {c:?} is in collision"));
            }
            if n > 0 {
                let p = &self.cells[n - 1];
                let mut moved = false;
                for (k, ax) in grid.axes.iter().enumerate() {
                    let d = ax.delta(p[k], c[k]);
                    if d.abs() > 1 {
                        return Err(format!(
                            "cells {} {p:?} → {n} {c:?}: axis `{}` jumps {d} steps",
                            n - 1,
                            ax.name
                        ));
                    }
                    moved |= d != 0;
                }
                if !moved {
                    return Err(format!(
                        "cells {} and {n} are both {c:?} (a zero move)",
                        n - 1
                    ));
                }
            }
        }
        Ok(())
    }

    /// [`Path::check`] against an occupancy bitmap of `grid` (1 = collision).
    pub fn check_bitmap(
        &self,
        grid: &Grid,
        occ: &Bitmap,
        start: &[usize],
        target: &[usize],
    ) -> Result<(), String> {
        self.check(grid, |c| !occ.get(grid.index(c)), start, target)
    }

    /// Panics with the checker's message if the path is invalid (for tests and debug checks).
    #[track_caller]
    pub fn assert_valid(&self, grid: &Grid, occ: &Bitmap, start: &[usize], target: &[usize]) {
        if let Err(e) = self.check_bitmap(grid, occ, start, target) {
            panic!("invalid path: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cspace::Axis;

    #[test]
    fn checker_catches_each_violation() {
        let g = Grid::new(vec![
            Axis {
                name: "t".into(),
                min: 0.0,
                step: 90.0,
                count: 4,
                wrap: true,
            },
            Axis {
                name: "e".into(),
                min: 0.0,
                step: 1.0,
                count: 3,
                wrap: false,
            },
        ]);
        let mut occ = Bitmap::new(g.len());
        occ.set(g.index(&[2, 2]), true);
        let ok = Path::new(vec![vec![0, 0], vec![3, 1], vec![2, 0]]);
        ok.assert_valid(&g, &occ, &[0, 0], &[2, 0]);
        let jump = Path::new(vec![vec![0, 0], vec![2, 0]]);
        assert!(jump
            .check_bitmap(&g, &occ, &[0, 0], &[2, 0])
            .unwrap_err()
            .contains("jumps"));
        let hit = Path::new(vec![vec![1, 1], vec![2, 2]]);
        assert!(hit
            .check_bitmap(&g, &occ, &[1, 1], &[2, 2])
            .unwrap_err()
            .contains("collision"));
        let zero = Path::new(vec![vec![1, 1], vec![1, 1]]);
        assert!(zero
            .check_bitmap(&g, &occ, &[1, 1], &[1, 1])
            .unwrap_err()
            .contains("zero"));
        let ends = Path::new(vec![vec![1, 1]]);
        assert!(ends.check_bitmap(&g, &occ, &[1, 1], &[1, 0]).is_err());
        assert!(Path::new(vec![])
            .check_bitmap(&g, &occ, &[1, 1], &[1, 1])
            .is_err());
        let out = Path::new(vec![vec![0, 2], vec![0, 3]]);
        assert!(out
            .check_bitmap(&g, &occ, &[0, 2], &[0, 3])
            .unwrap_err()
            .contains("outside"));
    }
}
