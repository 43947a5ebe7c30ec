//! CPU twin of `shaders/pair_query.wgsl`: the same inputs (`ScenePack`, `PairPlan`,
//! `PairParams`, Pod poses) and the same per-invocation steps (cull by world root spheres,
//! then world capsules, then `T = pb_inv[ib] · pa[ia]` and the exact traversal). The
//! traversals are `engine::query`'s, which are the kernel's twins line for line; their witness
//! hint never changes a result, the kernel has none.

use crate::engine::capsule;
use crate::engine::cpu::code_of_distance;
use crate::engine::query::{self, Contact};
use crate::engine::sphere_tree::SphereTree;
use crate::engine::{CODE_BAND, CODE_COLLIDE, CODE_DEEP};
use crate::math::Vec3A;

use super::pack::PairPlan;
use super::pair_query::{Mode, TileOut};
use super::structs::{PairParams, CODES_PER_WORD};

/// Run one tile on the CPU. `trees` are the bodies' trees the pack was made from.
pub fn run_tile(trees: &[SphereTree], plan: &PairPlan, p: &PairParams, mode: Mode) -> TileOut {
    let (ta, tb) = (&trees[plan.a], &trees[plan.b]);
    let len = p.len as usize;
    let mut codes = vec![0u32; len.div_ceil(CODES_PER_WORD)];
    let mut clearance = (mode == Mode::MinDistance).then(|| vec![0f32; len]);
    let pose = |i: u32| plan.poses[i as usize].to_iso();
    for lin in 0..len {
        let k = p.start as usize + lin;
        let (ia, ib) = ((k / p.nb as usize) as u32, (k % p.nb as usize) as u32);
        // culled()
        let (pa, pb) = (pose(p.pose_a + ia), pose(p.pose_b + ib));
        let (ra, rb) = (ta.root(), tb.root());
        let wa = pa.transform_point3a(Vec3A::from_array(ra.center));
        let wb = pb.transform_point3a(Vec3A::from_array(rb.center));
        let culled = capsule::sphere_lower_bound(wa, ra.radius, wb, rb.radius) > p.reach
            || capsule::lower_bound(
                p.cap_a.transformed(&pa),
                p.cap_a.radius,
                p.cap_b.transformed(&pb),
                p.cap_b.radius,
            ) > p.reach;
        let pbi = pose(p.pose_b_inv + ib);
        let t = pbi * pa;
        let slack = query::pose_slack(pa.translation, pbi.translation);
        let mut hint = [0u32; 2];
        let code = match mode {
            Mode::Threshold => {
                if culled {
                    0
                } else {
                    match query::threshold(ta, tb, &t, slack, p.thr, &mut hint) {
                        Contact::Free => 0,
                        Contact::Near(d) => (if d <= p.thr { CODE_COLLIDE } else { 0 }) | CODE_BAND,
                        Contact::Hit => CODE_COLLIDE | CODE_DEEP,
                    }
                }
            }
            Mode::MinDistance => {
                let c = clearance.as_mut().expect("min-distance mode");
                if culled {
                    c[lin] = p.cap;
                    0
                } else {
                    let d = query::min_distance(ta, tb, &t, slack, p.query_cap, &mut hint);
                    c[lin] = d.min(p.cap);
                    code_of_distance(d, p.thr)
                }
            }
        };
        // put_code()
        codes[lin / CODES_PER_WORD] |= (code as u32) << ((lin % CODES_PER_WORD) * 4);
    }
    TileOut {
        codes,
        clearance,
        survivors: super::twin_cull::survivors(plan, p).0,
        stats: Default::default(),
    }
}
