//! `confmap build [SCENE] [-o FILE] [--backend …] [--clearance] [--certified] [--json]`.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::cspace::{Bitmap, CSpaceFile};
use crate::engine::{self, Backend, BuildOptions, BuildOutput, MemoryFor};
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Default scene (contract §3).
pub const DEFAULT_SCENE: &str = "meshes/double_turret/scene.toml";

/// Build a C-space.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene TOML (default: meshes/double_turret/scene.toml, bundled in the binary: `confmap
    /// scenes`).
    pub scene: Option<PathBuf>,
    /// Output file (default `out/<name>.cspace`). With `[[cspace]]` groups: a folder, or a file
    /// name whose stem gets `-<group>` appended.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Where the work runs: `auto`, a hardware GPU when there is one, else the CPU (it says
    /// which); `gpu`, any GPU adapter, software ones included; `cpu`, the fast CPU backend;
    /// `reference`, the thesis algorithm as written (f64, slow: the oracle).
    #[arg(long, default_value = "auto", value_parser = ["auto", "gpu", "cpu", "reference"])]
    pub backend: String,
    /// Also store clearance (distance minima, f16).
    #[arg(long)]
    pub clearance: bool,
    /// Set a bit when the pair could come within δ anywhere in the grid cell.
    #[arg(long)]
    pub certified: bool,
    /// After the build, recompute N random configurations with the f64 reference and fail
    /// (exit 1, nothing written) on any disagreement outside the ±1e-3 mm band. `auto` on a
    /// hardware GPU checks 256 by default; 0 turns that off.
    #[arg(long, value_name = "N", value_parser = crate::cli::numbers::count(0, 100_000_000))]
    pub cross_check: Option<usize>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Build only shard I of N: first-axis indices [⌊I·n₀/N⌋, ⌊(I+1)·n₀/N⌋) (contract §9);
    /// `confmap merge` joins the shards.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Evaluate the grid K first-axis values at a time, folding each slab into the bits as it
    /// is done: `auto` (slabs above 2^32 configurations), `off`, or K. Default: `CONFMAP_SLAB`,
    /// else auto.
    #[arg(long, value_name = "K|auto|off")]
    pub slab: Option<String>,
}

impl Default for Args {
    fn default() -> Self {
        Args {
            scene: None,
            output: None,
            backend: "auto".into(),
            clearance: false,
            certified: false,
            cross_check: None,
            json: false,
            shard: None,
            slab: None,
        }
    }
}

