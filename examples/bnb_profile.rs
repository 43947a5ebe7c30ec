//! Min-distance branch and bound steps per survivor (issue 10 experiment): no witness, and
//! a witness leaf pair from the configuration `ia - ia % S` of the same column.
use confmap::build::{self, capsule, cpu::Prepared, query, sphere_tree::SphereTree, BuildOptions};
use confmap::gpu::pack::{PairPlan, ScenePack};
use confmap::math::{Iso, Vec3A};
use confmap::scene::Scene;

fn leaf_min(ta: &SphereTree, tb: &SphereTree, t: &Iso, ia: u32, ib: u32) -> f32 {
    let (na, nb) = (&ta.nodes[ia as usize], &tb.nodes[ib as usize]);
    let mut m = f32::INFINITY;
    for p in &ta.points[na.right_or_first as usize..][..na.count as usize] {
        let p = t.transform_point3a(Vec3A::from(*p));
        for q in &tb.points[nb.right_or_first as usize..][..nb.count as usize] {
            m = m.min((p - Vec3A::from(*q)).length_squared());
        }
    }
    m
}

/// Kernel-order B&B; returns (distance, steps, best leaf pair).
fn bnb(
    ta: &SphereTree,
    tb: &SphereTree,
    t: &Iso,
    slack: f32,
    cap: f32,
    w: Option<(u32, u32)>,
) -> (f32, u64, (u32, u32)) {
    let mut best2 = cap * cap;
    let mut arg = (0, 0);
    if let Some(w) = w {
        let m = leaf_min(ta, tb, t, w.0, w.1);
        if m < best2 {
            best2 = m;
            arg = w;
        }
    }
    let mut best = best2.sqrt();
    let mut stack = vec![(0u32, 0u32)];
    let mut steps = 0;
    while let Some((ia, ib)) = stack.pop() {
        steps += 1;
        let (na, nb) = (&ta.nodes[ia as usize], &tb.nodes[ib as usize]);
        if query::lower_bound(t, na, nb, slack) >= best {
            continue;
        }
        if na.is_leaf() && nb.is_leaf() {
            let m = leaf_min(ta, tb, t, ia, ib);
            if m < best2 {
                best2 = m;
                best = m.sqrt();
                arg = (ia, ib);
            }
            continue;
        }
        let sa = !na.is_leaf() && (nb.is_leaf() || na.radius >= nb.radius);
        let (c0, c1) = if sa {
            ((ia + 1, ib), (na.right_or_first, ib))
        } else {
            ((ia, ib + 1), (ia, nb.right_or_first))
        };
        let d0 = query::lower_bound(t, &ta.nodes[c0.0 as usize], &tb.nodes[c0.1 as usize], slack);
        let d1 = query::lower_bound(t, &ta.nodes[c1.0 as usize], &tb.nodes[c1.1 as usize], slack);
        if d0 <= d1 {
            stack.push(c1);
            stack.push(c0);
        } else {
            stack.push(c0);
            stack.push(c1);
        }
    }
    (best, steps, arg)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = Scene::load(std::path::Path::new(&args[1])).unwrap();
    let s: u32 = args.get(2).and_then(|x| x.parse().ok()).unwrap_or(4);
    let every: u32 = args.get(3).and_then(|x| x.parse().ok()).unwrap_or(16);
    let cap = Some(scene.clearance_cap as f32);
    let prep = Prepared::with_leaf(&scene, confmap::gpu::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    for job in build::jobs_for(&scene, &BuildOptions::default()) {
        let plan = PairPlan::new(&scene, &prep, &pack, &job, cap);
        if plan.len() < 10_000_000 {
            continue;
        }
        let p = plan.params;
        let (ta, tb) = (&prep.trees[plan.a], &prep.trees[plan.b]);
        let pose = |i: u32| plan.poses[i as usize].to_iso();
        let surv = |ia: u32, ib: u32| {
            let (pa, pb) = (pose(p.pose_a + ia), pose(p.pose_b + ib));
            let (ra, rb) = (ta.root(), tb.root());
            let wa = pa.transform_point3a(Vec3A::from_array(ra.center));
            let wb = pb.transform_point3a(Vec3A::from_array(rb.center));
            !(capsule::sphere_lower_bound(wa, ra.radius, wb, rb.radius) > p.reach
                || capsule::lower_bound(
                    p.cap_a.transformed(&pa),
                    p.cap_a.radius,
                    p.cap_b.transformed(&pb),
                    p.cap_b.radius,
                ) > p.reach)
        };
        let rel = |ia: u32, ib: u32| {
            let pa = pose(p.pose_a + ia);
            let pbi = pose(p.pose_b_inv + ib);
            (pbi * pa, query::pose_slack(pa.translation, pbi.translation))
        };
        let (mut n, mut plain, mut seeded, mut diff) = (0u64, 0u64, 0u64, 0u64);
        for ia in (0..p.na).filter(|ia| (ia / s) % every == 0) {
            for ib in 0..p.nb {
                if !surv(ia, ib) {
                    continue;
                }
                let (t, sl) = rel(ia, ib);
                let (d0, s0, _) = bnb(ta, tb, &t, sl, p.query_cap, None);
                let seed = ia - ia % s;
                let w = if seed != ia && surv(seed, ib) {
                    let (ts, ss) = rel(seed, ib);
                    Some(bnb(ta, tb, &ts, ss, p.query_cap, None).2)
                } else {
                    None
                };
                let (d1, s1, _) = bnb(ta, tb, &t, sl, p.query_cap, w);
                n += 1;
                plain += s0;
                seeded += s1;
                diff += (d0 != d1) as u64;
            }
        }
        println!("{}-{}: {n} sampled survivors, steps/survivor: plain {:.0}, seeded (S={s}) {:.0}, distances differing {diff}",
            scene.bodies[plan.a].name, scene.bodies[plan.b].name, plain as f64 / n as f64, seeded as f64 / n as f64);
    }
}
