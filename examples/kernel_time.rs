//! Time one pair table's kernel with a source variant (issue 10 experiments).
//!     cargo run --release --example kernel_time -- gl SCENE VARIANT
use confmap::build::{self, cpu, BuildOptions};
use confmap::gpu::pack::{PairPlan, ScenePack};
use confmap::gpu::pair_query::{self, Buffers, Mode, PairKernel};
use confmap::gpu::{GpuContext, Require};
use confmap::scene::Scene;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let backend = if args[1] == "gl" {
        wgpu::Backends::GL
    } else {
        wgpu::Backends::VULKAN
    };
    let scene = Scene::load(std::path::Path::new(&args[2])).unwrap();
    let var = args.get(3).cloned().unwrap_or_default();
    let mut ctx = GpuContext::with_backends(backend, Require::Any).unwrap();
    let mut src = confmap::gpu::context::shader_source("pair_query").unwrap();
    let trav = "let r = threshold(relative(c.x, c.y), slack_of(c.x, c.y), P.thr);";
    assert!(src.contains(trav));
    match var.as_str() {
        "" => {}
        "trivial" => src = src.replace(trav, "var r: Trav; r.code = select(0u, 1u, relative(c.x, c.y).x.x > 2.0 && nodes[P.node_a].radius < 0.0 && points[P.point_a].x > 1e30);"),
        f => src = std::fs::read_to_string(f).unwrap(),
    }
    ctx.recompile(&src).unwrap();
    let opts = BuildOptions {
        clearance: false,
        certified: false,
        progress: false,
    };
    let prep = cpu::Prepared::with_leaf(&scene, confmap::gpu::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    let mode = Mode::Threshold;
    let max = pair_query::max_tile(&ctx, mode);
    let bufs = Buffers::new(&ctx, &pack, max, mode).unwrap();
    for job in build::jobs_for(&scene, &opts) {
        let plan = PairPlan::new(&scene, &prep, &pack, &job, None);
        if plan.len() < 10_000_000 {
            continue;
        }
        let k = PairKernel::new(&ctx, &bufs, &plan, mode).unwrap();
        for rep in 0..3 {
            let t = Instant::now();
            let mut ones = 0u64;
            let mut st = pair_query::Stats::default();
            for (start, len) in pair_query::tiles(plan.len(), max) {
                let g = k.run_tile(start, len).unwrap();
                st.merge(&g.stats);
                ones += g.codes.iter().map(|w| w.count_ones() as u64).sum::<u64>();
            }
            println!("{} variant '{var}' rep {rep}: {:.3} s, code bits {ones}; cull {:.3} s, query {:.3} s, survivors {}", ctx.describe(), t.elapsed().as_secs_f64(), st.cull_s, st.query_s, st.survivors);
        }
    }
}
