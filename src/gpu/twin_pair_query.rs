//! CPU twin of `shaders/pair_query.wgsl`: the same inputs (`ScenePack`, `PairPlan`,
//! `PairParams`, Pod poses) and the same steps per survivor (`T = pb_inv[ib] · pa[ia]` and the
//! exact traversal). The traversals are `engine::query`'s, which are the kernel's twins: the
//! kernel prunes child pairs when it pushes them where `query::threshold` prunes them when it
//! pops them, and their witness hint never changes a result (the kernel has none); both bound
//! node pairs by B's node boxes (`query::node_bound`), the kernel by the boxes rounded up to
//! f16 (`pack::half_words`), and both prune only node pairs proven beyond: the same results.

use crate::engine::cpu::code_of_distance;
use crate::engine::query::{self, Contact};
use crate::engine::sphere_tree::SphereTree;
use crate::engine::{CODE_BAND, CODE_COLLIDE, CODE_DEEP};

use super::pack::PairPlan;
use super::pair_query::{Mode, TileOut};
use super::structs::PairParams;

/// Run one batch of survivors (kernel indices `ia·nb + ib`) on the CPU. `trees` are the
/// bodies' trees the pack was made from; `levels` (min-distance mode), each survivor's level
/// as the kernel takes it ([`super::pair_query::PairKernel::run_survivors`]).
pub fn run_survivors(
    trees: &[SphereTree],
    plan: &PairPlan,
    p: &PairParams,
    list: &[u32],
    levels: Option<&[f32]>,
    mode: Mode,
) -> TileOut {
    let (ta, tb) = (&trees[plan.a], &trees[plan.b]);
    let mut codes = Vec::with_capacity(list.len());
    let mut clearance = (mode == Mode::MinDistance).then(|| Vec::with_capacity(list.len()));
    let pose = |i: u32| plan.poses[i as usize].to_iso();
    for (i, &k) in list.iter().enumerate() {
        let (ia, ib) = (k / p.nb, k % p.nb);
        // The kernel's window arithmetic (a plan's own params: its whole list).
        let pa = pose(p.pose_a + ia - p.ia0);
        let pbi = pose(p.pose_b_inv + ib - p.ib0);
        let t = pbi * pa;
        let slack = query::pose_slack(pa.translation, pbi.translation);
        let mut hint = [0u32; 2];
        let code = match mode {
            Mode::Threshold => match query::threshold(ta, tb, &t, slack, p.thr, &mut hint) {
                Contact::Free => 0,
                Contact::Near(d) => (if d <= p.thr { CODE_COLLIDE } else { 0 }) | CODE_BAND,
                Contact::Hit => CODE_COLLIDE | CODE_DEEP,
            },
            Mode::MinDistance => {
                let level = super::pair_query::level_of(p, levels.map(|l| l[i]));
                let d = query::min_distance(ta, tb, &t, slack, level, &mut hint);
                if let Some(c) = clearance.as_mut() {
                    c.push(d.min(p.cap));
                }
                code_of_distance(d, p.thr)
            }
        };
        codes.push(code);
    }
    TileOut {
        survivors: list.to_vec(),
        codes,
        clearance,
        stats: Default::default(),
    }
}
