//! `confmap bench [--json]`: speed figures with ratios against baselines run in the same process.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};

/// Run the benchmarks.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which suite: `build` (W1 on the cpu backend against the reference), `planner` (rct and
    /// full on random pairs of the 5° file, beside thesis Table 3.3), `damp` (End Damping), `gpu`
    /// (gpu vs cpu on any adapter, software ones included), or `all`.
    #[arg(long, default_value = "build")]
    pub suite: String,
    /// Shortcut for `--suite planner`.
    #[arg(long)]
    pub planner: bool,
    /// Scene for the build suite (default: the bundled double turret at 2°, W1).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Timed runs per figure (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = crate::cli::numbers::count(1, 1000))]
    pub runs: usize,
    /// Random configurations timed on the reference backend.
    #[arg(long, default_value_t = 200, value_parser = crate::cli::numbers::count(1, 10_000_000))]
    pub reference_samples: usize,
    /// `.cspace` file for the planner suite (default: out/double-turret-5deg.cspace, built
    /// from the bundled 5° scene when missing).
    #[arg(long)]
    pub cspace: Option<PathBuf>,
    /// Build suite: the growth table's grid steps [deg], the build scene regridded at each
    /// (issue 19); `4,2,1,0.5` adds the 0.5° grid (W6 for the double turret: minutes).
    #[arg(long, default_value = "4,2,1", value_delimiter = ',', value_parser = crate::cli::numbers::step_deg)]
    pub growth: Vec<f64>,
    /// Build suite: time the per-configuration baseline only on grids of at most this many
    /// configurations (the 0.5° double turret takes about 95 s that way).
    #[arg(long, default_value_t = 1 << 31, value_parser = crate::cli::numbers::big(1, 1 << 40))]
    pub per_config_max: u64,
    /// Random start/target pairs for the planner suite.
    #[arg(long, default_value_t = 1000, value_parser = crate::cli::numbers::count(1, 10_000_000))]
    pub queries: usize,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<u8> {
    let suite = if a.planner {
        "planner"
    } else {
        a.suite.as_str()
    };
    if a.runs == 0 || a.reference_samples == 0 {
        return Err(Error::input(
            "--runs and --reference-samples must be at least 1",
        ));
    }
    let mut out = serde_json::Map::new();
    let want = |s: &str| suite == s || suite == "all";
    if !SUITES.contains(&suite) {
        return Err(Error::input(format!(
            "--suite: unknown suite `{suite}` ({})",
            SUITES.join(", ")
        )));
    }
    // A flag that the chosen suites never read is a mistake, not something to ignore.
    for (given, flag, needs) in [
        (a.scene.is_some(), "--scene", "build"),
        (a.cspace.is_some(), "--cspace", "planner"),
    ] {
        if given && !want(needs) {
            return Err(Error::input(format!(
                "{flag} is for the {needs} suite, not `{suite}`"
            )));
        }
    }
    if want("build") {
        let scene = a
            .scene
            .clone()
            .unwrap_or_else(|| PathBuf::from(crate::cli::build::DEFAULT_SCENE));
        eprintln!(
            "bench: W1 = {} on the cpu backend, {} runs; reference on {} random configurations",
            crate::term::shown(&scene),
            a.runs,
            a.reference_samples
        );
        let bundled = crate::cli::scenes::resolve(&scene)?;
        let w1 = crate::bench::w1(&bundled.path, a.runs, a.reference_samples)?;
        print_w1(&w1, a.json);
        out.insert("w1".into(), w1);
        if let Some(bad) = a
            .growth
            .iter()
            .find(|s| !(s.is_finite() && **s > 0.0 && 360.0 % **s == 0.0))
        {
            return Err(Error::input(format!(
                "--growth: step {bad} deg must be positive and divide 360"
            )));
        }
        let sc = crate::scene::Scene::load(&bundled.path)?;
        eprintln!(
            "bench: blocks against the per-configuration path on {} ({} runs)",
            crate::term::shown(&scene),
            a.runs
        );
        let b = crate::bench::blocks_vs_per_config(&sc, a.runs)?;
        print_blocks(&b, a.json);
        out.insert("blocks".into(), b);
        let g = crate::bench::growth(&sc, &a.growth, a.runs.min(3), a.per_config_max)?;
        print_growth(&g, a.json);
        out.insert("growth".into(), g);
    }
    if want("planner") {
        let file = match &a.cspace {
            Some(f) => f.clone(),
            None => planner_file()?,
        };
        eprintln!(
            "bench: planner on {} with {} random free pairs",
            crate::term::shown(&file),
            a.queries
        );
        let v = crate::plan::bench::run(&file, a.queries, 1)?;
        print_planner(&v, a.json);
        out.insert("planner".into(), v);
    }
    let json = a.json;
    if want("damp") {
        eprintln!("bench: End Damping step and the 1000 s noisy scenario at 1 kHz");
        let v = crate::damp::bench::run();
        let f = |p: &str| v.pointer(p).and_then(|x| x.as_f64()).unwrap_or(f64::NAN);
        crate::cli::reportln!(json,
            "  End Damping step (n_o {}, n_c {}): {:.0} ns (thesis as written {:.0} ns; target ≤ 1000 ns)",
            v["step"]["n_o"], v["step"]["n_c"], f("/step/ns_per_step"), f("/step/ns_per_step_thesis_only")
        );
        crate::cli::reportln!(json,
            "  1000 s noisy scenario at 1 kHz: {:.3} s (as written {:.3} s; target ≤ 1 s), collided = {}",
            f("/noisy_1000s/seconds"), f("/noisy_1000s/seconds_thesis_only"), v["noisy_1000s"]["collided"]
        );
        out.insert("damp".into(), v);
    }
    if want("gpu") {
        out.insert("gpu".into(), gpu_suite(a.json, a.runs)?);
    }
    if a.json {
        crate::cli::emit_json(&Value::Object(out));
    }
    Ok(0)
}

