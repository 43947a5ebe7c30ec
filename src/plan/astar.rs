//! A* on a tiled 2-D section (thesis Alg. 3.2 line 6, refs [55, 61]).
//!
//! The tiled map is `repmat(MAP2D, i_end, j_end)` of Alg. 3.2 line 1, never materialised: cell
//! `(i, j)` of the tiled map is cell `(i mod s₁, j mod s₂)` of the section. The tiled map itself
//! is bounded (its edges do not wrap), exactly as the thesis's repeated rectangle.
//!
//! Moves are the contract's: ±1/0 on both axes at once (8-connected), each costing 1. The
//! heuristic is the Chebyshev distance, admissible and consistent for these moves, so A*
//! returns a minimum-move path on the tiled map. The open list is a bucket queue on `f`
//! (integer costs), last in first out within a bucket, so ties go to recently reached, deep
//! nodes, which keeps the search narrow on open maps.

use super::section::Section;

/// Reusable A* buffers (sized on first use, stamped so that nothing is cleared per query).
#[derive(Default, Debug)]
pub struct AStar {
    /// The tiled map with a one-cell blocked border, row-major, `cols + 2` wide.
    map: Vec<bool>,
    rows: usize,
    cols: usize,
    g: Vec<u32>,
    parent: Vec<u32>,
    seen: Vec<u32>,
    closed: Vec<u32>,
    stamp: u32,
    /// Bucket queue on `f` (moves cost 1, so `f` is a small integer that never decreases with a
    /// consistent heuristic); last in, first out within a bucket, which prefers deep nodes.
    buckets: Vec<Vec<u32>>,
    /// Nodes expanded by the last query.
    pub expanded: usize,
    /// The last query emptied its open list: its closed set is the start's whole component.
    pub exhausted: bool,
}

impl AStar {
    /// New, empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Alg. 3.2 line 1: lay out `repmat(MAP2D, tiles[0], tiles[1])` of `sec` (with a blocked
    /// border, so that moves need no bounds checks) for the following [`AStar::run`] calls.
    pub fn load(&mut self, sec: &Section, tiles: [usize; 2]) {
        let (s1, s2) = (sec.counts[0], sec.counts[1]);
        self.rows = s1 * tiles[0];
        self.cols = s2 * tiles[1];
        let w = self.cols + 2;
        let len = (self.rows + 2) * w;
        self.map.clear();
        self.map.resize(len, true);
        for i in 0..self.rows {
            let src = &sec.blocked[(i % s1) * s2..(i % s1 + 1) * s2];
            let row = &mut self.map[(i + 1) * w + 1..(i + 1) * w + 1 + self.cols];
            for tile in row.chunks_mut(s2) {
                tile.copy_from_slice(src);
            }
        }
        if self.g.len() < len {
            self.g.resize(len, 0);
            self.parent.resize(len, 0);
            self.seen.resize(len, 0);
            self.closed.resize(len, 0);
        }
    }

    /// A* from `start` to `target`, tiled coordinates, on the map of the last
    /// [`AStar::load`]. Returns the tiled cells of a minimum-move path, start and target
    /// included, or `None` when there is none (or an end is blocked).
    pub fn run(
        &mut self,
        start: (usize, usize),
        target: (usize, usize),
    ) -> Option<Vec<(usize, usize)>> {
        let w = self.cols + 2;
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|v| *v = 0);
            self.closed.iter_mut().for_each(|v| *v = 0);
            self.stamp = 1;
        }
        let stamp = self.stamp;
        self.expanded = 0;
        self.exhausted = false;
        for b in &mut self.buckets {
            b.clear();
        }
        let id = |(i, j): (usize, usize)| ((i + 1) * w + j + 1) as u32;
        let (s, t) = (id(start), id(target));
        if self.map[s as usize] || self.map[t as usize] {
            return None;
        }
        let (ti, tj) = (t as usize / w, t as usize % w);
        let h = |v: usize| (v / w).abs_diff(ti).max((v % w).abs_diff(tj)) as u32;
        let offs: [isize; 8] = {
            let w = w as isize;
            [-w - 1, -w, -w + 1, -1, 1, w - 1, w, w + 1]
        };
        self.g[s as usize] = 0;
        self.seen[s as usize] = stamp;
        self.parent[s as usize] = s;
        let f0 = h(s as usize) as usize;
        let mut f = f0;
        let push = |b: &mut Vec<Vec<u32>>, f: usize, v: u32| {
            if b.len() <= f - f0 {
                b.resize_with(f - f0 + 1, Vec::new);
            }
            b[f - f0].push(v);
        };
        push(&mut self.buckets, f0, s);
        // Pop the next node: the last pushed of the lowest non-empty `f` bucket.
        let pop = |b: &mut Vec<Vec<u32>>, f: &mut usize| -> Option<u32> {
            loop {
                match b.get_mut(*f - f0)?.pop() {
                    Some(u) => return Some(u),
                    None => *f += 1,
                }
            }
        };
        while let Some(u) = pop(&mut self.buckets, &mut f) {
            let ui = u as usize;
            if self.closed[ui] == stamp {
                continue;
            }
            self.closed[ui] = stamp;
            self.expanded += 1;
            if u == t {
                let mut cells = Vec::with_capacity(self.g[ui] as usize + 1);
                let mut v = u as usize;
                loop {
                    cells.push((v / w - 1, v % w - 1));
                    if v == s as usize {
                        break;
                    }
                    v = self.parent[v] as usize;
                }
                cells.reverse();
                return Some(cells);
            }
            let gn = self.g[ui] + 1;
            for &o in &offs {
                let v = (ui as isize + o) as usize;
                if self.map[v] || self.closed[v] == stamp {
                    continue;
                }
                if self.seen[v] != stamp || gn < self.g[v] {
                    self.seen[v] = stamp;
                    self.g[v] = gn;
                    self.parent[v] = u;
                    push(&mut self.buckets, (gn + h(v)) as usize, v as u32);
                }
            }
        }
        self.exhausted = true;
        None
    }

    /// After an exhausted query: is tiled cell `(i, j)` in the start's component?
    pub fn in_component(&self, (i, j): (usize, usize)) -> bool {
        debug_assert!(self.exhausted);
        self.closed[(i + 1) * (self.cols + 2) + j + 1] == self.stamp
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
        a.load(&s, [1, 1]);
        let p = a.run((1, 0), (1, 3)).unwrap();
        assert_eq!(p.len() - 1, 3);
        let s = sec(&["..#..", "..#..", "..#.."], [false, true]);
        a.load(&s, [1, 1]);
        assert!(a.run((1, 0), (1, 4)).is_none());
        assert!(a.exhausted && a.in_component((0, 1)) && !a.in_component((0, 3)));
        // On 3 tiles along the wrapped column axis, the way round exists: start in the middle
        // tile (Eq. 3.13), target in the left one (Eq. 3.14).
        a.load(&s, [1, 3]);
        let p = a.run((1, 5), (1, 4)).unwrap();
        assert_eq!(p.len() - 1, 1);
    }
}
