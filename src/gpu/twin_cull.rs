//! CPU twin of stage `cull` (`shaders/cull.wgsl`): the same inputs (`PairPlan::cull`,
//! `PairParams`) and the same steps per (row, B-block): the block bound, the sub-block
//! bounds, then the per-pose bounds. Returns the survivors (tile-local configurations, ascending) and the blocks culled
//! whole; the kernel's list holds the same set in any order.

use crate::engine::capsule;
use crate::math::Vec3A;

use super::pack::PairPlan;
use super::structs::{PairParams, CULL_BLOCK, CULL_SUB};

/// `far` of `cull.wgsl`: entry `a` of A against entry `b` of B.
fn far(c: &[[f32; 4]], p: &PairParams, a: usize, b: usize) -> bool {
    let v = |i: usize| Vec3A::new(c[i][0], c[i][1], c[i][2]);
    capsule::sphere_lower_bound(v(a), c[a][3], v(b), c[b][3]) > p.reach
        || capsule::lower_bound(
            (v(a + 1), v(a + 2)),
            p.cap_a.radius,
            (v(b + 1), v(b + 2)),
            p.cap_b.radius + c[b + 1][3],
        ) > p.reach
}

/// Survivors of the tile `p.start .. p.start + p.len`, and the number of B-blocks culled whole.
pub fn survivors(plan: &PairPlan, p: &PairParams) -> (Vec<u32>, usize) {
    let (na, nb) = (p.na as usize, p.nb as usize);
    let (start, end) = (p.start as usize, (p.start + p.len) as usize);
    let mut out = Vec::new();
    let mut culled = 0;
    if start >= end || nb == 0 {
        return (out, culled);
    }
    for row in start / nb..=(end - 1) / nb {
        for j in 0..nb.div_ceil(CULL_BLOCK) {
            let first = row * nb;
            let lo = start.max(first + j * CULL_BLOCK);
            let hi = end.min(first + ((j + 1) * CULL_BLOCK).min(nb));
            if lo >= hi {
                continue;
            }
            let blk = 3 * (na + nb) + 3 * (1 + CULL_BLOCK / CULL_SUB) * j;
            if far(&plan.cull, p, 3 * row, blk) {
                culled += 1;
                continue;
            }
            for sub in 0..CULL_BLOCK / CULL_SUB {
                let s0 = lo.max(first + j * CULL_BLOCK + sub * CULL_SUB);
                let s1 = hi.min(first + j * CULL_BLOCK + (sub + 1) * CULL_SUB);
                if s0 >= s1 || far(&plan.cull, p, 3 * row, blk + 3 * (1 + sub)) {
                    continue;
                }
                for k in s0..s1 {
                    if !far(&plan.cull, p, 3 * row, 3 * (na + k - first)) {
                        out.push((k - start) as u32);
                    }
                }
            }
        }
    }
    (out, culled)
}
