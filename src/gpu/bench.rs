//! `gpu` vs `cpu` in the same run on the same scenes: configurations per second, with the
//! adapter's name, and per stage (issue 10) what went in and out, the work and the seconds.
//! Wired into `confmap bench --suite gpu`.

use std::path::Path;
use std::time::Instant;

use serde_json::{json, Value};

use crate::engine::{self, BuildOptions};
use crate::error::Result;
use crate::scene::Scene;

use super::context::{GpuContext, Require};

/// The scenes timed by default: the 5° double turret (warms the pipelines up first), then W1
/// (the default scene, 42 M configurations), both occupancy only.
pub const SCENES: &[&str] = &[
    "meshes/double_turret/scene_5deg.toml",
    "meshes/double_turret/scene.toml",
];

/// Time `gpu` and `cpu` on each scene (occupancy; `clearance` adds the min-distance pass).
/// `ctx`: an injected context, else any adapter (`Require::Any`).
pub fn run(ctx: Option<&GpuContext>, scenes: &[&str], clearance: bool) -> Result<Value> {
    let t_ctx = Instant::now();
    let own;
    let ctx = match ctx {
        Some(c) => c,
        None => {
            own = GpuContext::new(Require::Any)?;
            &own
        }
    };
    let setup_s = t_ctx.elapsed().as_secs_f64();
    let opts = BuildOptions {
        clearance,
        certified: false,
        progress: false,
    };
    let mut rows = Vec::new();
    for path in scenes {
        let scene = Scene::load(Path::new(path))?;
        let n = scene.axes().iter().map(|a| a.count).product::<usize>();
        let cpu = engine::build_cpu(&scene, &opts);
        // Seconds and stage seconds from one plain build; counts from a debug run (its
        // atomics slow the kernels, so its seconds are not the build's).
        let (gpu, plain) = super::build::build_gpu_stats(&scene, &opts, ctx, false)?;
        let differ = (0..n)
            .filter(|&i| cpu.occupancy.get(i) != gpu.occupancy.get(i))
            .count();
        let (_, dbg) = super::build::pair_tables_stats(&scene, &opts, ctx, true)?;
        rows.push(json!({
            "scene": path,
            "configs": n,
            "clearance": clearance,
            "cpu_seconds": cpu.seconds,
            "gpu_seconds": gpu.seconds,
            "cpu_configs_per_s": n as f64 / cpu.seconds,
            "gpu_configs_per_s": n as f64 / gpu.seconds,
            "gpu_over_cpu": cpu.seconds / gpu.seconds,
            "bits_differing": differ,
            "band_cpu": cpu.band,
            "band_gpu": gpu.band,
            "stages": stages_json(&plain, &dbg),
        }));
    }
    Ok(json!({
        "adapter": ctx.adapter_json(),
        "adapter_label": ctx.describe(),
        "cpu_threads": rayon::current_num_threads(),
        "gpu_setup_seconds": setup_s,
        "scenes": rows,
    }))
}

/// W1 with clearance (issue 20 item 3: ≤ 12 s on llvmpipe), `gpu` on `ctx` and `cpu`
/// alternating in this process, `runs` times each: seconds as the builds report them (device
/// and shaders are paid once per process, `setup_s` of the adapter), medians, their ratio, and
/// how many configurations' bits or f16 clearances differ (the last run's).
pub fn clearance_runs(ctx: &GpuContext, path: &str, runs: usize) -> Result<Value> {
    let scene = Scene::load(Path::new(path))?;
    let opts = BuildOptions {
        clearance: true,
        certified: false,
        progress: false,
    };
    let (mut gpu_s, mut cpu_s) = (Vec::new(), Vec::new());
    let (mut bits, mut clr, mut clr_ulp) = (0usize, 0usize, 0usize);
    for r in 0..runs.max(1) {
        let g = super::build::build_gpu(&scene, &opts, ctx)?;
        let c = engine::build_cpu(&scene, &opts);
        gpu_s.push(g.seconds);
        cpu_s.push(c.seconds);
        if r + 1 == runs.max(1) {
            let n = c.occupancy.len();
            bits = (0..n)
                .filter(|&i| c.occupancy.get(i) != g.occupancy.get(i))
                .count();
            if let (Some(x), Some(y)) = (&g.clearance, &c.clearance) {
                for (a, b) in x.iter().zip(y) {
                    if a != b {
                        clr += 1;
                        // One f16 step apart (rounding of f32 values a few ulp apart).
                        clr_ulp += ((a.to_bits() as i32 - b.to_bits() as i32).abs() == 1) as usize;
                    }
                }
            }
        }
    }
    let (g, c) = (
        crate::bench::median(gpu_s.clone()),
        crate::bench::median(cpu_s.clone()),
    );
    Ok(json!({
        "scene": path,
        "runs": runs.max(1),
        "gpu_s": gpu_s,
        "cpu_s": cpu_s,
        "gpu_median_s": g,
        "cpu_median_s": c,
        "gpu_over_cpu": c / g,
        "bits_differing": bits,
        "clearances_differing": clr,
        "clearances_one_f16_step_apart": clr_ulp,
    }))
}

/// Per stage: configurations in, blocks, survivors out, work, seconds, rounds and saves
/// (`plain`), and from the debug run (`dbg`) the traversal steps and the active-lane fraction;
/// and the longest dispatch (issue 20 item 2).
pub fn stages_json(plain: &super::pair_query::Stats, dbg: &super::pair_query::Stats) -> Value {
    json!({
        // The block stage (issue 19 item 3, on the CPU): blocks settled by bounds.
        "blocks": {
            "configs_in": plain.configs,
            "blocks_tested": plain.blocks.blocks_tested,
            "blocks_free": plain.blocks.free_blocks,
            "configs_free_by_blocks": plain.blocks.free_configs,
            "configs_by_bounds_one_by_one": plain.blocks.exact_configs,
            "survivors_out": plain.survivors,
            "seconds": plain.blocks_s,
        },
        "traversal": {
            "survivors_in": plain.survivors,
            "node_pair_steps": dbg.steps,
            "max_steps": dbg.max_steps,
            "stack_high_water": dbg.stack_high_water,
            "active_lane_fraction": dbg.active_lanes(),
            "seconds": plain.query_s,
            // Issue 20: rounds of bounded dispatches, traversals saved and resumed.
            "rounds": plain.rounds,
            "saves": plain.saved,
        },
        "longest_dispatch_seconds": plain.longest_dispatch_s,
    })
}

/// The adapters `bench --suite gpu` runs on: the one `WGPU_BACKEND` names when it is set,
/// else each of Vulkan and GL that has an adapter (the two software adapters here), so
/// both appear beside `cpu` in one run.
pub fn contexts() -> Vec<Result<GpuContext>> {
    if std::env::var_os("WGPU_BACKEND").is_some() {
        return vec![GpuContext::new(Require::Any)];
    }
    [wgpu::Backends::VULKAN, wgpu::Backends::GL]
        .into_iter()
        .map(|b| GpuContext::with_backends(b, Require::Any))
        .collect()
}