/// `gpu` vs `cpu` on the 5° scene and W1 in the same run, on each software or `WGPU_BACKEND`
/// adapter, with per-stage figures (issue 10), and W1 as whole processes (issue 20 item 3).
#[cfg(feature = "gpu")]
fn gpu_suite(json: bool, n_runs: usize) -> Result<Value> {
    eprintln!(
        "bench: gpu vs cpu on {:?} (occupancy; the last with clearance too)",
        crate::gpu::bench::SCENES
    );
    // Bundled scenes work from any folder (unpacked while the suite runs).
    let bundled = crate::gpu::bench::SCENES
        .iter()
        .map(|s| crate::cli::scenes::resolve(std::path::Path::new(s)))
        .collect::<Result<Vec<_>>>()?;
    let paths: Vec<String> = bundled
        .iter()
        .map(|r| crate::term::shown(&r.path).to_string())
        .collect();
    let scenes: Vec<&str> = paths.iter().map(String::as_str).collect();
    let mut runs = Vec::new();
    let mut last_err = None;
    for ctx in crate::gpu::bench::contexts() {
        let ctx = match ctx {
            Ok(c) => c,
            Err(e) => {
                eprintln!("  (skipped an adapter: {e})");
                last_err = Some(e);
                continue;
            }
        };
        let mut v = crate::gpu::bench::run(Some(&ctx), &scenes, false)?;
        crate::cli::reportln!(json, "  adapter: {}", ctx.describe());
        // W1 as a user runs it: whole processes, device creation and shaders included.
        let w = whole_processes(&paths[paths.len() - 1], &ctx, n_runs)?;
        crate::cli::reportln!(json,
            "  {} as whole processes ({n_runs} runs each, alternating, medians): gpu {:.3} s, cpu {:.3} s, gpu/cpu {:.3}",
            paths[paths.len() - 1], w["gpu_median_s"].as_f64().unwrap_or(f64::NAN), w["cpu_median_s"].as_f64().unwrap_or(f64::NAN), w["gpu_over_cpu"].as_f64().unwrap_or(f64::NAN)
        );
        v["whole_process"] = w;
        // W1 with clearance, in this process (device and shaders paid once above).
        let c = crate::gpu::bench::clearance_runs(&ctx, &paths[paths.len() - 1], n_runs)?;
        crate::cli::reportln!(json,
            "  {} with clearance ({n_runs} runs each, alternating, medians): gpu {:.3} s, cpu {:.3} s, gpu/cpu {:.3}; bits differing {}, clearances differing {} ({} of them one f16 step apart)",
            paths[paths.len() - 1], c["gpu_median_s"].as_f64().unwrap_or(f64::NAN), c["cpu_median_s"].as_f64().unwrap_or(f64::NAN), c["gpu_over_cpu"].as_f64().unwrap_or(f64::NAN), c["bits_differing"], c["clearances_differing"], c["clearances_one_f16_step_apart"]
        );
        v["clearance"] = c;
        for r in v["scenes"].as_array().into_iter().flatten() {
            let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
            crate::cli::reportln!(json,
                "  {}: {} configurations, gpu {:.3} s ({:.3e}/s), cpu {:.3} s ({:.3e}/s), gpu/cpu {:.3}, bits differing {}",
                r["scene"], r["configs"], f("gpu_seconds"), f("gpu_configs_per_s"), f("cpu_seconds"), f("cpu_configs_per_s"), f("gpu_over_cpu"), r["bits_differing"]
            );
            let (c, t) = (&r["stages"]["blocks"], &r["stages"]["traversal"]);
            crate::cli::reportln!(json,
                "    block stage (cpu): {} configurations in, {} blocks tested, {} free ({} configurations), {} by bounds one by one, {} survivors out, {:.3} s",
                c["configs_in"], c["blocks_tested"], c["blocks_free"], c["configs_free_by_blocks"], c["configs_by_bounds_one_by_one"], c["survivors_out"], c["seconds"].as_f64().unwrap_or(f64::NAN)
            );
            crate::cli::reportln!(json,
                "    stage traversal: {} survivors in, {} node-pair steps, active lanes {}, {:.3} s",
                t["survivors_in"], t["node_pair_steps"],
                t["active_lane_fraction"].as_f64().map_or("-".into(), |x| format!("{:.1} %", 100.0 * x)),
                t["seconds"].as_f64().unwrap_or(f64::NAN)
            );
        }
        runs.push(v);
    }
    if runs.is_empty() {
        return Err(last_err.unwrap_or_else(|| Error::runtime("bench --suite gpu: no adapter")));
    }
    Ok(Value::Array(runs))
}

