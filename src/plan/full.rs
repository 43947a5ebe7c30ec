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
//! One layer costs `dims` passes over the words the wavefront can reach: every buffer keeps
//! the blocks of `BLOCK` (16) words that may hold set bits, and a pass touches only the blocks
//! its shifts can reach from them. A 72×15×72×15 grid is 18 225 words (146 KiB). Memory is
//! about 11 + 2·dims bit planes.
//!
//! Grids of 2²⁰ words and more (the 6-D file: 19.7 M words) are searched as slabs of their
//! trailing axes instead ([`Slabs`]): the same layers with no full-size mask planes, about a
//! fifth of the memory traffic per layer, and 11 bit planes.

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
    /// The slab layout of a large grid (see [`Slabs`]); `None`: the flat search above.
    slabs: Option<Slabs>,
}

/// A large grid searched as slabs: the trailing `inner` axes span a whole number of words
/// (18 225 for the 6-D grid's last four axes, 146 KiB, cache-resident), so the leading
/// ("outer") axes move whole slabs without bit shifts. One layer is the dilation of every
/// active slab along the inner axes (with slab-sized edge masks, the same for every slab), then
/// along the outer axes slab by slab, the last outer axis fused with the update of the
/// visited planes. No full-size mask plane is built, and a layer streams about 16 planes
/// instead of about 90.
#[derive(Clone, Debug)]
struct Slabs {
    /// Words per slab.
    words: usize,
    /// Inner axes with at least two values: bit stride, wrap shift, not-last / not-first masks.
    inner: Vec<InnerAxis>,
    /// Outer axes with at least two values: stride in slabs, count, full turn.
    outer: Vec<(usize, usize, bool)>,
}

#[derive(Clone, Debug)]
struct InnerAxis {
    s: usize,
    wrap: Option<usize>,
    nh: Vec<u64>,
    nl: Vec<u64>,
}

/// Grids of fewer words keep the flat search (2-D and 4-D files: their speed is unchanged).
const SLAB_MIN_GRID_WORDS: usize = 1 << 20;
/// Smallest slab worth its per-slab overhead.
const SLAB_MIN_WORDS: usize = 1024;

/// The inner axes of the slab layout of `grid`: the fewest trailing axes whose cells fill a
/// whole number of words, at least `min_words`, leaving at least one outer axis.
fn slab_inner_axes(grid: &Grid, min_words: usize) -> Option<usize> {
    let dims = grid.dims();
    let mut bits = 1usize;
    for m in (1..dims).rev() {
        bits = bits.checked_mul(grid.axes[m].count)?;
        if bits.is_multiple_of(64) && bits / 64 >= min_words {
            return Some(dims - m);
        }
    }
    None
}

/// The neighbour slabs of slab `j` one step down and up an outer axis (stride `so` slabs,
/// `c` values), across the seam of a full turn.
fn slab_nbrs(j: usize, (so, c, wrap): (usize, usize, bool)) -> [Option<usize>; 2] {
    let idx = (j / so) % c;
    let lo = if idx > 0 {
        Some(j - so)
    } else {
        wrap.then(|| j + (c - 1) * so)
    };
    let hi = if idx + 1 < c {
        Some(j + so)
    } else {
        wrap.then(|| j - (c - 1) * so)
    };
    [lo, hi]
}

/// Active slabs after one step along an outer axis from the active slabs `from`.
fn slab_reach(from: &[bool], ax: (usize, usize, bool)) -> Vec<bool> {
    let mut to = from.to_vec();
    for (j, _) in from.iter().enumerate().filter(|(_, &a)| a) {
        for nb in slab_nbrs(j, ax).into_iter().flatten() {
            to[nb] = true;
        }
    }
    to
}

/// The active source slabs that dilation along an outer axis ORs into slab `j`.
fn slab_sources(
    j: usize,
    act: &[bool],
    ax: (usize, usize, bool),
) -> impl Iterator<Item = usize> + '_ {
    let [lo, hi] = slab_nbrs(j, ax);
    std::iter::once(Some(j))
        .chain([lo, hi])
        .flatten()
        .filter(move |&k| act[k])
}

/// What a query returns beyond the path.
#[derive(Clone, Debug, Default)]
pub struct FullStats {
    /// BFS layers expanded (both sides together).
    pub layers: usize,
}

/// Words per activity block: a buffer's words outside its active blocks are all zero, so the
/// passes of a layer only touch the blocks the wavefront can reach.
const BLOCK: usize = 16;

