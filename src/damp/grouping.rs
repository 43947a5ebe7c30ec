//! ObstacleGrouping, thesis Algorithm 4.5: the occupied cells of a 2-D C-space section are
//! grouped (cells within `s_d` grid steps of each other, Chebyshev, traverse wrapping) into at
//! most `n_o − 2` groups, growing `s_d` by `g_s` until they fit; each group becomes its
//! bounding rectangle, linked to the nearer elevation limit; the two limits are the last two
//! obstacles (returned separately here: End Damping adds them itself).
//!
//! Thesis as printed: line 17 declares success when `o ≥ n_o − 1` *and* `p` is empty, so a map
//! with fewer than `n_o − 2` groups would never succeed (s_d would grow forever). We follow the
//! text around it: success when every cell is grouped into at most `n_o − 2` groups.
//!
//! Public API for the exports (`confmap export --format rects`): [`obstacle_grouping`].

use super::obstacle::{wrap180, Hang, Rect};
use crate::cspace::Axis;
use crate::error::{Error, Result};

/// A grouped obstacle: its rectangle [deg] (traverse within [−180, 180]) and the limit it is
/// linked to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grouped {
    pub rect: Rect,
    pub hang: Hang,
}

/// Inputs of Algorithm 4.5 besides the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupingParams {
    /// n_o: obstacles in all, the two elevation limits included (≥ 3).
    pub n_o: usize,
    /// s_d: initial neighbour distance [grid steps] (≥ 1).
    pub s_d: usize,
    /// g_s: increase of s_d per retry [grid steps] (≥ 1).
    pub g_s: usize,
    /// `[LL, UL]`: elevation limits [deg]; cells outside are part of the limits. `None`: the
    /// elevation axis' range widened by half a step.
    pub limits: Option<[f64; 2]>,
}

impl GroupingParams {
    /// Thesis defaults: s_d = 1, g_s = 1.
    pub fn new(n_o: usize) -> Self {
        GroupingParams {
            n_o,
            s_d: 1,
            g_s: 1,
            limits: None,
        }
    }
}

/// Algorithm 4.5 on the 2-D map `occ` over `[traverse, elevation]` axes, row-major with the
/// elevation index fastest (`occ[i_t·count_e + i_e]`, true = obstacle). Returns the grouped
/// rectangles in degrees (a group across ±180° gives two adjoining rectangles), in the order
/// the groups are found; at most `n_o − 2` groups.
///
/// # Example
/// ```
/// use confmap::cspace::Axis;
/// use confmap::damp::grouping::{obstacle_grouping, GroupingParams};
/// let t = Axis { name: "t".into(), min: 0.0, step: 10.0, count: 36, wrap: true };
/// let e = Axis { name: "e".into(), min: 0.0, step: 10.0, count: 5, wrap: false };
/// let mut occ = vec![false; 36 * 5];
/// occ[3 * 5] = true; // t = 30°, e = 0°
/// let g = obstacle_grouping(&occ, [&t, &e], &GroupingParams::new(6)).unwrap();
/// assert_eq!(g.len(), 1);
/// assert_eq!(g[0].rect.t, [25.0, 35.0]);
/// assert_eq!(g[0].rect.e, [-5.0, 5.0]);
/// ```
pub fn obstacle_grouping(
    occ: &[bool],
    axes: [&Axis; 2],
    params: &GroupingParams,
) -> Result<Vec<Grouped>> {
    let [ta, ea] = axes;
    let (nt, ne) = (ta.count, ea.count);
    if occ.len() != nt * ne {
        return Err(Error::input(format!(
            "grouping: map has {} cells, axes give {}×{}",
            occ.len(),
            nt,
            ne
        )));
    }
    if params.n_o < 3 || params.s_d == 0 || params.g_s == 0 {
        return Err(Error::input(format!(
            "grouping: need n_o ≥ 3, s_d ≥ 1, g_s ≥ 1, got {params:?}"
        )));
    }
    if !ta.wrap {
        return Err(Error::input(format!(
            "grouping: traverse axis `{}` must be a full turn (wrap)",
            ta.name
        )));
    }
    let [ll, ul] = params
        .limits
        .unwrap_or([ea.min - ea.step / 2.0, ea.max() + ea.step / 2.0]);
    // Line 3: p = find(MAP2D == 1), within the elevation limits.
    let p: Vec<usize> = (0..occ.len())
        .filter(|&i| occ[i] && (ll..=ul).contains(&ea.value(i % ne)))
        .collect();
    let max_groups = params.n_o - 2;
    let mut s_d = params.s_d;
    let groups = loop {
        // lines 4–15 (with a cap: s_d beyond the map size joins everything)
        if let Some(g) = group_cells(&p, nt, ne, s_d, max_groups) {
            break g;
        }
        s_d += params.g_s; // line 18
    };
    // lines 19–21: rectangles linked to the nearer limit
    let mut out = Vec::new();
    for g in &groups {
        let (e_lo_i, e_hi_i) = g
            .iter()
            .fold((usize::MAX, 0), |(a, b), &c| (a.min(c % ne), b.max(c % ne)));
        let e_lo = (ea.value(e_lo_i) - ea.step / 2.0).max(ll);
        let e_hi = (ea.value(e_hi_i) + ea.step / 2.0).min(ul);
        let (hang, e) = if e_lo - ll <= ul - e_hi {
            (Hang::Lower, [ll, e_hi])
        } else {
            (Hang::Upper, [e_lo, ul])
        };
        for t in traverse_extent(g, nt, ne, ta) {
            out.push(Grouped {
                rect: Rect { t, e },
                hang,
            });
        }
    }
    Ok(out)
}

