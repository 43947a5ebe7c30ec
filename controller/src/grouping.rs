//! ObstacleGrouping, thesis Algorithm 4.5, without allocation: the occupied cells of a 2-D
//! C-space section are grouped (cells within `s_d` grid steps of each other, Chebyshev,
//! traverse wrapping) into at most `n_o − 2` groups, growing `s_d` by `g_s` until they fit;
//! each group becomes its bounding rectangle, linked to the nearer elevation limit; the two
//! limits are the last two obstacles (End Damping adds them itself).
//!
//! Thesis as printed: line 17 declares success when `o ≥ n_o − 1` *and* `p` is empty, so a map
//! with fewer than `n_o − 2` groups would never succeed (s_d would grow forever). We follow the
//! text around it: success when every cell is grouped into at most `n_o − 2` groups.
//!
//! The caller provides the scratch ([`Scratch`]: 6 bytes a cell, 1 a traverse column) and the
//! output slice; `confmap`'s `damp::grouping` wraps this with `Vec`s for `.cspace` files.

use crate::obstacle::{wrap180, Hang, Rect};

/// A grouped obstacle: its rectangle [deg] (traverse within [−180, 180]) and the limit it is
/// linked to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grouped {
    pub rect: Rect,
    pub hang: Hang,
}

/// A grid axis: values `min + i·step`, `i < count` [deg].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridAxis {
    pub min: f64,
    pub step: f64,
    pub count: usize,
}

impl GridAxis {
    #[inline]
    fn value(&self, i: usize) -> f64 {
        self.min + i as f64 * self.step
    }
}

/// Inputs of Algorithm 4.5 besides the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// n_o: obstacles in all, the two elevation limits included (≥ 3).
    pub n_o: usize,
    /// s_d: initial neighbour distance [grid steps] (≥ 1).
    pub s_d: usize,
    /// g_s: increase of s_d per retry [grid steps] (≥ 1).
    pub g_s: usize,
    /// `[LL, UL]`: elevation limits [deg]; cells outside are part of the limits.
    pub limits: [f64; 2],
}

/// Working memory: `left` and `queue` one entry per cell (`count_t·count_e`), `cols` one per
/// traverse column, `starts` one more than the groups allowed (`n_o − 1`).
pub struct Scratch<'a> {
    pub left: &'a mut [bool],
    pub queue: &'a mut [u32],
    pub cols: &'a mut [bool],
    pub starts: &'a mut [usize],
}

/// Why a grouping was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroupingError {
    /// `n_o < 3`, `s_d = 0`, `g_s = 0`, an empty axis, a step not positive and finite, or
    /// limits not finite.
    BadParams,
    /// More cells than a `u32` index.
    MapTooLarge,
    /// A scratch slice is shorter than [`Scratch`] asks.
    ScratchTooSmall,
    /// `out` is shorter than the rectangles found (at most `2·(n_o − 2)`: a group across ±180°
    /// gives two).
    OutTooSmall,
}

/// Algorithm 4.5 on the 2-D map `occ(i_t·count_e + i_e)` (true = obstacle) over the axes
/// `[traverse (a full turn), elevation]`. Writes the grouped rectangles in degrees to `out`, in
/// the order the groups are found, and returns how many (a group across ±180° gives two
/// adjoining rectangles); at most `n_o − 2` groups.
pub fn obstacle_grouping(
    occ: impl Fn(usize) -> bool,
    axes: [GridAxis; 2],
    params: &Params,
    scratch: Scratch<'_>,
    out: &mut [Grouped],
) -> Result<usize, GroupingError> {
    let [ta, ea] = axes;
    let (nt, ne) = (ta.count, ea.count);
    let axis_ok =
        |a: &GridAxis| a.count > 0 && a.step.is_finite() && a.step > 0.0 && a.min.is_finite();
    if params.n_o < 3
        || params.s_d == 0
        || params.g_s == 0
        || !axis_ok(&ta)
        || !axis_ok(&ea)
        || !params.limits.iter().all(|l| l.is_finite())
    {
        return Err(GroupingError::BadParams);
    }
    let cells = nt.checked_mul(ne).ok_or(GroupingError::MapTooLarge)?;
    if cells > u32::MAX as usize {
        return Err(GroupingError::MapTooLarge);
    }
    let max_groups = params.n_o - 2;
    let Scratch {
        left,
        queue,
        cols,
        starts,
    } = scratch;
    if left.len() < cells || queue.len() < cells || cols.len() < nt || starts.len() < max_groups + 1
    {
        return Err(GroupingError::ScratchTooSmall);
    }
    let [ll, ul] = params.limits;
    // Line 3: p = find(MAP2D == 1), within the elevation limits.
    let in_p = |i: usize| occ(i) && ll <= ea.value(i % ne) && ea.value(i % ne) <= ul;
    let mut s_d = params.s_d;
    let n_groups = loop {
        // lines 4–15 (s_d beyond the map size joins everything, so this ends)
        if let Some(n) = group_cells(&in_p, nt, ne, s_d, max_groups, left, queue, starts) {
            break n;
        }
        s_d = s_d.saturating_add(params.g_s); // line 18
    };
    // lines 19–21: rectangles linked to the nearer limit
    let mut n_out = 0;
    for g in 0..n_groups {
        let members = &queue[starts[g]..starts[g + 1]];
        let (e_lo_i, e_hi_i) = members.iter().fold((usize::MAX, 0), |(a, b), &c| {
            let e = c as usize % ne;
            (a.min(e), b.max(e))
        });
        let e_lo = (ea.value(e_lo_i) - ea.step / 2.0).max(ll);
        let e_hi = (ea.value(e_hi_i) + ea.step / 2.0).min(ul);
        let (hang, e) = if e_lo - ll <= ul - e_hi {
            (Hang::Lower, [ll, e_hi])
        } else {
            (Hang::Upper, [e_lo, ul])
        };
        let (rects, k) = traverse_extent(members, nt, ne, &ta, cols);
        for t in &rects[..k] {
            let slot = out.get_mut(n_out).ok_or(GroupingError::OutTooSmall)?;
            *slot = Grouped {
                rect: Rect { t: *t, e },
                hang,
            };
            n_out += 1;
        }
    }
    Ok(n_out)
}

