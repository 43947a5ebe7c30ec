//! ObstacleGrouping, thesis Algorithm 4.5, on `.cspace` axes: the checks and messages of
//! `confmap`, the `Vec`s for the scratch, and the algorithm itself from the `no_std` core
//! (`confmap_controller::grouping`, which the controller runs on its own section).
//!
//! Public API for the exports (`confmap export --format rects`): [`obstacle_grouping`].

pub use confmap_controller::grouping::Grouped;
use confmap_controller::grouping::{
    self as core_grouping, GridAxis, GroupingError, Params, Scratch,
};

use crate::cspace::Axis;
use crate::error::{Error, Result};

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
    let limits = params
        .limits
        .unwrap_or([ea.min - ea.step / 2.0, ea.max() + ea.step / 2.0]);
    let max_groups = params.n_o - 2;
    let cells = occ.len();
    let mut left = vec![false; cells];
    let mut queue = vec![0u32; cells];
    let mut cols = vec![false; nt];
    let mut starts = vec![0usize; max_groups + 1];
    let mut out = vec![
        Grouped {
            rect: confmap_controller::Rect {
                t: [0.0; 2],
                e: [0.0; 2]
            },
            hang: confmap_controller::Hang::Lower,
        };
        2 * max_groups
    ];
    let grid = |a: &Axis| GridAxis {
        min: a.min,
        step: a.step,
        count: a.count,
    };
    let n = core_grouping::obstacle_grouping(
        |i| occ[i],
        [grid(ta), grid(ea)],
        &Params {
            n_o: params.n_o,
            s_d: params.s_d,
            g_s: params.g_s,
            limits,
        },
        Scratch {
            left: &mut left,
            queue: &mut queue,
            cols: &mut cols,
            starts: &mut starts,
        },
        &mut out,
    )
    .map_err(|e| {
        Error::input(match e {
            GroupingError::MapTooLarge => {
                format!("grouping: a section of {nt}×{ne} cells is more than 2³² cells")
            }
            other => format!("grouping: axes `{}`, `{}`: {other:?}", ta.name, ea.name),
        })
    })?;
    out.truncate(n);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damp::obstacle::{wrap180, Hang};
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