/// A word array with the blocks that may hold set bits (all others are zero).
struct Buf {
    w: Vec<u64>,
    act: Vec<bool>,
    /// Words per block: [`BLOCK`], or a slab.
    blk: usize,
}

impl Buf {
    fn new(n: usize, blk: usize) -> Buf {
        Buf {
            w: vec![0; n],
            act: vec![false; n.div_ceil(blk)],
            blk,
        }
    }
    /// Make `act` the active set: zero the blocks that leave it.
    fn retire(&mut self, act: &[bool]) {
        let (n, blk) = (self.w.len(), self.blk);
        for (b, (old, &new)) in self.act.iter_mut().zip(act).enumerate() {
            if *old && !new {
                self.w[b * blk..((b + 1) * blk).min(n)].fill(0);
            }
            *old = new;
        }
    }
}

/// Maximal runs `[w0, w1)` of words of active blocks.
fn runs(act: &[bool], n: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
    let mut b = 0;
    std::iter::from_fn(move || {
        while b < act.len() && !act[b] {
            b += 1;
        }
        if b == act.len() {
            return None;
        }
        let b0 = b;
        while b < act.len() && act[b] {
            b += 1;
        }
        Some((b0 * BLOCK, (b * BLOCK).min(n)))
    })
}

struct Side {
    visited: Vec<u64>,
    c0: Vec<u64>,
    c1: Vec<u64>,
    frontier: Buf,
    frontier_count: usize,
    depth: usize,
    origin: usize,
}