/// Lines 4–15 for one s_d: breadth-first groups of cells within `s_d` (Chebyshev, traverse
/// wrapping), group `g` in `queue[starts[g]..starts[g + 1]]`. `None` when more than
/// `max_groups` groups are found (line 16).
#[allow(clippy::too_many_arguments)]
fn group_cells(
    in_p: &impl Fn(usize) -> bool,
    nt: usize,
    ne: usize,
    s_d: usize,
    max_groups: usize,
    left: &mut [bool],
    queue: &mut [u32],
    starts: &mut [usize],
) -> Option<usize> {
    let cells = nt * ne;
    for (i, l) in left[..cells].iter_mut().enumerate() {
        *l = in_p(i);
    }
    // neighbour offsets beyond the map are the same cells again: clamp (no overflow)
    let s = s_d.min(nt.max(ne)) as isize;
    let full_t = 2 * s_d.min(nt) + 1 >= nt;
    let (nt_i, ne_i) = (nt as isize, ne as isize);
    let mut tail = 0usize;
    let mut groups = 0usize;
    for start in 0..cells {
        if !left[start] {
            continue;
        }
        if groups == max_groups {
            return None; // line 16: one group too many
        }
        starts[groups] = tail;
        left[start] = false;
        queue[tail] = start as u32; // line 5
        tail += 1;
        let mut head = starts[groups];
        while head < tail {
            let f = queue[head] as usize; // lines 7–8
            head += 1;
            let (ft, fe) = ((f / ne) as isize, (f % ne) as isize);
            let (dt_lo, dt_hi) = if full_t {
                (-ft, nt_i - 1 - ft)
            } else {
                (-s, s)
            };
            for dt in dt_lo..=dt_hi {
                let zt = rem_euclid_isize(ft + dt, nt_i) as usize;
                for de in -s..=s {
                    let ze = fe + de;
                    if ze < 0 || ze >= ne_i {
                        continue;
                    }
                    let z = zt * ne + ze as usize; // line 9: findNeighbor
                    if left[z] {
                        left[z] = false; // lines 11–13
                        queue[tail] = z as u32;
                        tail += 1;
                    }
                }
            }
        }
        groups += 1; // line 15
    }
    starts[groups] = tail;
    Some(groups)
}

#[inline]
fn rem_euclid_isize(a: isize, n: isize) -> isize {
    let r = a % n;
    if r < 0 {
        r + n
    } else {
        r
    }
}

/// Traverse extent of a group as rectangles within [−180, 180]: the smallest arc covering its
/// cells (each cell ± half a step), split at ±180°. Returns the rectangles and how many (1, 2).
fn traverse_extent(
    g: &[u32],
    nt: usize,
    ne: usize,
    ta: &GridAxis,
    used: &mut [bool],
) -> ([[f64; 2]; 2], usize) {
    let used = &mut used[..nt];
    used.fill(false);
    for &c in g {
        used[c as usize / ne] = true;
    }
    // largest circular run of unused columns
    let (mut best_len, mut best_end) = (0usize, 0usize);
    let mut run = 0usize;
    for k in 0..2 * nt {
        if !used[k % nt] {
            run += 1;
            if run > best_len && run <= nt {
                best_len = run;
                best_end = k % nt;
            }
        } else {
            run = 0;
        }
    }
    let h = ta.step / 2.0;
    if best_len == 0 {
        return ([[-180.0, 180.0], [0.0; 2]], 1);
    }
    let first = (best_end + 1) % nt; // first used column after the gap
    let cols = nt - best_len;
    let lo = wrap180(ta.value(first) - h);
    let hi = lo + cols as f64 * ta.step;
    if hi <= 180.0 {
        ([[lo, hi], [0.0; 2]], 1)
    } else {
        ([[lo, 180.0], [-180.0, hi - 360.0]], 2)
    }
}
