//! `--method full`: the exact minimum-move path over the whole n-D grid (not in the thesis).
//!
//! A bidirectional breadth-first search whose wavefronts are packed bitmaps (the `.cspace`
//! occupancy layout: row-major, last axis fastest, bit i of word ⌊i/64⌋). One BFS layer is
//! the Chebyshev dilation of the frontier, which is separable: dilating by {−1, 0, +1} along
//! each axis in turn reaches exactly the 3ⁿ − 1 neighbours of the contract's moves. A dilation
//! along axis k is a shift of the whole word array by the axis stride, masked so that no bit
//! crosses the end of the axis; a full-turn axis adds the shift by `(count − 1)·stride` that
//! carries the last slice to the first and back. Then `new = dilated ∧ free ∧ ¬visited`.
//!
//! Backtracking keeps, per side, the distance mod 3 of every visited cell (two bit planes):
//! neighbours' distances differ by at most one, so the neighbour whose code is `(d − 1) mod 3`
//! is exactly one layer closer.
//!
//! # Performance
//! One layer costs `dims` passes over the words (memory speed); a 72×15×72×15 grid is 18 225
//! words (146 KiB), so a layer takes tens of microseconds. Memory is 8 + 4·dims bit planes.

use crate::cspace::{Bitmap, Grid};

use super::path::Path;

/// Precomputed free space and per-axis boundary masks of one grid, reused across queries.
#[derive(Clone, Debug)]
pub struct FullPlanner {
    grid: Grid,
    n: usize,
    free: Vec<u64>,
    /// Per axis: cells whose index on that axis is not the last / not the first.
    not_hi: Vec<Vec<u64>>,
    not_lo: Vec<Vec<u64>>,
}

/// What a query returns beyond the path.
#[derive(Clone, Debug, Default)]
pub struct FullStats {
    /// BFS layers expanded (both sides together).
    pub layers: usize,
}

struct Side {
    visited: Vec<u64>,
    c0: Vec<u64>,
    c1: Vec<u64>,
    frontier: Vec<u64>,
    frontier_count: usize,
    depth: usize,
    origin: usize,
}

impl Side {
    fn new(n: usize, cell: usize) -> Side {
        let mut s = Side {
            visited: vec![0; n],
            c0: vec![0; n],
            c1: vec![0; n],
            frontier: vec![0; n],
            frontier_count: 1,
            depth: 0,
            origin: cell,
        };
        s.visited[cell >> 6] |= 1 << (cell & 63);
        s.frontier[cell >> 6] |= 1 << (cell & 63);
        s
    }
    fn code(&self, i: usize) -> usize {
        let (w, b) = (i >> 6, i & 63);
        ((self.c0[w] >> b) & 1 | ((self.c1[w] >> b) & 1) << 1) as usize
    }
    fn is_visited(&self, i: usize) -> bool {
        (self.visited[i >> 6] >> (i & 63)) & 1 == 1
    }
}

/// `out |= (x ∧ m) ≪ s` (`x ∧ ¬m` when `INV`) over the whole word array, towards higher bit
/// indices with zeros shifted in. Slices are cut to equal lengths so that the loop carries no
/// bounds checks and vectorises.
fn or_shl<const INV: bool>(out: &mut [u64], x: &[u64], m: &[u64], s: usize) {
    let n = x.len();
    let (q, r) = (s / 64, (s % 64) as u32);
    if q >= n {
        return;
    }
    let mask = |a: u64, b: u64| if INV { a & !b } else { a & b };
    out[q] |= mask(x[0], m[0]) << r;
    let len = n - q - 1;
    let (xa, ma) = (&x[..len], &m[..len]); // word w − q − 1
    let (xb, mb) = (&x[1..][..len], &m[1..][..len]); // word w − q
    let o = &mut out[q + 1..][..len];
    for i in 0..len {
        // `(a >> 1) >> (63 − r)` is `a >> (64 − r)` for r > 0 and 0 for r = 0.
        o[i] |= (mask(xb[i], mb[i]) << r) | ((mask(xa[i], ma[i]) >> 1) >> (63 - r));
    }
}