pub fn run(a: Args) -> Result<u8> {
    let backend: Backend = a.backend.parse()?;
    let shard: Option<engine::shard::Shard> = a.shard.as_deref().map(str::parse).transpose()?;
    let slab_mode = engine::slab::SlabMode::from_option(a.slab.as_deref())?;
    // A bundled scene's path works from any folder (kept unpacked while the build runs).
    let resolved =
        crate::cli::scenes::resolve(a.scene.as_deref().unwrap_or(Path::new(DEFAULT_SCENE)))?;
    let scene_path = resolved.path.clone();
    // A refused -o costs nothing: checked before the scene is even loaded (a folder -o is
    // checked with the group outputs below).
    if let Some(o) = a.output.as_deref().filter(|o| !o.is_dir()) {
        crate::output::check_output(o, &[&scene_path])?;
    }
    let scene = Scene::load(&scene_path)?;
    let opts = BuildOptions {
        clearance: a.clearance,
        certified: a.certified,
        progress: true,
    };
    let targets: Vec<(Scene, PathBuf)> = if scene.groups.is_empty() {
        let out = a.output.clone().unwrap_or_else(|| match shard {
            Some(s) => crate::output::default_path(
                Path::new(crate::output::DEFAULT_DIR),
                &format!("{}.part-{}-of-{}", scene.name, s.index, s.count),
                "cspace",
            ),
            None => crate::output::default_path(
                Path::new(crate::output::DEFAULT_DIR),
                &scene.name,
                "cspace",
            ),
        });
        vec![(scene.clone(), out)]
    } else {
        scene
            .groups
            .iter()
            .map(|g| {
                let sub = scene.group_scene(g);
                let out = group_output(a.output.as_deref(), &scene.name, &g.name);
                (sub, out)
            })
            .collect()
    };
    // Every output is checked before any computation: not an input (scene, meshes), not a
    // folder/device/FIFO/symlink, no two groups on one file.
    let mut inputs: Vec<&Path> = vec![&scene_path];
    inputs.extend(scene.bodies.iter().map(|b| b.source.as_path()));
    // The default out/ and a folder -o are made just before writing (nothing on a refusal).
    let makes_dir = a
        .output
        .as_deref()
        .is_none_or(|o| !scene.groups.is_empty() && (o.is_dir() || o.extension().is_none()));
    for (_, out) in &targets {
        if makes_dir {
            crate::output::check_output_in_new_dir(out, &inputs)?;
        } else {
            crate::output::check_output(out, &inputs)?;
        }
    }
    crate::output::check_distinct(&targets.iter().map(|(_, o)| o.as_path()).collect::<Vec<_>>())?;
    // Each target (a group too) is restricted to the shard's range of its own first axis.
    let targets: Vec<(Scene, PathBuf, Option<engine::shard::ShardOf>)> = targets
        .into_iter()
        .map(|(sc, out)| match shard {
            None => Ok((sc, out, None)),
            Some(s) => Ok((s.scene(&sc)?, out, Some(s.of(&sc)))),
        })
        .collect::<Result<_>>()?;
    let mut reports = Vec::new();
    for (sc, out, shard_of) in &targets {
        eprintln!(
            "build: scene `{}` ({} bodies, {} points, {} checked pairs), {} configurations → {}",
            crate::term::esc(&sc.name),
            sc.bodies.len(),
            sc.point_count(),
            sc.pairs.len(),
            sc.axes().iter().map(|x| x.count).product::<usize>(),
            crate::term::shown(&out)
        );
        let slab_rows = slab_mode.rows(sc, &opts);
        let mut res = match slab_rows {
            None => {
                check_memory(&scene_path, sc, backend, &opts, None, shard_of.as_ref())?;
                run_backend(sc, backend, &opts)?
            }
            Some(rows) => {
                let slabs = sc.joints[0].axis.count.div_ceil(rows);
                eprintln!(
                    "build: {slabs} slabs of {rows} `{}` values (--slab; the bits are folded slab by slab)",
                    crate::term::esc(&sc.joints[0].axis.name)
                );
                check_memory(
                    &scene_path,
                    sc,
                    backend,
                    &opts,
                    Some(rows),
                    shard_of.as_ref(),
                )?;
                let held = engine::slab::held_bytes(sc, &opts);
                // The backend's choice is said once, for the first slab; once the cpu runs
                // (asked for, or auto without a GPU), its pairs without the first joint are
                // computed once for all slabs.
                let mut first = true;
                let mut cpu = (backend == Backend::Cpu).then(|| engine::slab::cpu_eval(sc, &opts));
                engine::slab::build_slabbed(sc, &opts, rows, |s, o| {
                    if let Some(eval) = cpu.as_mut() {
                        return eval(s, o);
                    }
                    let r = run_backend_held(s, backend, o, held, first)?;
                    if first && backend == Backend::Auto && r.backend == "cpu" {
                        cpu = Some(engine::slab::cpu_eval(sc, &opts));
                    }
                    first = false;
                    Ok(r)
                })?
            }
        };
        let samples =
            a.cross_check
                .unwrap_or(if backend == Backend::Auto && res.backend == "gpu" {
                    engine::cross_check::AUTO_SAMPLES
                } else {
                    0
                });
        let check = (samples > 0).then(|| {
            let c = engine::cross_check::run(sc, &opts, &res, samples, 0x9c0ffee);
            eprintln!(
                "build: cross-check against the reference: {} configurations, {} in the band, {} missed, {} false, {} clearances off ({:.2} s)",
                c.samples, c.band, c.missed, c.false_collisions, c.clearance_off, c.seconds
            );
            c
        });
        if let Some(c) = &check {
            c.verdict(res.backend)?;
        }
        // The estimate of the backend that ran, beside the peak it is an upper bound of.
        let ran = if res.backend == "gpu" {
            MemoryFor::Gpu
        } else if backend == Backend::Auto {
            MemoryFor::Auto
        } else {
            MemoryFor::Cpu
        };
        let estimate = engine::memory_needed_in(sc, &opts, ran, slab_rows);
        let always = res.always_colliding.clone();
        say_always_colliding(sc, &scene_path, always.as_deref().unwrap_or_default());
        let disp = engine::certify::displacement_per_step(sc);
        if makes_dir {
            crate::output::output_dir(out.parent().unwrap_or(Path::new(".")))?;
        }
        res = write_file_shard(sc, res, &opts, &disp, out, shard_of.as_ref())?;
        crate::cli::reportln!(
            a.json,
            "build: {} backend, {:.3} s, {} of {} colliding, band {}; worst displacement per step: {}",
            res.backend,
            res.seconds,
            res.occupancy.count_ones(),
            res.occupancy.len(),
            res.band,
            disp.iter().map(|(n, d)| format!("{} {d:.2} mm", crate::term::esc(n))).collect::<Vec<_>>().join(", ")
        );
        reports.push(json!({
            "configs": res.occupancy.len(),
            "colliding": res.occupancy.count_ones(),
            "seconds": res.seconds,
            "backend": res.backend,
            "adapter": res.adapter.clone().unwrap_or(Value::Null),
            "output": crate::term::shown(&out).to_string(),
            "band": res.band,
            "certified": opts.certified,
            "clearance": opts.clearance,
            "displacement_per_step_mm": disp_json(&disp),
            "shard": shard_of.as_ref().map_or(Value::Null, |s| s.header_value()),
            "cross_check": check.as_ref().map_or(Value::Null, |c| json!(c)),
            "always_colliding": always.as_ref().map_or(Value::Null, |v| always_json(sc, v)),
            "memory": {
                "estimate_bytes": estimate,
                "peak_rss_bytes": crate::resources::peak_rss_bytes(),
            },
        }));
    }
    if a.json {
        let mut v = reports[0].clone();
        if reports.len() > 1 {
            // One object: the first group's keys summed over groups, and each group's report.
            let sum = |k: &str| {
                reports
                    .iter()
                    .map(|r| r[k].as_f64().unwrap_or(0.0))
                    .sum::<f64>()
            };
            v["configs"] = json!(sum("configs") as u64);
            v["colliding"] = json!(sum("colliding") as u64);
            v["band"] = json!(sum("band") as u64);
            v["seconds"] = json!(sum("seconds"));
            v["output"] = json!(reports
                .iter()
                .map(|r| r["output"].clone())
                .collect::<Vec<_>>());
            // Every group's always-colliding pairs (null when no group's backend knows).
            let mut always: Vec<Value> = Vec::new();
            for r in &reports {
                for p in r["always_colliding"].as_array().into_iter().flatten() {
                    if !always.contains(p) {
                        always.push(p.clone());
                    }
                }
            }
            if reports.iter().any(|r| r["always_colliding"].is_array()) {
                v["always_colliding"] = Value::Array(always);
            }
            v["groups"] = Value::Array(reports);
        }
        crate::cli::emit_json(&v);
    }
    Ok(0)
}