impl Side {
    fn new(n: usize, blk: usize, cell: usize) -> Side {
        let mut s = Side {
            visited: vec![0; n],
            c0: vec![0; n],
            c1: vec![0; n],
            frontier: Buf::new(n, blk),
            frontier_count: 1,
            depth: 0,
            origin: cell,
        };
        s.visited[cell >> 6] |= 1 << (cell & 63);
        s.frontier.w[cell >> 6] |= 1 << (cell & 63);
        s.frontier.act[(cell >> 6) / blk] = true;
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

/// `out[w] |= ((x ∧ m) ≪ s)[w]` for `w` in `w0..w1` (`x ∧ ¬m` when `INV`): towards higher
/// bit indices, zeros shifted in. Slices are cut to equal lengths so that the loop carries no
/// bounds checks and vectorises.
fn or_shl<const INV: bool>(out: &mut [u64], x: &[u64], m: &[u64], s: usize, w0: usize, w1: usize) {
    let n = x.len();
    let (q, r) = (s / 64, (s % 64) as u32);
    if q >= n {
        return;
    }
    let mask = |a: u64, b: u64| if INV { a & !b } else { a & b };
    if (w0..w1).contains(&q) {
        out[q] |= mask(x[0], m[0]) << r;
    }
    let start = w0.max(q + 1);
    if start >= w1 {
        return;
    }
    let len = w1 - start;
    let (xa, ma) = (&x[start - q - 1..][..len], &m[start - q - 1..][..len]); // word w − q − 1
    let (xb, mb) = (&x[start - q..][..len], &m[start - q..][..len]); // word w − q
    par_rows(&mut out[start..w1], |c0, o| {
        let n = o.len();
        let (xa, ma, xb, mb) = (
            &xa[c0..][..n],
            &ma[c0..][..n],
            &xb[c0..][..n],
            &mb[c0..][..n],
        );
        for i in 0..n {
            // `(a >> 1) >> (63 − r)` is `a >> (64 − r)` for r > 0 and 0 for r = 0.
            o[i] |= (mask(xb[i], mb[i]) << r) | ((mask(xa[i], ma[i]) >> 1) >> (63 - r));
        }
    });
}

/// Words per parallel task of a pass: small runs (the early layers) stay on one thread.
const PAR_WORDS: usize = 1 << 15;

/// `f(offset, chunk)` over chunks of `o`, in parallel when `o` is long (the 6-D grid's layers
/// touch 20 M words per pass).
fn par_rows(o: &mut [u64], f: impl Fn(usize, &mut [u64]) + Sync) {
    use rayon::prelude::*;
    if o.len() <= PAR_WORDS {
        f(0, o);
    } else {
        o.par_chunks_mut(PAR_WORDS)
            .enumerate()
            .for_each(|(c, oc)| f(c * PAR_WORDS, oc));
    }
}

/// `out[w] |= ((x ∧ m) ≫ s)[w]` for `w` in `w0..w1` (`x ∧ ¬m` when `INV`): towards lower bit
/// indices.
fn or_shr<const INV: bool>(out: &mut [u64], x: &[u64], m: &[u64], s: usize, w0: usize, w1: usize) {
    let n = x.len();
    let (q, r) = (s / 64, (s % 64) as u32);
    if q >= n {
        return;
    }
    let mask = |a: u64, b: u64| if INV { a & !b } else { a & b };
    let last = n - q - 1;
    if (w0..w1).contains(&last) {
        out[last] |= mask(x[n - 1], m[n - 1]) >> r;
    }
    let end = w1.min(last);
    if w0 >= end {
        return;
    }
    let len = end - w0;
    let (xa, ma) = (&x[w0 + q..][..len], &m[w0 + q..][..len]); // word w + q
    let (xb, mb) = (&x[w0 + q + 1..][..len], &m[w0 + q + 1..][..len]); // word w + q + 1
    par_rows(&mut out[w0..end], |c0, o| {
        let n = o.len();
        let (xa, ma, xb, mb) = (
            &xa[c0..][..n],
            &ma[c0..][..n],
            &xb[c0..][..n],
            &mb[c0..][..n],
        );
        for i in 0..n {
            o[i] |= (mask(xa[i], ma[i]) >> r) | ((mask(xb[i], mb[i]) << 1) << (63 - r));
        }
    });
}

/// One axis of the dilation of a whole slab in one pass: `out = x | (x ≪ s ∧ nl) | (x ≫ s ∧ nh)`
/// and on a full-turn axis `| (x ≫ ws ∧ ¬nl) | (x ≪ ws ∧ ¬nh)`. The masks select by the
/// destination slice (a bit shifted up by `s` out of the last slice lands in the first, one
/// shifted down by `ws` from the last slice lands in the first only), so each word reads them
/// once, at its own index. Used where `x` is cache-resident.
fn dilate_words<const WRAP: bool>(
    out: &mut [u64],
    x: &[u64],
    nh: &[u64],
    nl: &[u64],
    s: usize,
    ws: usize,
) {
    let n = x.len();
    let get = |i: isize| {
        if i >= 0 && (i as usize) < n {
            x[i as usize]
        } else {
            0
        }
    };
    let up = |i: usize, s: usize| {
        let (q, r, i) = ((s / 64) as isize, (s % 64) as u32, i as isize);
        (get(i - q) << r) | ((get(i - q - 1) >> 1) >> (63 - r))
    };
    let down = |i: usize, s: usize| {
        let (q, r, i) = ((s / 64) as isize, (s % 64) as u32, i as isize);
        (get(i + q) >> r) | ((get(i + q + 1) << 1) << (63 - r))
    };
    let edge = |i: usize| {
        let mut v = x[i] | (up(i, s) & nl[i]) | (down(i, s) & nh[i]);
        if WRAP {
            v |= (down(i, ws) & !nl[i]) | (up(i, ws) & !nh[i]);
        }
        v
    };
    // A wrap shift of most of the slab (the slab's first axis: (c − 1)·s) only reaches the first
    // and last slices: the plain shifts in one pass, then the wrap terms over the words they
    // reach. A short wrap shift (an inner axis) is fused into the one pass.
    let wq = ws / 64;
    if WRAP && wq + 1 >= n / 4 {
        dilate_words::<false>(out, x, nh, nl, s, 0);
        for i in 0..n.saturating_sub(wq) {
            out[i] |= down(i, ws) & !nl[i];
        }
        for i in wq.min(n)..n {
            out[i] |= up(i, ws) & !nh[i];
        }
        return;
    }
    // Interior words read every neighbour word in range; the few at the ends go through `edge`.
    let far = if WRAP { s.max(ws) } else { s } / 64 + 1;
    let (lo, hi) = (far.min(n), n.saturating_sub(far).max(far.min(n)));
    for i in (0..lo).chain(hi..n) {
        out[i] = edge(i);
    }
    if lo >= hi {
        return;
    }
    let len = hi - lo;
    let (q, r) = (s / 64, (s % 64) as u32);
    let (o, xc, mh, ml) = (&mut out[lo..hi], &x[lo..hi], &nh[lo..hi], &nl[lo..hi]);
    let (ua, ub) = (&x[lo - q..][..len], &x[lo - q - 1..][..len]);
    let (da, db) = (&x[lo + q..][..len], &x[lo + q + 1..][..len]);
    if !WRAP {
        for i in 0..len {
            let u = (ua[i] << r) | ((ub[i] >> 1) >> (63 - r));
            let d = (da[i] >> r) | ((db[i] << 1) << (63 - r));
            o[i] = xc[i] | (u & ml[i]) | (d & mh[i]);
        }
        return;
    }
    let wr = (ws % 64) as u32;
    let (wua, wub) = (&x[lo - wq..][..len], &x[lo - wq - 1..][..len]);
    let (wda, wdb) = (&x[lo + wq..][..len], &x[lo + wq + 1..][..len]);
    for i in 0..len {
        let u = (ua[i] << r) | ((ub[i] >> 1) >> (63 - r));
        let d = (da[i] >> r) | ((db[i] << 1) << (63 - r));
        let wu = (wua[i] << wr) | ((wub[i] >> 1) >> (63 - wr));
        let wd = (wda[i] >> wr) | ((wdb[i] << 1) << (63 - wr));
        o[i] = xc[i] | (u & ml[i]) | (d & mh[i]) | (wd & !ml[i]) | (wu & !mh[i]);
    }
}

/// Mark the blocks holding words `lo..=hi` (clamped to the array) in `act`.
fn mark(act: &mut [bool], n: usize, lo: isize, hi: isize) {
    let (lo, hi) = (lo.max(0), hi.min(n as isize - 1));
    if lo > hi {
        return;
    }
    act[lo as usize / BLOCK..=hi as usize / BLOCK].fill(true);
}

/// The blocks that a shift by `s` bits up and down (and by `ws` for a wrap axis) can reach from
/// the active blocks `from`.
fn reach(from: &[bool], to: &mut [bool], n: usize, s: usize, wrap: Option<usize>) {
    to.fill(false);
    for (b, _) in from.iter().enumerate().filter(|(_, &a)| a) {
        let (a, e) = (
            (b * BLOCK) as isize,
            (((b + 1) * BLOCK).min(n) - 1) as isize,
        );
        mark(to, n, a, e);
        for sh in std::iter::once(s).chain(wrap) {
            let q = (sh / 64) as isize;
            mark(to, n, a + q, e + q + 1); // up: words move up q, bits carry one further
            mark(to, n, a - q - 1, e - q); // down
        }
    }
}

/// One axis of the dilation over the active blocks: `out = x | (x ∧ ¬last) ≪ s |
/// (x ∧ ¬first) ≫ s`, plus on a full-turn axis `(x ∧ last) ≫ (count−1)·s |
/// (x ∧ first) ≪ (count−1)·s` (`nh`, `nl` are the "not last slice" / "not first slice" masks).
fn dilate_axis(
    x: &Buf,
    out: &mut Buf,
    act: &mut [bool],
    nh: &[u64],
    nl: &[u64],
    s: usize,
    wrap: Option<usize>,
) {
    let n = x.w.len();
    reach(&x.act, act, n, s, wrap);
    out.retire(act);
    for (w0, w1) in runs(act, n) {
        out.w[w0..w1].copy_from_slice(&x.w[w0..w1]);
        or_shl::<false>(&mut out.w, &x.w, nh, s, w0, w1);
        or_shr::<false>(&mut out.w, &x.w, nl, s, w0, w1);
        if let Some(ws) = wrap {
            or_shr::<true>(&mut out.w, &x.w, nh, ws, w0, w1);
            or_shl::<true>(&mut out.w, &x.w, nl, ws, w0, w1);
        }
    }
}

/// The plane of `n` words over `len` cells with 0 at the cells whose index on an axis of stride
/// `s` and `c` values is `at`: runs of `s` bits every `s·c` bits. The pattern repeats every
/// `s·c / gcd(s·c, 64)` words, so one period is built bit by bit and then copied; long runs are
/// cleared a word at a time (the 6-D grid: 12 planes of 20 M words).
fn slice_mask(len: usize, n: usize, s: usize, c: usize, at: usize) -> Vec<u64> {
    let period_bits = s * c;
    let period_words = period_bits / gcd(period_bits, 64);
    let mut m = vec![!0u64; n];
    let clear = |m: &mut [u64], upto: usize| {
        let mut start = at * s;
        while start < upto {
            let (a, b) = (start, (start + s).min(upto));
            clear_bits(m, a, b);
            start += period_bits;
        }
    };
    if period_words * 2 >= n {
        clear(&mut m, len);
    } else {
        // Build one period, then repeat it; the tail past `len` is cut below.
        clear(&mut m[..period_words], period_words * 64);
        let (head, rest) = m.split_at_mut(period_words);
        for chunk in rest.chunks_mut(period_words) {
            chunk.copy_from_slice(&head[..chunk.len()]);
        }
    }
    if !len.is_multiple_of(64) {
        m[n - 1] |= !((1u64 << (len % 64)) - 1); // bits past the grid stay 1, as they always were
    }
    m
}

/// Clear bits `a..b` of `m`, whole words at a time in the middle.
fn clear_bits(m: &mut [u64], a: usize, b: usize) {
    let (wa, wb) = (a / 64, b / 64);
    if wa == wb {
        if b > a {
            m[wa] &= !(((1u64 << (b - a)) - 1) << (a % 64));
        }
        return;
    }
    m[wa] &= (1u64 << (a % 64)) - 1;
    m[wa + 1..wb].fill(0);
    if !b.is_multiple_of(64) {
        m[wb] &= !((1u64 << (b % 64)) - 1);
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl FullPlanner {
    /// Prepare the search on `grid` with occupancy `occ` (1 = collision). Grids of at least
    /// 2²⁰ words whose trailing axes fill whole words (the 6-D file) get the slab layout.
    pub fn new(grid: &Grid, occ: &Bitmap) -> FullPlanner {
        let inner = if grid.len().div_ceil(64) >= SLAB_MIN_GRID_WORDS {
            slab_inner_axes(grid, SLAB_MIN_WORDS)
        } else {
            None
        };
        Self::with_layout(grid, occ, inner)
    }

    /// [`FullPlanner::new`] with the layout forced: `Some(m)` searches slabs of the last `m`
    /// axes, `None` the flat word array. Both give the same paths; tests compare them on small
    /// grids.
    ///
    /// # Panics
    /// When the last `m` axes do not fill a whole number of words or leave no outer axis.
    pub fn with_layout(grid: &Grid, occ: &Bitmap, inner: Option<usize>) -> FullPlanner {
        use rayon::prelude::*;
        assert_eq!(grid.len(), occ.len(), "grid and bitmap sizes differ");
        let n = occ.words().len();
        let mut free: Vec<u64> = occ.words().par_iter().map(|w| !w).collect();
        if !occ.len().is_multiple_of(64) {
            free[n - 1] &= (1u64 << (occ.len() % 64)) - 1;
        }
        let dims = grid.dims();
        let slabs = inner.map(|m| {
            assert!(m >= 1 && m < dims, "slab layout: {m} inner axes of {dims}");
            let ig = Grid::new(grid.axes[dims - m..].to_vec());
            let bits = ig.len();
            assert!(
                bits.is_multiple_of(64),
                "slab of {bits} bits is not whole words"
            );
            let words = bits / 64;
            let inner = (0..m)
                .filter(|&k| ig.axes[k].count >= 2)
                .map(|k| {
                    let (s, c) = (ig.stride(k), ig.axes[k].count);
                    InnerAxis {
                        s,
                        wrap: ig.axes[k].wrap.then(|| (c - 1) * s),
                        nh: slice_mask(bits, words, s, c, c - 1),
                        nl: slice_mask(bits, words, s, c, 0),
                    }
                })
                .collect();
            let outer = (0..dims - m)
                .filter(|&k| grid.axes[k].count >= 2)
                .map(|k| (grid.stride(k) / bits, grid.axes[k].count, grid.axes[k].wrap))
                .collect();
            Slabs {
                words,
                inner,
                outer,
            }
        });
        let (mut not_hi, mut not_lo) = (Vec::new(), Vec::new());
        if slabs.is_none() {
            let planes: Vec<(Vec<u64>, Vec<u64>)> = (0..dims)
                .into_par_iter()
                .map(|k| {
                    let (s, c) = (grid.stride(k), grid.axes[k].count);
                    (
                        slice_mask(grid.len(), n, s, c, c - 1),
                        slice_mask(grid.len(), n, s, c, 0),
                    )
                })
                .collect();
            for (hi, lo) in planes {
                not_hi.push(hi);
                not_lo.push(lo);
            }
        }
        FullPlanner {
            grid: grid.clone(),
            n,
            free,
            not_hi,
            not_lo,
            slabs,
        }
    }

    /// Bit planes of `grid`'s size that a query holds at its peak: free space, per side the
    /// visited, two distance-code and the frontier planes, and two dilation buffers; the flat
    /// layout adds two edge masks per axis.
    pub fn planes(grid: &Grid) -> usize {
        let slab = grid.len().div_ceil(64) >= SLAB_MIN_GRID_WORDS
            && slab_inner_axes(grid, SLAB_MIN_WORDS).is_some();
        if slab {
            11
        } else {
            11 + 2 * grid.dims()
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

    /// One Chebyshev dilation of `src` into `dst` (all axes in turn); `tmp`, `act` are scratch.
    fn dilate(&self, src: &Buf, dst: &mut Buf, tmp: &mut Buf, act: &mut [bool]) {
        dst.retire(&src.act);
        for (w0, w1) in runs(&src.act, self.n) {
            dst.w[w0..w1].copy_from_slice(&src.w[w0..w1]);
        }
        for k in 0..self.grid.dims() {
            let ax = &self.grid.axes[k];
            if ax.count < 2 {
                continue;
            }
            std::mem::swap(dst, tmp);
            let s = self.grid.stride(k);
            let wrap = ax.wrap.then(|| (ax.count - 1) * s);
            dilate_axis(tmp, dst, act, &self.not_hi[k], &self.not_lo[k], s, wrap);
        }
    }

    /// The minimum-move path from `start` to `target` (grid indices), or `None` when the
    /// target is unreachable or either end is in collision.
    ///
    /// # Returns
    /// The path (start and target included) and search statistics.
    pub fn plan(&self, start: &[usize], target: &[usize]) -> (Option<Path>, FullStats) {
        match self.plan_bounded(start, target, u64::MAX, &mut |_| {}) {
            Ok(r) => r,
            Err(_) => unreachable!("an unbounded search never gives up"),
        }
    }

    /// [`FullPlanner::plan`] that gives up once it has spent `max_work` word operations
    /// (`Err(work done)`), calling `on_layer(layers so far)` after every BFS layer, so the
    /// caller can show progress and bound the time of a query on a huge grid.
    #[allow(clippy::needless_range_loop)] // one index over six word arrays
    #[allow(clippy::type_complexity)]
    pub fn plan_bounded(
        &self,
        start: &[usize],
        target: &[usize],
        max_work: u64,
        on_layer: &mut dyn FnMut(usize),
    ) -> Result<(Option<Path>, FullStats), u64> {
        let mut work = 0u64;
        let passes = self.grid.dims() as u64 + 1;
        let mut stats = FullStats::default();
        let (si, ti) = (self.grid.index(start), self.grid.index(target));
        if !self.is_free(si) || !self.is_free(ti) {
            return Ok((None, stats));
        }
        if si == ti {
            return Ok((Some(Path::new(vec![start.to_vec()])), stats));
        }
        if let Some(sl) = &self.slabs {
            return self.plan_slabs(sl, si, ti, max_work, on_layer);
        }
        let n = self.n;
        let mut sides = [Side::new(n, BLOCK, si), Side::new(n, BLOCK, ti)];
        let (mut dil, mut tmp) = (Buf::new(n, BLOCK), Buf::new(n, BLOCK));
        let mut act = vec![false; n.div_ceil(BLOCK)];
        loop {
            // Expand the side with the smaller frontier (see the module docs for why the first
            // meeting cell gives a shortest path whichever side grows).
            let a = if sides[0].frontier_count <= sides[1].frontier_count {
                0
            } else {
                1
            };
            self.dilate(&sides[a].frontier, &mut dil, &mut tmp, &mut act);
            stats.layers += 1;
            let reach: usize = runs(&dil.act, self.n).map(|(w0, w1)| w1 - w0).sum();
            work = work.saturating_add(passes * reach as u64);
            on_layer(stats.layers);
            if work > max_work {
                return Err(work);
            }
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
            sa.frontier.retire(&dil.act);
            for (w0, w1) in runs(&dil.act, n) {
                use rayon::prelude::*;
                // In parallel over chunks of the run; the first meeting cell is the smallest.
                let (c, m) = sa.frontier.w[w0..w1]
                    .par_chunks_mut(PAR_WORDS)
                    .zip(sa.visited[w0..w1].par_chunks_mut(PAR_WORDS))
                    .zip(sa.c0[w0..w1].par_chunks_mut(PAR_WORDS))
                    .zip(sa.c1[w0..w1].par_chunks_mut(PAR_WORDS))
                    .enumerate()
                    .map(|(ci, (((fr, vi), c0), c1))| {
                        let base = w0 + ci * PAR_WORDS;
                        let (mut count, mut meet) = (0usize, None);
                        for j in 0..fr.len() {
                            let w = base + j;
                            let new = dil.w[w] & self.free[w] & !vi[j];
                            fr[j] = new;
                            if new == 0 {
                                continue;
                            }
                            count += new.count_ones() as usize;
                            vi[j] |= new;
                            match depth % 3 {
                                1 => c0[j] |= new,
                                2 => c1[j] |= new,
                                _ => {}
                            }
                            let m = new & sb.visited[w];
                            if meet.is_none() && m != 0 {
                                meet = Some(w * 64 + m.trailing_zeros() as usize);
                            }
                        }
                        (count, meet)
                    })
                    .reduce(
                        || (0, None),
                        |a, b| (a.0 + b.0, a.1.into_iter().chain(b.1).min()),
                    );
                count += c;
                if meet.is_none() {
                    meet = m;
                }
            }
            sa.depth = depth;
            sa.frontier_count = count;
            if let Some(m) = meet {
                return Ok((Some(self.join(&sides, m)), stats));
            }
            if count == 0 {
                return Ok((None, stats));
            }
        }
    }

    /// The path through meeting cell `m` of the two sides.
    fn join(&self, sides: &[Side; 2], m: usize) -> Path {
        let mut to_start = self.backtrack(&sides[0], m);
        let to_target = self.backtrack(&sides[1], m);
        to_start.reverse();
        to_start.extend(to_target.into_iter().skip(1));
        Path::new(to_start)
    }

    /// [`FullPlanner::plan_bounded`] on the slab layout (see [`Slabs`]): the same layers, so
    /// the same sides grow, the same smallest meeting cell and the same path as the flat one.
    #[allow(clippy::needless_range_loop)] // one index over seven word arrays
    fn plan_slabs(
        &self,
        sl: &Slabs,
        si: usize,
        ti: usize,
        max_work: u64,
        on_layer: &mut dyn FnMut(usize),
    ) -> Result<(Option<Path>, FullStats), u64> {
        use rayon::prelude::*;
        let (n, w) = (self.n, sl.words);
        // The work bound counts a reached word once per slab layer, not `dims + 1` times: the
        // passes over a cache-resident slab cost far less than the flat layout's passes over
        // the whole array (the 6-D grid: 29 layers of up to 19.7 M words in 1.9 s), and
        // `dims + 1` would stop a 6-D query after about 29 full layers (3 s).
        let passes = 1u64;
        let (mut stats, mut work) = (FullStats::default(), 0u64);
        let mut sides = [Side::new(n, w, si), Side::new(n, w, ti)];
        let (mut x, mut y) = (Buf::new(n, w), Buf::new(n, w));
        let zero = vec![0u64; w];
        // CONFMAP_TRACE=1: time per phase of the layers.
        let (mut t_inner, mut t_outer, mut t_update) = Default::default();
        let trace = |t: [std::time::Duration; 3], layers: usize, work: u64| {
            if crate::engine::trace() {
                eprintln!(
                    "plan: {layers} slab layers, {work} word operations: inner axes {:.3} s, \
                     outer {:.3} s, last outer + update {:.3} s",
                    t[0].as_secs_f64(),
                    t[1].as_secs_f64(),
                    t[2].as_secs_f64()
                );
            }
        };
        loop {
            let t_l = std::time::Instant::now();
            let a = if sides[0].frontier_count <= sides[1].frontier_count {
                0
            } else {
                1
            };
            // Inner axes, each active slab in cache-sized scratch.
            let fr = &sides[a].frontier;
            x.retire(&fr.act);
            x.w.par_chunks_mut(w)
                .enumerate()
                .filter(|(j, _)| fr.act[*j])
                .for_each_init(
                    || (vec![0u64; w], vec![0u64; w]),
                    |(p, q), (j, out)| {
                        let src = &fr.w[j * w..][..w];
                        let last = sl.inner.len().saturating_sub(1);
                        if sl.inner.is_empty() {
                            out.copy_from_slice(src);
                        }
                        for (k, ax) in sl.inner.iter().enumerate() {
                            // fr → p → q → p … → out
                            let (x, o): (&[u64], &mut [u64]) = match (k == 0, k == last) {
                                (true, true) => (src, &mut out[..]),
                                (true, false) => (src, &mut p[..]),
                                (false, true) => (&p[..], &mut out[..]),
                                (false, false) => (&p[..], &mut q[..]),
                            };
                            match ax.wrap {
                                Some(ws) => dilate_words::<true>(o, x, &ax.nh, &ax.nl, ax.s, ws),
                                None => dilate_words::<false>(o, x, &ax.nh, &ax.nl, ax.s, 0),
                            }
                            if k > 0 && k != last {
                                std::mem::swap(p, q);
                            }
                        }
                    },
                );
            t_inner += t_l.elapsed();
            // Outer axes but the first: whole slabs ORed into their neighbours.
            let t_o = std::time::Instant::now();
            for &ax in sl.outer.iter().skip(1) {
                let act = slab_reach(&x.act, ax);
                y.retire(&act);
                let xs = &x;
                y.w.par_chunks_mut(w)
                    .enumerate()
                    .filter(|(j, _)| act[*j])
                    .for_each(|(j, out)| {
                        let mut src = slab_sources(j, &xs.act, ax);
                        let first = src.next().expect("a reached slab has an active source");
                        out.copy_from_slice(&xs.w[first * w..][..w]);
                        for k in src {
                            for (o, v) in out.iter_mut().zip(&xs.w[k * w..][..w]) {
                                *o |= v;
                            }
                        }
                    });
                std::mem::swap(&mut x, &mut y);
            }
            t_outer += t_o.elapsed();
            let t_u = std::time::Instant::now();
            // The first outer axis fused with the update of the growing side.
            let fax = sl.outer.first().copied();
            let act = match fax {
                Some(ax) => slab_reach(&x.act, ax),
                None => x.act.clone(),
            };
            stats.layers += 1;
            let reach = act.iter().filter(|&&a| a).count() * w;
            work = work.saturating_add(passes * reach as u64);
            on_layer(stats.layers);
            if work > max_work {
                return Err(work);
            }
            let depth = sides[a].depth + 1;
            let (sa, sb) = {
                let (p, q) = sides.split_at_mut(1);
                if a == 0 {
                    (&mut p[0], &q[0])
                } else {
                    (&mut q[0], &p[0])
                }
            };
            sa.frontier.retire(&act);
            let (xs, free, other) = (&x, &self.free, &sb.visited);
            let per: Vec<(usize, usize, Option<usize>)> = sa
                .frontier
                .w
                .par_chunks_mut(w)
                .zip(sa.visited.par_chunks_mut(w))
                .zip(sa.c0.par_chunks_mut(w))
                .zip(sa.c1.par_chunks_mut(w))
                .enumerate()
                .filter(|(j, _)| act[*j])
                .map(|(j, (((fr, vi), c0), c1))| {
                    let mut src: Vec<&[u64]> = match fax {
                        Some(ax) => slab_sources(j, &xs.act, ax)
                            .map(|k| &xs.w[k * w..][..w])
                            .collect(),
                        None => vec![&xs.w[j * w..][..w]],
                    };
                    src.resize(3, &zero);
                    let (s0, s1, s2) = (&src[0][..w], &src[1][..w], &src[2][..w]);
                    let (fw, ow) = (&free[j * w..][..w], &other[j * w..][..w]);
                    let (fr, vi, c0, c1) = (&mut fr[..w], &mut vi[..w], &mut c0[..w], &mut c1[..w]);
                    let (mut count, mut meet) = (0usize, None);
                    for i in 0..w {
                        let new = (s0[i] | s1[i] | s2[i]) & fw[i] & !vi[i];
                        fr[i] = new;
                        if new == 0 {
                            continue;
                        }
                        count += new.count_ones() as usize;
                        vi[i] |= new;
                        match depth % 3 {
                            1 => c0[i] |= new,
                            2 => c1[i] |= new,
                            _ => {}
                        }
                        let m = new & ow[i];
                        if meet.is_none() && m != 0 {
                            meet = Some((j * w + i) * 64 + m.trailing_zeros() as usize);
                        }
                    }
                    (j, count, meet)
                })
                .collect();
            let (mut count, mut meet) = (0usize, None);
            for (j, c, m) in per {
                if c == 0 {
                    sa.frontier.act[j] = false; // all zero already
                }
                count += c;
                meet = meet.or(m); // slabs in order: the first is the smallest cell
            }
            sa.depth = depth;
            sa.frontier_count = count;
            t_update += t_u.elapsed();
            if meet.is_some() || count == 0 {
                trace([t_inner, t_outer, t_update], stats.layers, work);
            }
            if let Some(m) = meet {
                return Ok((Some(self.join(&sides, m)), stats));
            }
            if count == 0 {
                return Ok((None, stats));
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
            assert!(
                out.len() <= side.depth + 1,
                "BFS backtrack overran its depth (bug)"
            );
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_masks_match_bit_by_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            let counts: Vec<usize> = (0..rng.random_range(1..5))
                .map(|_| rng.random_range(1..20))
                .collect();
            let len: usize = counts.iter().product();
            let n = len.div_ceil(64);
            let k = rng.random_range(0..counts.len());
            let s: usize = counts[k + 1..].iter().product();
            let c = counts[k];
            let at = if rng.random_bool(0.5) { 0 } else { c - 1 };
            let m = slice_mask(len, n, s, c, at);
            for i in 0..n * 64 {
                let want = i >= len || (i / s) % c != at;
                assert_eq!(
                    (m[i / 64] >> (i % 64)) & 1 == 1,
                    want,
                    "{counts:?} k {k} bit {i}"
                );
            }
        }
    }
}