/// `out |= (x ∧ m) ≫ s` (`x ∧ ¬m` when `INV`), towards lower bit indices.
fn or_shr<const INV: bool>(out: &mut [u64], x: &[u64], m: &[u64], s: usize) {
    let n = x.len();
    let (q, r) = (s / 64, (s % 64) as u32);
    if q >= n {
        return;
    }
    let mask = |a: u64, b: u64| if INV { a & !b } else { a & b };
    out[n - q - 1] |= mask(x[n - 1], m[n - 1]) >> r;
    let len = n - q - 1;
    let (xa, ma) = (&x[q..][..len], &m[q..][..len]); // word w + q
    let (xb, mb) = (&x[q + 1..][..len], &m[q + 1..][..len]); // word w + q + 1
    let o = &mut out[..len];
    for i in 0..len {
        o[i] |= (mask(xa[i], ma[i]) >> r) | ((mask(xb[i], mb[i]) << 1) << (63 - r));
    }
}

/// One axis of the dilation: `out = x | (x ∧ ¬last) ≪ s | (x ∧ ¬first) ≫ s`, plus on a
/// full-turn axis `(x ∧ last) ≫ (count−1)·s | (x ∧ first) ≪ (count−1)·s` (`nh`, `nl` are the
/// "not last slice" / "not first slice" masks).
fn dilate_axis(x: &[u64], out: &mut [u64], nh: &[u64], nl: &[u64], s: usize, wrap: Option<usize>) {
    out.copy_from_slice(x);
    or_shl::<false>(out, x, nh, s);
    or_shr::<false>(out, x, nl, s);
    if let Some(ws) = wrap {
        or_shr::<true>(out, x, nh, ws);
        or_shl::<true>(out, x, nl, ws);
    }
}

impl FullPlanner {
    /// Prepare the search on `grid` with occupancy `occ` (1 = collision).
    pub fn new(grid: &Grid, occ: &Bitmap) -> FullPlanner {
        assert_eq!(grid.len(), occ.len(), "grid and bitmap sizes differ");
        let n = occ.words().len();
        let mut free: Vec<u64> = occ.words().iter().map(|w| !w).collect();
        if !occ.len().is_multiple_of(64) {
            free[n - 1] &= (1u64 << (occ.len() % 64)) - 1;
        }
        let mut not_hi = Vec::with_capacity(grid.dims());
        let mut not_lo = Vec::with_capacity(grid.dims());
        for k in 0..grid.dims() {
            let (s, c) = (grid.stride(k), grid.axes[k].count);
            let mut hi = vec![!0u64; n];
            let mut lo = vec![!0u64; n];
            // Cells with index_k == 0 / count−1 form runs of `s` bits every `s·c` bits.
            let block = s * c;
            let mut start = 0;
            while start < grid.len() {
                for i in start..start + s {
                    lo[i >> 6] &= !(1 << (i & 63));
                    let j = i + (c - 1) * s;
                    hi[j >> 6] &= !(1 << (j & 63));
                }
                start += block;
            }
            not_hi.push(hi);
            not_lo.push(lo);
        }
        FullPlanner {
            grid: grid.clone(),
            n,
            free,
            not_hi,
            not_lo,
        }
    }

    /// The grid this planner searches.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Is cell `i` (linear index) free?
    pub fn is_free(&self, i: usize) -> bool {
        (self.free[i >> 6] >> (i & 63)) & 1 == 1
    }

    /// One Chebyshev dilation of `src` into `dst` (all axes in turn); `tmp` is scratch.
    fn dilate(&self, src: &[u64], dst: &mut Vec<u64>, tmp: &mut Vec<u64>) {
        dst.copy_from_slice(src);
        for k in 0..self.grid.dims() {
            let ax = &self.grid.axes[k];
            if ax.count < 2 {
                continue;
            }
            std::mem::swap(dst, tmp);
            let s = self.grid.stride(k);
            let wrap = ax.wrap.then(|| (ax.count - 1) * s);
            dilate_axis(tmp, dst, &self.not_hi[k], &self.not_lo[k], s, wrap);
        }
    }

