//! A* on a tiled 2-D section (thesis Alg. 3.2 line 6, refs [55, 61]).
//!
//! The tiled map is `repmat(MAP2D, i_end, j_end)` of Alg. 3.2 line 1, never materialised: cell
//! `(i, j)` of the tiled map is cell `(i mod s₁, j mod s₂)` of the section. The tiled map itself
//! is bounded (its edges do not wrap), exactly as the thesis's repeated rectangle.
//!
//! Moves are the contract's: ±1/0 on both axes at once (8-connected), each costing 1. The
//! heuristic is the Chebyshev distance, admissible and consistent for these moves, so A*
//! returns a minimum-move path on the tiled map. Ties on `f` go to the larger `g` (deeper
//! nodes first), which keeps the open list small on open maps.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::section::Section;

/// Reusable A* buffers (sized on first use, stamped so that nothing is cleared per query).
#[derive(Default, Debug)]
pub struct AStar {
    g: Vec<u32>,
    parent: Vec<u32>,
    seen: Vec<u32>,
    closed: Vec<u32>,
    stamp: u32,
    heap: BinaryHeap<Reverse<(u32, u32, u32)>>,
    /// Nodes expanded by the last query.
    pub expanded: usize,
}

impl AStar {
    /// New, empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// A* from `start` to `target` on the `tiles[0] × tiles[1]` tiled map of `sec`, both in
    /// tiled coordinates. Returns the tiled cells of a minimum-move path, start and target
    /// included, or `None` when there is none (or an end is blocked).
    pub fn run(
        &mut self,
        sec: &Section,
        tiles: [usize; 2],
        start: (usize, usize),
        target: (usize, usize),
    ) -> Option<Vec<(usize, usize)>> {
        let (s1, s2) = (sec.counts[0], sec.counts[1]);
        let (rows, cols) = (s1 * tiles[0], s2 * tiles[1]);
        let len = rows * cols;
        if self.g.len() < len {
            self.g.resize(len, 0);
            self.parent.resize(len, 0);
            self.seen.resize(len, 0);
            self.closed.resize(len, 0);
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|v| *v = 0);
            self.closed.iter_mut().for_each(|v| *v = 0);
            self.stamp = 1;
        }
        let stamp = self.stamp;
        self.expanded = 0;
        self.heap.clear();
        let blocked = |i: usize, j: usize| sec.is_blocked(i % s1, j % s2);
        if blocked(start.0, start.1) || blocked(target.0, target.1) {
            return None;
        }
        let h = |i: usize, j: usize| i.abs_diff(target.0).max(j.abs_diff(target.1)) as u32;
        let id = |i: usize, j: usize| (i * cols + j) as u32;
        let s = id(start.0, start.1);
        let t = id(target.0, target.1);
        self.g[s as usize] = 0;
        self.seen[s as usize] = stamp;
        self.parent[s as usize] = s;
        self.heap.push(Reverse((h(start.0, start.1), u32::MAX, s)));
        while let Some(Reverse((_, _, u))) = self.heap.pop() {
            let ui = u as usize;
            if self.closed[ui] == stamp {
                continue;
            }
            self.closed[ui] = stamp;
            self.expanded += 1;
            if u == t {
                let mut cells = Vec::with_capacity(self.g[ui] as usize + 1);
                let mut v = u;
                loop {
                    cells.push(((v as usize) / cols, (v as usize) % cols));
                    if v == s {
                        break;
                    }
                    v = self.parent[v as usize];
                }
                cells.reverse();
                return Some(cells);
            }
            let (i, j) = (ui / cols, ui % cols);
            let gn = self.g[ui] + 1;
            for di in -1isize..=1 {
                let ni = i as isize + di;
                if ni < 0 || ni >= rows as isize {
                    continue;
                }
                for dj in -1isize..=1 {
                    let nj = j as isize + dj;
                    if (di == 0 && dj == 0) || nj < 0 || nj >= cols as isize {
                        continue;
                    }
                    let (ni, nj) = (ni as usize, nj as usize);
                    let v = id(ni, nj) as usize;
                    if self.closed[v] == stamp || blocked(ni, nj) {
                        continue;
                    }
                    if self.seen[v] != stamp || gn < self.g[v] {
                        self.seen[v] = stamp;
                        self.g[v] = gn;
                        self.parent[v] = u;
                        self.heap
                            .push(Reverse((gn + h(ni, nj), u32::MAX - gn, v as u32)));
                    }
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sec(rows: &[&str], wrap: [bool; 2]) -> Section {
        let counts = [rows.len(), rows[0].len()];
        let blocked = rows
            .iter()
            .flat_map(|r| r.bytes().map(|b| b == b'#'))
            .collect();
        Section {
            axes: vec![0, 1],
            counts,
            wrap,
            blocked,
        }
    }

    #[test]
    fn finds_shortest_and_detours() {
        let s = sec(&["....", ".##.", "...."], [false, false]);
        let mut a = AStar::new();
        let p = a.run(&s, [1, 1], (1, 0), (1, 3)).unwrap();
        assert_eq!(p.len() - 1, 3);
        let s = sec(&["..#..", "..#..", "..#.."], [false, true]);
        assert!(a.run(&s, [1, 1], (1, 0), (1, 4)).is_none());
        // On 3 tiles along the wrapped column axis, the way round exists: start in the middle
        // tile (Eq. 3.13), target in the left one (Eq. 3.14).
        let p = a.run(&s, [1, 3], (1, 5), (1, 4)).unwrap();
        assert_eq!(p.len() - 1, 1);
    }
}