/// Lines 4–15 for one s_d: breadth-first groups of cells within `s_d` (Chebyshev, traverse
/// wrapping). `None` when more than `max_groups` groups are found (line 16).
fn group_cells(
    p: &[usize],
    nt: usize,
    ne: usize,
    s_d: usize,
    max_groups: usize,
) -> Option<Vec<Vec<usize>>> {
    let mut left = vec![false; nt * ne];
    for &c in p {
        left[c] = true;
    }
    let s = s_d as isize;
    let full_t = 2 * s_d + 1 >= nt;
    let mut groups = Vec::new();
    for &start in p {
        if !left[start] {
            continue;
        }
        if groups.len() == max_groups {
            return None; // line 16: one group too many
        }
        left[start] = false;
        let mut u = vec![start]; // line 5
        let mut head = 0;
        while head < u.len() {
            let f = u[head]; // lines 7–8
            head += 1;
            let (ft, fe) = ((f / ne) as isize, (f % ne) as isize);
            let dts: Vec<isize> = if full_t {
                (0..nt as isize).map(|x| x - ft).collect()
            } else {
                (-s..=s).collect()
            };
            for dt in dts {
                let zt = (ft + dt).rem_euclid(nt as isize) as usize;
                for de in -s..=s {
                    let ze = fe + de;
                    if ze < 0 || ze >= ne as isize {
                        continue;
                    }
                    let z = zt * ne + ze as usize; // line 9: findNeighbor
                    if left[z] {
                        left[z] = false; // lines 11–13
                        u.push(z);
                    }
                }
            }
        }
        groups.push(u); // line 15
    }
    Some(groups)
}

/// Traverse extent of a group as rectangles within [−180, 180]: the smallest arc covering its
/// cells (each cell ± half a step), split at ±180°.
fn traverse_extent(g: &[usize], nt: usize, ne: usize, ta: &Axis) -> Vec<[f64; 2]> {
    let mut used = vec![false; nt];
    for &c in g {
        used[c / ne] = true;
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
        return vec![[-180.0, 180.0]];
    }
    let first = (best_end + 1) % nt; // first used column after the gap
    let cols = nt - best_len;
    let lo = wrap180(ta.value(first) - h);
    let hi = lo + cols as f64 * ta.step;
    if hi <= 180.0 {
        vec![[lo, hi]]
    } else {
        vec![[lo, 180.0], [-180.0, hi - 360.0]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    fn axes() -> (Axis, Axis) {
        (
            Axis {
                name: "t".into(),
                min: 0.0,
                step: 2.0,
                count: 180,
                wrap: true,
            },
            Axis {
                name: "e".into(),
                min: -10.0,
                step: 2.0,
                count: 36,
                wrap: false,
            },
        )
    }
    fn map(cells: &[(usize, usize)]) -> Vec<bool> {
        let mut m = vec![false; 180 * 36];
        for &(t, e) in cells {
            m[t * 36 + e] = true;
        }
        m
    }

    #[test]
    fn groups_merge_until_they_fit() {
        let (t, e) = axes();
        // five separate blobs near the bottom
        let cells: Vec<(usize, usize)> = (0..5)
            .flat_map(|b| (0..3).map(move |k| (10 + 15 * b + k, 0)))
            .collect();
        let m = map(&cells);
        assert_eq!(
            obstacle_grouping(&m, [&t, &e], &GroupingParams::new(7))
                .unwrap()
                .len(),
            5
        );
        let g4 = obstacle_grouping(&m, [&t, &e], &GroupingParams::new(6)).unwrap();
        assert!(g4.len() <= 4, "{}", g4.len());
        let g1 = obstacle_grouping(&m, [&t, &e], &GroupingParams::new(3)).unwrap();
        assert_eq!(g1.len(), 1);
        // every occupied cell lies in some rectangle
        for &(ti, ei) in &cells {
            let p = [wrap180(t.value(ti)), e.value(ei)];
            assert!(g4
                .iter()
                .any(|g| crate::damp::collision_det::collision_det(p, &g.rect)));
        }
    }

    #[test]
    fn wrap_group_splits_at_180_and_links_to_limit() {
        let (t, e) = axes();
        // columns 89, 90, 91 → 178°, 180°, 182° (= −178°), elevation 50..56 → upper-hang
        let m = map(&[(89, 30), (90, 31), (91, 32)]);
        let g = obstacle_grouping(&m, [&t, &e], &GroupingParams::new(6)).unwrap();
        assert_eq!(g.len(), 2, "{g:?}");
        assert_eq!(g[0].rect.t, [177.0, 180.0]);
        assert_eq!(g[1].rect.t, [-180.0, -177.0]);
        assert_eq!(g[0].hang, Hang::Upper);
        assert_eq!(g[0].rect.e, [49.0, 61.0]);
    }
}
