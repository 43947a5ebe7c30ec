//! Time the pair tables of at least 10 M configurations of a scene, three times, through the
//! block stage and the traversal kernel, optionally with stage `pair_query` compiled from a WGSL file (the whole stage,
//! `common.wgsl` included), to compare kernel variants on one adapter (issue 10):
//!
//!     cargo run --release --example kernel_time -- gl|vulkan SCENE [VARIANT.wgsl]
//!
//! The first version's figure in docs/gpu.md ("an invocation that does nothing costs about
//! 80 ns") came from this example at commit 7051ff6, with the per-configuration kernel's cull
//! test replaced by a condition that is never true.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's
use confmap::engine::{self, cpu, BuildOptions};
use confmap::gpu::pack::{PairPlan, ScenePack};
use confmap::gpu::pair_query::{self, Buffers, Mode, PairKernel};
use confmap::gpu::{GpuContext, Require};
use confmap::scene::Scene;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: kernel_time gl|vulkan SCENE [VARIANT.wgsl]");
        std::process::exit(2);
    }
    let backend = if args[1] == "gl" {
        wgpu::Backends::GL
    } else {
        wgpu::Backends::VULKAN
    };
    let scene = Scene::load(std::path::Path::new(&args[2])).unwrap();
    let var = args.get(3).cloned().unwrap_or_default();
    let mut ctx = GpuContext::with_backends(backend, Require::Any).unwrap();
    if !var.is_empty() {
        ctx.recompile(&std::fs::read_to_string(&var).unwrap())
            .unwrap();
    }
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
    for job in engine::jobs_for(&scene, &opts) {
        let plan = PairPlan::new(&scene, &prep, &pack, &job, None);
        if plan.len() < 10_000_000 {
            continue;
        }
        let k = PairKernel::new(&ctx, &bufs, &plan, mode).unwrap();
        for rep in 0..3 {
            let t = Instant::now();
            let hidden = indicatif::ProgressBar::hidden();
            let (surv, _) = plan.survivors(&scene, &prep, &job, None, &hidden);
            let t_blocks = t.elapsed().as_secs_f64();
            let mut ones = 0u64;
            let mut st = pair_query::Stats::default();
            for batch in k.batches(&surv) {
                let g = k.run_survivors(batch, None, &mut |_| {}).unwrap();
                st.merge(&g.stats);
                ones += g
                    .codes
                    .iter()
                    .filter(|&&c| c & engine::CODE_COLLIDE != 0)
                    .count() as u64;
            }
            println!(
                "{} variant '{var}' rep {rep}: {:.3} s, colliding survivors {ones}; blocks {t_blocks:.3} s, traversal {:.3} s, survivors {}",
                ctx.describe(),
                t.elapsed().as_secs_f64(),
                st.query_s,
                st.survivors
            );
        }
    }
}
