//! `gpu` vs `cpu` in the same run on the same scenes: configurations per second, with the
//! adapter's name. Wired into `confmap bench` by the lead.

use std::path::Path;
use std::time::Instant;

use serde_json::{json, Value};

use crate::build::{self, BuildOptions};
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
        let cpu = build::build_cpu(&scene, &opts);
        let gpu = super::build_gpu(&scene, &opts, ctx)?;
        let differ = (0..n)
            .filter(|&i| cpu.occupancy.get(i) != gpu.occupancy.get(i))
            .count();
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
        }));
    }
    Ok(json!({
        "adapter": ctx.adapter_json(),
        "cpu_threads": rayon::current_num_threads(),
        "gpu_setup_seconds": setup_s,
        "scenes": rows,
    }))
}