/// `[{"a": NAME, "b": NAME}, …]` for `build --json`'s `always_colliding`.
fn always_json(scene: &Scene, pairs: &[(usize, usize)]) -> Value {
    Value::Array(
        pairs
            .iter()
            .map(|&(a, b)| json!({"a": scene.bodies[a].name, "b": scene.bodies[b].name}))
            .collect(),
    )
}

/// On stderr: each checked pair that collides at every configuration of its pair table (so
/// the whole C-space collides), named, and how to stop checking it if that is by design.
fn say_always_colliding(scene: &Scene, scene_path: &Path, pairs: &[(usize, usize)]) {
    use crate::term::esc;
    for &(a, b) in pairs {
        let (na, nb) = (esc(&scene.bodies[a].name), esc(&scene.bodies[b].name));
        eprintln!(
            "build: warning: pair `{na}` – `{nb}` collides at every configuration of its pair table, so every configuration of the C-space collides"
        );
        eprintln!(
            "build:   if they overlap by design (links that touch at every pose, a gripper inside a head), stop checking the pair: an [[ignore]] entry in the scene (a = \"{na}\", b = \"{nb}\"), or <disable_collisions link1=… link2=…/> in the robot's SRDF; `confmap collision-matrix {}` lists every such pair",
            crate::term::shown(&scene_path)
        );
    }
}