/// `confmap build SCENE --backend gpu|cpu` as child processes of this binary, `runs` times each,
/// alternating, on `ctx`'s backend (`WGPU_BACKEND`): wall clock seconds, medians, and their
/// ratio `cpu / gpu` (issue 20 item 3: ≥ 0.3 for W1 occupancy on llvmpipe).
#[cfg(feature = "gpu")]
fn whole_processes(scene: &str, ctx: &crate::gpu::GpuContext, runs: usize) -> Result<Value> {
    let exe = std::env::current_exe()
        .map_err(|e| Error::runtime(format!("bench: the running binary: {e}")))?;
    let dir = tempfile::tempdir()
        .map_err(|e| Error::runtime(format!("bench: a temporary folder: {e}")))?;
    let backend = format!("{:?}", ctx.info.backend).to_lowercase();
    let (mut gpu, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..runs.max(1) {
        for (be, out) in [("gpu", &mut gpu), ("cpu", &mut cpu)] {
            let file = dir.path().join(format!("{be}.cspace"));
            let _ = std::fs::remove_file(&file);
            let t = std::time::Instant::now();
            let o = std::process::Command::new(&exe)
                .args(["build", scene, "--backend", be, "-o"])
                .arg(&file)
                .env("WGPU_BACKEND", &backend)
                .env_remove("CONFMAP_TRACE")
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .output()
                .map_err(|e| Error::runtime(format!("bench: {}: {e}", crate::term::shown(&exe))))?;
            if !o.status.success() {
                return Err(Error::runtime(format!(
                    "bench: `confmap build {scene} --backend {be}` failed: {}",
                    String::from_utf8_lossy(&o.stderr).trim()
                )));
            }
            out.push(t.elapsed().as_secs_f64());
        }
    }
    let (g, c) = (
        crate::bench::median(gpu.clone()),
        crate::bench::median(cpu.clone()),
    );
    Ok(serde_json::json!({
        "scene": scene,
        "backend": backend,
        "runs": runs,
        "gpu_s": gpu,
        "cpu_s": cpu,
        "gpu_median_s": g,
        "cpu_median_s": c,
        "gpu_over_cpu": c / g,
    }))
}

#[cfg(not(feature = "gpu"))]
fn gpu_suite(_json: bool, _runs: usize) -> Result<Value> {
    Err(Error::runtime(
        "bench --suite gpu: this binary was built without the `gpu` feature",
    ))
}

/// The suites `--suite` accepts.
pub const SUITES: &[&str] = &["build", "planner", "damp", "gpu", "all"];

/// The 5° double-turret file, built when missing.
fn planner_file() -> Result<PathBuf> {
    let out = Path::new(crate::output::DEFAULT_DIR).join("double-turret-5deg.cspace");
    if !out.exists() {
        crate::output::output_dir(Path::new(crate::output::DEFAULT_DIR))?;
        let bundled = crate::cli::scenes::resolve(std::path::Path::new(
            "meshes/double_turret/scene_5deg.toml",
        ))?;
        let scene = crate::scene::Scene::load(&bundled.path)?;
        let opts = crate::engine::BuildOptions {
            clearance: true,
            ..Default::default()
        };
        let res = crate::engine::build_cpu(&scene, &opts);
        crate::cli::build::write_file(
            &scene,
            &res,
            &opts,
            &crate::engine::certify::displacement_per_step(&scene),
            &out,
        )?;
        eprintln!("bench: built {}", crate::term::shown(&out));
    }
    Ok(out)
}

fn print_planner(v: &Value, json: bool) {
    crate::cli::reportln!(
        json,
        "  {:<12} {:>12} {:>10} {:>16} {:>14}",
        "method",
        "mean/query",
        "max",
        "moves",
        "thesis T. 3.3"
    );
    for r in v["results"].as_array().into_iter().flatten() {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let thesis = r["thesis_mean_seconds"]
            .as_f64()
            .map_or("—".to_string(), |t| format!("{:.1} ms", t * 1e3));
        crate::cli::reportln!(
            json,
            "  {:<12} {:>9.3} ms {:>7.2} ms {:>8.1} ± {:<5.1} {:>14}",
            r["method"].as_str().unwrap_or(""),
            f("mean_seconds") * 1e3,
            f("max_seconds") * 1e3,
            f("mean_steps"),
            f("std_steps"),
            thesis
        );
    }
}

fn print_w1(v: &Value, json: bool) {
    let f = |p: &str| v.pointer(p).and_then(|x| x.as_f64()).unwrap_or(f64::NAN);
    crate::cli::reportln!(
        json,
        "W1 {} ({} configurations, {} points, {} pairs, {} threads):",
        v["scene"],
        v["configs"],
        v["points"],
        v["pairs"],
        v["threads"]
    );
    crate::cli::reportln!(
        json,
        "  cpu occupancy : median {:.3} s, {:.3e} configs/s, peak RSS {:.0} MiB",
        f("/cpu_occupancy/median_s"),
        f("/cpu_occupancy/configs_per_s"),
        f("/cpu_occupancy/peak_rss_mib")
    );
    crate::cli::reportln!(
        json,
        "  cpu clearance : median {:.3} s, {:.3e} configs/s, peak RSS {:.0} MiB",
        f("/cpu_clearance/median_s"),
        f("/cpu_clearance/configs_per_s"),
        f("/cpu_clearance/peak_rss_mib")
    );
    crate::cli::reportln!(
        json,
        "  reference     : {:.3} ms per configuration ({} sampled) → {:.1} h extrapolated",
        f("/reference/per_config_s") * 1e3,
        v["reference"]["configs_sampled"],
        f("/reference/extrapolated_s") / 3600.0
    );
    crate::cli::reportln!(
        json,
        "  cpu vs reference: {:.3e} × faster per configuration (thesis: 179 h → {:.2e} ×)",
        f("/speedup_cpu_vs_reference"),
        f("/speedup_vs_thesis")
    );
}

fn print_blocks(v: &Value, json: bool) {
    for mode in ["occupancy", "clearance"] {
        let f = |p: &str| {
            v[mode]
                .pointer(p)
                .and_then(|x| x.as_f64())
                .unwrap_or(f64::NAN)
        };
        crate::cli::reportln!(
            json,
            "  {mode:<10}: blocks median {:.3} s, per configuration {:.3} s: {:.1}× ({} of {} pair-table configurations queried one by one, {} settled by earlier pairs; same bits: {})",
            f("/blocks/median_s"),
            f("/per_config/median_s"),
            f("/speedup"),
            v[mode]["blocks"]["blocks"]["exact_configs"],
            v[mode]["blocks"]["blocks"]
                .as_object()
                .map_or(0, |b| ["free_configs", "hit_configs", "exact_configs", "known_configs"]
                    .iter()
                    .map(|k| b[*k].as_u64().unwrap_or(0))
                    .sum::<u64>()),
            v[mode]["blocks"]["blocks"]["known_configs"],
            v[mode]["same_bits"]
        );
    }
}

fn print_growth(v: &Value, json: bool) {
    crate::cli::reportln!(
        json,
        "  {:>6} {:>15} {:>13} {:>13} {:>13} {:>13} {:>10} {:>10} {:>8}",
        "step",
        "configs",
        "settled free",
        "colliding",
        "one by one",
        "other pairs",
        "blocks s",
        "per-conf s",
        "ratio"
    );
    for r in v.as_array().into_iter().flatten() {
        let b = &r["blocks"]["blocks"];
        let per = r["per_config"]["median_s"].as_f64();
        crate::cli::reportln!(
            json,
            "  {:>5}° {:>15} {:>13} {:>13} {:>13} {:>13} {:>10.3} {:>10} {:>8}",
            r["step_deg"],
            r["configs"],
            b["free_configs"],
            b["hit_configs"],
            b["exact_configs"],
            b["known_configs"],
            r["blocks"]["median_s"].as_f64().unwrap_or(f64::NAN),
            per.map_or("—".into(), |p| format!("{p:.3}")),
            r["speedup"]
                .as_f64()
                .map_or("—".into(), |x| format!("{x:.1}×")),
        );
    }
}