    /// The minimum-move path from `start` to `target` (grid indices), or `None` when the
    /// target is unreachable or either end is in collision.
    ///
    /// # Returns
    /// The path (start and target included) and search statistics.
    #[allow(clippy::needless_range_loop)] // one index over six word arrays
    pub fn plan(&self, start: &[usize], target: &[usize]) -> (Option<Path>, FullStats) {
        let mut stats = FullStats::default();
        let (si, ti) = (self.grid.index(start), self.grid.index(target));
        if !self.is_free(si) || !self.is_free(ti) {
            return (None, stats);
        }
        if si == ti {
            return (Some(Path::new(vec![start.to_vec()])), stats);
        }
        let n = self.n;
        let mut sides = [Side::new(n, si), Side::new(n, ti)];
        let mut dil = vec![0u64; n];
        let mut tmp = vec![0u64; n];
        loop {
            // Expand the side with the smaller frontier (see the module docs for why the first
            // meeting cell gives a shortest path whichever side grows).
            let a = if sides[0].frontier_count <= sides[1].frontier_count {
                0
            } else {
                1
            };
            self.dilate(&sides[a].frontier, &mut dil, &mut tmp);
            stats.layers += 1;
            let depth = sides[a].depth + 1;
            let (sa, sb) = {
                let (x, y) = sides.split_at_mut(1);
                if a == 0 {
                    (&mut x[0], &y[0])
                } else {
                    (&mut y[0], &x[0])
                }
            };
            let mut count = 0usize;
            let mut meet = None;
            for w in 0..n {
                let new = dil[w] & self.free[w] & !sa.visited[w];
                sa.frontier[w] = new;
                if new == 0 {
                    continue;
                }
                count += new.count_ones() as usize;
                sa.visited[w] |= new;
                match depth % 3 {
                    1 => sa.c0[w] |= new,
                    2 => sa.c1[w] |= new,
                    _ => {}
                }
                let m = new & sb.visited[w];
                if meet.is_none() && m != 0 {
                    meet = Some(w * 64 + m.trailing_zeros() as usize);
                }
            }
            sa.depth = depth;
            sa.frontier_count = count;
            if let Some(m) = meet {
                let mut to_start = self.backtrack(&sides[0], m);
                let to_target = self.backtrack(&sides[1], m);
                to_start.reverse();
                to_start.extend(to_target.into_iter().skip(1));
                return (Some(Path::new(to_start)), stats);
            }
            if count == 0 {
                return (None, stats);
            }
        }
    }

    /// Cells from `m` back to the side's origin, following distance codes down by one.
    fn backtrack(&self, side: &Side, m: usize) -> Vec<Vec<usize>> {
        let dims = self.grid.dims();
        let mut cur = self.grid.unindex(m);
        let mut out = vec![cur.clone()];
        let mut code = side.code(m);
        let mut nb = vec![0usize; dims];
        let mut at = m;
        while at != side.origin {
            let want = (code + 2) % 3;
            let mut next = None;
            // Offsets in {−1, 0, +1}ⁿ, enumerated as base-3 digits.
            'offsets: for o in 0..3usize.pow(dims as u32) {
                let mut r = o;
                let mut moved = false;
                for k in 0..dims {
                    let d = (r % 3) as isize - 1;
                    r /= 3;
                    moved |= d != 0;
                    match self.grid.axes[k].offset(cur[k], d) {
                        Some(v) => nb[k] = v,
                        None => continue 'offsets,
                    }
                }
                if !moved {
                    continue;
                }
                let i = self.grid.index(&nb);
                if side.is_visited(i) && side.code(i) == want {
                    next = Some(i);
                    break;
                }
            }
            at = next.expect("BFS backtrack found no cell one layer closer (bug)");
            cur.copy_from_slice(&nb);
            code = want;
            out.push(cur.clone());
        }
        out
    }
}
