//! Workload shape of each pair table (issue 10): how many configurations the root-sphere and
//! capsule culls remove, how many traversals remain, their node-pair steps and leaf pairs, and
//! how often a witness from the previous configuration settles a hit.
//!
//!     cargo run --release --example stage_profile -- meshes/double_turret/scene.toml [clearance]
use confmap::engine::{self, capsule, cpu::Prepared, query, BuildOptions};
use confmap::gpu::pack::{PairPlan, ScenePack};
use confmap::math::Vec3A;
use confmap::scene::Scene;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = Scene::load(std::path::Path::new(&args[1])).unwrap();
    let clearance = args.get(2).is_some();
    let cap = clearance.then_some(scene.clearance_cap as f32);
    let prep = Prepared::with_leaf(&scene, confmap::gpu::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    let opts = BuildOptions::default();
    for job in engine::jobs_for(&scene, &opts) {
        let plan = PairPlan::new(&scene, &prep, &pack, &job, cap);
        if plan.len() < 100_000 {
            continue;
        }
        let p = plan.params;
        let (ta, tb) = (&prep.trees[plan.a], &prep.trees[plan.b]);
        let pose = |i: u32| plan.poses[i as usize].to_iso();
        let (mut sph, mut caps, mut surv, mut hits, mut steps, mut leaves, mut maxs) =
            (0u64, 0u64, 0u64, 0u64, 0u64, 0u64, 0u64);
        let mut hist = [0u64; 12];
        let mut hint_hits = 0u64;
        let mut hit_steps = 0u64;
        for ia in 0..p.na {
            let mut hint = [0u32; 2];
            for ib in 0..p.nb {
                let pa = pose(p.pose_a + ia);
                let pb = pose(p.pose_b_inv + ib).inverse();
                let (ra, rb) = (ta.root(), tb.root());
                let wa = pa.transform_point3a(Vec3A::from_array(ra.center));
                let wb = pb.transform_point3a(Vec3A::from_array(rb.center));
                if capsule::sphere_lower_bound(wa, ra.radius, wb, rb.radius) > p.reach {
                    sph += 1;
                    continue;
                }
                if capsule::lower_bound(
                    p.cap_a.transformed(&pa),
                    p.cap_a.radius,
                    p.cap_b.transformed(&pb),
                    p.cap_b.radius,
                ) > p.reach
                {
                    caps += 1;
                    continue;
                }
                surv += 1;
                let pbi = pose(p.pose_b_inv + ib);
                let t = pbi * pa;
                let slack = query::pose_slack(pa.translation, pbi.translation);
                let hi = if clearance {
                    p.query_cap
                } else {
                    p.thr + query::BAND_MM
                };
                // witness check
                let q = t.transform_point3a(Vec3A::from(ta.points[hint[0] as usize]));
                let lo = p.thr - query::BAND_MM;
                if !clearance
                    && (q - Vec3A::from(tb.points[hint[1] as usize])).length_squared() < lo * lo
                {
                    hint_hits += 1;
                }
                // counting traversal, kernel order (no hint)
                let mut stack = vec![(0u32, 0u32)];
                let (mut s, mut l, mut hit) = (0u64, 0u64, false);
                while let Some((ia2, ib2)) = stack.pop() {
                    s += 1;
                    let (na, nb) = (&ta.nodes[ia2 as usize], &tb.nodes[ib2 as usize]);
                    if query::lower_bound(&t, na, nb, slack) > hi {
                        continue;
                    }
                    if na.is_leaf() && nb.is_leaf() {
                        l += 1;
                        let f = na.right_or_first as usize;
                        let g = nb.right_or_first as usize;
                        for x in &ta.points[f..f + na.count as usize] {
                            let x = t.transform_point3a(Vec3A::from(*x));
                            for (k, y) in tb.points[g..g + nb.count as usize].iter().enumerate() {
                                if !clearance && (x - Vec3A::from(*y)).length() < lo {
                                    hit = true;
                                    hint = [0, (g + k) as u32];
                                }
                            }
                        }
                        if hit {
                            break;
                        }
                        continue;
                    }
                    let sa = !na.is_leaf() && (nb.is_leaf() || na.radius >= nb.radius);
                    if sa {
                        stack.push((na.right_or_first, ib2));
                        stack.push((ia2 + 1, ib2));
                    } else {
                        stack.push((ia2, nb.right_or_first));
                        stack.push((ia2, ib2 + 1));
                    }
                }
                hits += hit as u64;
                if hit {
                    hit_steps += s;
                }
                steps += s;
                leaves += l;
                maxs = maxs.max(s);
                hist[(64 - s.leading_zeros() as usize).min(11)] += 1;
            }
        }
        println!(
            "{}-{}: {} configs, sphere-culled {}, capsule-culled {}, survivors {} ({:.1}%), deep hits {}, witness settles {}, steps {} ({:.1}/survivor, max {}), leaf pairs {} ({:.1}/survivor)",
            scene.bodies[plan.a].name, scene.bodies[plan.b].name, plan.len(), sph, caps, surv,
            100.0 * surv as f64 / plan.len() as f64, hits, hint_hits, steps,
            steps as f64 / surv.max(1) as f64, maxs, leaves, leaves as f64 / surv.max(1) as f64
        );
        println!(
            "  steps log2 histogram: {:?}; steps of deep hits {} ({:.1}/hit)",
            hist,
            hit_steps,
            hit_steps as f64 / hits.max(1) as f64
        );
    }
}
