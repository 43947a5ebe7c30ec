//! 2-D sections of an n-D C-space (thesis §3.1.2): the driven axes pair varies, every other axis
//! stays at a fixed grid index (the start values for the first pair, the target values of the
//! first pair for the second, Alg. 3.1 line 3).

use crate::cspace::{Bitmap, Grid};

/// A 2-D section: `counts[0] × counts[1]` cells, row-major (second axis fastest), over the
/// n-D axes `axes`. A 1-D section (one driven axis) has `counts[1] == 1` and a single axis.
#[derive(Clone, Debug)]
pub struct Section {
    /// The n-D axis numbers of the section's rows and (if any) columns.
    pub axes: Vec<usize>,
    /// Cells per section axis.
    pub counts: [usize; 2],
    /// Full-turn flags per section axis (the "Full Rot." columns of Table 3.2).
    pub wrap: [bool; 2],
    /// `true` = collision, index `i·counts[1] + j`.
    pub blocked: Vec<bool>,
}

/// The type of a section (Table 3.2 "Type of C-Space").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    /// No full-turn axis: one tile, one option.
    Rectangular,
    /// One full-turn axis: 3 tiles in a row or column, 3 options (Fig. 3.5).
    Circular,
    /// Two full-turn axes: 3×3 tiles, 9 options (Fig. 3.8).
    Torus,
}

impl Shape {
    /// Name as in the thesis and the `stats` JSON.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Rectangular => "rectangular",
            Shape::Circular => "circular",
            Shape::Torus => "torus",
        }
    }
}

impl Section {
    /// Cut the section over `axes` (one or two n-D axis numbers) through the cell `at`
    /// (its entries on `axes` are ignored).
    pub fn extract(grid: &Grid, occ: &Bitmap, axes: &[usize], at: &[usize]) -> Section {
        assert!(
            !axes.is_empty() && axes.len() <= 2,
            "a section has one or two axes"
        );
        let mut base_idx = at.to_vec();
        for &k in axes {
            base_idx[k] = 0;
        }
        let base = grid.index(&base_idx);
        let (a, b) = (axes[0], axes.get(1).copied());
        let counts = [grid.axes[a].count, b.map_or(1, |b| grid.axes[b].count)];
        let wrap = [grid.axes[a].wrap, b.is_some_and(|b| grid.axes[b].wrap)];
        let (sa, sb) = (grid.stride(a), b.map_or(0, |b| grid.stride(b)));
        let mut blocked = Vec::with_capacity(counts[0] * counts[1]);
        for i in 0..counts[0] {
            for j in 0..counts[1] {
                blocked.push(occ.get(base + i * sa + j * sb));
            }
        }
        Section {
            axes: axes.to_vec(),
            counts,
            wrap,
            blocked,
        }
    }

    /// Rectangular, circular or torus (§3.1.2.1–3).
    pub fn shape(&self) -> Shape {
        match (self.tiles()[0] == 3, self.tiles()[1] == 3) {
            (false, false) => Shape::Rectangular,
            (true, true) => Shape::Torus,
            _ => Shape::Circular,
        }
    }

    /// `i_end, j_end` of Alg. 3.1 line 4: 3 tiles along a full-turn axis, 1 otherwise.
    /// (A full-turn axis of a single cell has nowhere to go round: 1 tile.)
    pub fn tiles(&self) -> [usize; 2] {
        let t = |k: usize| {
            if self.wrap[k] && self.counts[k] > 1 {
                3
            } else {
                1
            }
        };
        [t(0), t(1)]
    }

    /// Collision at section cell `(i, j)`.
    #[inline]
    pub fn is_blocked(&self, i: usize, j: usize) -> bool {
        self.blocked[i * self.counts[1] + j]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cspace::Axis;

    #[test]
    fn section_matches_bitmap() {
        let ax = |n: &str, c, w| Axis {
            name: n.into(),
            min: 0.0,
            step: 360.0 / c as f64,
            count: c,
            wrap: w,
        };
        let g = Grid::new(vec![
            ax("a", 4, true),
            ax("b", 3, false),
            ax("c", 5, true),
            ax("d", 2, false),
        ]);
        let mut occ = Bitmap::new(g.len());
        for i in (0..g.len()).step_by(7) {
            occ.set(i, true);
        }
        let at = [1, 2, 3, 1];
        let s = Section::extract(&g, &occ, &[0, 2], &at);
        assert_eq!(s.counts, [4, 5]);
        assert_eq!(s.shape(), Shape::Torus);
        for i in 0..4 {
            for j in 0..5 {
                assert_eq!(s.is_blocked(i, j), occ.get(g.index(&[i, 2, j, 1])));
            }
        }
        let s1 = Section::extract(&g, &occ, &[1], &at);
        assert_eq!((s1.counts, s1.shape()), ([3, 1], Shape::Rectangular));
        assert_eq!(s1.is_blocked(2, 0), occ.get(g.index(&[1, 2, 3, 1])));
        let s2 = Section::extract(&g, &occ, &[3, 0], &at);
        assert_eq!((s2.shape(), s2.tiles()), (Shape::Circular, [1, 3]));
    }
}