fn disp_json(d: &[(String, f64)]) -> Value {
    Value::Object(d.iter().map(|(n, v)| (n.clone(), json!(v))).collect())
}

/// Output of one `[[cspace]]` group. Names from the scene pass through
/// [`crate::output::safe_stem`], so no scene or group name can leave the chosen folder.
fn group_output(out: Option<&Path>, scene: &str, group: &str) -> PathBuf {
    let both = format!("{scene}-{group}");
    match out {
        None => crate::output::default_path(Path::new(crate::output::DEFAULT_DIR), &both, "cspace"),
        Some(p) if p.is_dir() || p.extension().is_none() => {
            crate::output::default_path(p, &both, "cspace")
        }
        Some(p) => {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            let dir = p.parent().unwrap_or(Path::new(""));
            dir.join(format!("{stem}-{}.cspace", crate::output::safe_stem(group)))
        }
    }
}

/// Run the chosen backend (auto: a hardware GPU if there is one, else the CPU, saying which).
pub fn run_backend(scene: &Scene, backend: Backend, opts: &BuildOptions) -> Result<BuildOutput> {
    run_backend_held(scene, backend, opts, 0, true)
}

/// The memory check of one build target before any work (the estimate of `backend`'s peak,
/// [`engine::check_memory`]; `auto` is checked as the cpu backend with its adapter probe
/// here, and its GPU once the adapter is known, in [`run_backend_held`]). Returns the estimate.
pub fn check_memory(
    scene_path: &Path,
    scene: &Scene,
    backend: Backend,
    opts: &BuildOptions,
    slab_rows: Option<usize>,
    shard: Option<&engine::shard::ShardOf>,
) -> Result<u64> {
    let on = match backend {
        Backend::Gpu => MemoryFor::Gpu,
        Backend::Auto => MemoryFor::Auto,
        Backend::Cpu | Backend::Reference => MemoryFor::Cpu,
    };
    engine::check_memory(scene_path, scene, opts, on, slab_rows, shard)
}

/// [`run_backend`] for one slab: `held` bytes are held beside it (the full grid's bits,
/// [`engine::slab::held_bytes`]), which `auto` counts before choosing the GPU; `say`: print
/// which backend runs (off for every slab but the first).
pub fn run_backend_held(
    scene: &Scene,
    backend: Backend,
    opts: &BuildOptions,
    held: u64,
    say: bool,
) -> Result<BuildOutput> {
    match backend {
        Backend::Cpu => Ok(engine::build_cpu(scene, opts)),
        Backend::Reference => {
            if say {
                eprintln!("build: the reference backend is the thesis algorithm as written: very slow on large grids");
            }
            Ok(engine::reference::build_reference(scene, opts))
        }
        Backend::Gpu => gpu_backend(scene, opts, false, say, held),
        Backend::Auto => gpu_backend(scene, opts, true, say, held),
    }
}

#[cfg(not(feature = "gpu"))]
fn gpu_backend(
    scene: &Scene,
    opts: &BuildOptions,
    auto: bool,
    say: bool,
    _held: u64,
) -> Result<BuildOutput> {
    if auto {
        if say {
            eprintln!(
                "build: backend auto → cpu (this binary was built without the `gpu` feature)"
            );
        }
        Ok(engine::build_cpu(scene, opts))
    } else {
        Err(Error::runtime(
            "--backend gpu: this binary was built without the `gpu` feature",
        ))
    }
}

