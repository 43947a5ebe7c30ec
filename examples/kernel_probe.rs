//! Driver experiments for the pair_query kernels (issue 9): run every pair table of an
//! adversarial scene through a kernel variant on one adapter and count configurations whose
//! code or clearance differs from the kernel's CPU twin.
//!
//!     cargo run --release --example kernel_probe -- vulkan coaxial 900 [VARIANT]
//!
//! VARIANT names a source rewrite (see `variant`); without one the shipped kernel runs.
#[path = "../tests/common/adversarial.rs"]
mod adversarial;

use confmap::engine::{self, cpu, BuildOptions};
use confmap::gpu::pack::{PairPlan, ScenePack};
use confmap::gpu::pair_query::{self, Buffers, Mode, PairKernel};
use confmap::gpu::{twin_pair_query, GpuContext, Require};
use confmap::scene::Scene;

fn variant(src: &str, v: &str) -> String {
    match v {
        "" => src.to_string(),
        // Leaf points of A moved inside the inner loop: no private `leaf_a` array.
        "no-leaf-cache" => src
            .replace("let d = leaf_a[jp] - q;", "let d = pose_point(t, points[P.point_a + na.right_or_first + jp].xyz) - q;"),
        // Branches instead of selects for the pushes.
        "branch-push" => src.replace(
            "stack[sp] = select(vec2<u32>(ia, nb.right_or_first), vec2<u32>(na.right_or_first, ib), sa);\n                stack[sp + 1u] = select(vec2<u32>(ia, ib + 1u), vec2<u32>(ia + 1u, ib), sa);",
            "if sa { stack[sp] = vec2<u32>(na.right_or_first, ib); stack[sp + 1u] = vec2<u32>(ia + 1u, ib); } else { stack[sp] = vec2<u32>(ia, nb.right_or_first); stack[sp + 1u] = vec2<u32>(ia, ib + 1u); }"),
        // Old guarded leaf loads.
        "guarded-leaf" => src.replace(
            "(*leaf)[k] = pose_point(t, points[P.point_a + na.right_or_first + min(k, last)].xyz);",
            "if k < na.count { (*leaf)[k] = pose_point(t, points[P.point_a + na.right_or_first + k].xyz); }"),
        // Prune with <= instead of <.
        "prune-le" => src.replace("if lower_bound(t, na, nb, slack) < best {", "if lower_bound(t, na, nb, slack) <= best {"),
        // No pruning at all in min_distance (exhaustive).
        "no-prune" => src.replace("if lower_bound(t, na, nb, slack) < best {", "if true {"),
        // best tracked squared only: no sqrt inside the loop.
        "no-sqrt" => src
            .replace("best = sqrt(best2);\n            } else if", "} else if")
            .replace("if lower_bound(t, na, nb, slack) < best {", "let lbv = lower_bound(t, na, nb, slack);\n        if lbv < 0.0 || lbv * lbv < best2 {")
            .replace("r.dist = best;", "r.dist = sqrt(best2);"),
        other => panic!("unknown variant {other}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let backend = match args.get(1).map(String::as_str) {
        Some("gl") => wgpu::Backends::GL,
        _ => wgpu::Backends::VULKAN,
    };
    let kind = args.get(2).cloned().unwrap_or_else(|| "coaxial".into());
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(900);
    let var = args.get(4).cloned().unwrap_or_default();
    let dir = tempfile::tempdir().unwrap();
    let scene = if kind.ends_with(".toml") {
        Scene::load(std::path::Path::new(&kind)).unwrap()
    } else {
        Scene::load(&adversarial::scene(dir.path(), &kind, seed)).unwrap()
    };
    let mode = if std::env::var("PROBE_THRESHOLD").is_ok() {
        Mode::Threshold
    } else {
        Mode::MinDistance
    };
    let mut ctx = GpuContext::with_backends(backend, Require::Any).unwrap();
    let src = confmap::gpu::context::shader_source("pair_query").unwrap();
    ctx.recompile(&variant(&src, &var)).unwrap();
    let opts = BuildOptions {
        clearance: mode == Mode::MinDistance,
        certified: false,
        progress: false,
    };
    let cap = (mode == Mode::MinDistance).then_some(scene.clearance_cap as f32);
    let prep = cpu::Prepared::with_leaf(&scene, confmap::gpu::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    let max = pair_query::max_tile(&ctx, mode);
    let bufs = Buffers::new(&ctx, &pack, max, mode).unwrap();
    let (mut bad, mut total) = (0, 0);
    for job in engine::jobs_for(&scene, &opts) {
        let plan = PairPlan::new(&scene, &prep, &pack, &job, cap);
        let mut k = PairKernel::new(&ctx, &bufs, &plan, mode).unwrap();
        k.debug = true;
        let mut worst = 0f32;
        let mut nbad = 0;
        let mut stats = pair_query::Stats::default();
        // Every configuration of the table, not only the block stage's survivors.
        let all: Vec<u32> = (0..plan.len() as u32).collect();
        for batch in k.batches(&all) {
            let g = k.run_survivors(batch, None, &mut |_| {}).unwrap();
            stats.merge(&g.stats);
            let t =
                twin_pair_query::run_survivors(&prep.trees, &plan, &plan.params, batch, None, mode);
            let as_f32 = |o: &pair_query::TileOut| {
                o.clearance
                    .clone()
                    .unwrap_or_else(|| o.codes.iter().map(|&c| c as f32).collect())
            };
            let (gc, tc) = (as_f32(&g), as_f32(&t));
            for i in 0..batch.len() {
                let e = (gc[i] - tc[i]).abs();
                let band = g.codes[i] & 6 == 2 || t.codes[i] & 6 == 2;
                if e > 1e-3 + 1e-5 * tc[i].abs() && !band {
                    nbad += 1;
                    if nbad <= 2 {
                        eprintln!(
                            "  pair {}-{} config {}: gpu {} twin {}",
                            scene.bodies[job.a].name,
                            scene.bodies[job.b].name,
                            batch[i],
                            gc[i],
                            tc[i]
                        );
                    }
                }
                worst = worst.max(e);
            }
        }
        eprintln!(
            "pair {}-{}: {} configs, {nbad} differ (worst {worst:.4} mm); stack high-water {}, max steps {}",
            scene.bodies[job.a].name, scene.bodies[job.b].name, plan.len(), stats.stack_high_water, stats.max_steps
        );
        bad += nbad;
        total += plan.len();
    }
    println!(
        "{} {kind} variant '{var}': {bad} of {total} pair-table clearances differ from the twin",
        ctx.describe()
    );
}