#[cfg(feature = "gpu")]
fn gpu_backend(
    scene: &Scene,
    opts: &BuildOptions,
    auto: bool,
    say: bool,
    held: u64,
) -> Result<BuildOutput> {
    use crate::gpu::{GpuContext, Require};
    use std::sync::{Mutex, OnceLock};
    // Built once per process: groups of a multi-turret scene reuse the device and pipelines.
    static CTX: OnceLock<Mutex<Option<std::result::Result<GpuContext, String>>>> = OnceLock::new();
    let slot = CTX.get_or_init(|| Mutex::new(None));
    let mut guard = slot.lock().unwrap_or_else(|p| p.into_inner());
    if guard.is_none() {
        let req = if auto {
            Require::Hardware
        } else {
            Require::Any
        };
        *guard = Some(GpuContext::new(req).map_err(|e| e.to_string()));
    }
    let ctx = match guard.as_ref().expect("set above") {
        Ok(c) => c,
        Err(msg) if auto => {
            if say {
                eprintln!("build: backend auto → cpu ({msg})");
            }
            return Ok(engine::build_cpu(scene, opts));
        }
        Err(msg) => return Err(Error::runtime(format!("--backend gpu: {msg}"))),
    };
    // The gpu backend's peak differs (its pair plans and batch buffers): auto checked the
    // cpu's estimate, and takes the GPU only where the gpu's fits too.
    if auto {
        let need = engine::memory_needed_for(scene, opts, MemoryFor::Gpu).saturating_add(held);
        if let Some(b) = crate::resources::budget().filter(|b| need > b.bytes) {
            if say {
                eprintln!(
                    "build: backend auto → cpu (the gpu backend needs about {} of memory, {} are available: {})",
                    crate::resources::human(need),
                    crate::resources::human(b.bytes),
                    b.what
                );
            }
            return Ok(engine::build_cpu(scene, opts));
        }
    }
    if say {
        let how = if auto { "auto → gpu" } else { "gpu" };
        eprintln!(
            "build: backend {how} on {} ({})",
            ctx.describe(),
            ctx.describe_setup()
        );
    }
    match crate::gpu::build_gpu(scene, opts, ctx) {
        Ok(r) => Ok(r),
        // Nothing is written before the build returns, so auto may still fall back.
        Err(e) if auto => {
            eprintln!("build: GPU failed ({e}); backend auto falls back to cpu");
            Ok(engine::build_cpu(scene, opts))
        }
        Err(e) => Err(e),
    }
}

/// Write the `.cspace` file for a build (atomic).
pub fn write_file(
    scene: &Scene,
    res: &BuildOutput,
    opts: &BuildOptions,
    disp: &[(String, f64)],
    out: &Path,
) -> Result<()> {
    write_file_shard(scene, res.clone(), opts, disp, out, None).map(|_| ())
}

/// [`write_file`] for a shard: adds the `shard` header keys (contract §9). Takes the build
/// and hands it back, so the bits are not copied (157 MB for the 6-D grid).
pub fn write_file_shard(
    scene: &Scene,
    mut res: BuildOutput,
    opts: &BuildOptions,
    disp: &[(String, f64)],
    out: &Path,
    shard: Option<&engine::shard::ShardOf>,
) -> Result<BuildOutput> {
    let mut f = CSpaceFile::new(
        &scene.name,
        &scene.sha256,
        scene.safe_distance,
        scene.point_spacing,
        scene.clearance_cap,
        scene.axes(),
        std::mem::replace(&mut res.occupancy, Bitmap::new(0)),
        res.clearance.take(),
    );
    f.header.certified = opts.certified;
    f.header.extra.insert("backend".into(), json!(res.backend));
    f.header.extra.insert("band".into(), json!(res.band));
    f.header
        .extra
        .insert("displacement_per_step_mm".into(), disp_json(disp));
    f.header.extra.insert(
        "bodies".into(),
        json!(scene
            .bodies
            .iter()
            .map(|b| json!({"name": b.name, "points": b.points.len()}))
            .collect::<Vec<_>>()),
    );
    if let Some(s) = shard {
        f.header
            .extra
            .insert(engine::shard::KEY.into(), s.header_value());
        f.header.extra.insert(
            engine::shard::KEY_AXIS0.into(),
            serde_json::to_value(&s.axis0).expect("axis"),
        );
    }
    f.write(out)?;
    res.occupancy = f.occupancy;
    res.clearance = f.clearance;
    Ok(res)
}
