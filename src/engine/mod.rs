//! Build backends (thesis ch. 2): `reference` (Alg. 2.1/2.2 as written, the oracle), `cpu`
//! (pair decomposition + sphere trees + all cores), `gpu` (WGSL kernels, issue 3).
//! All give the same bits except configurations whose distance lies within
//! [`query::BAND_MM`] of δ.

pub mod block;
pub mod capsule;
pub mod certify;
pub mod combine;
pub mod cpu;
pub mod cross_check;
pub mod fold_bits;
pub mod known;
pub mod merge;
pub mod pairs;
pub mod query;
pub mod reference;
pub mod shard;
pub mod slab;
pub mod sphere_tree;

use std::time::Instant;

use half::f16;
use rayon::prelude::*;

use crate::cspace::Bitmap;
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Code bit: the configuration collides (`min ≤ thr`).
pub const CODE_COLLIDE: u8 = 1;
/// Code bit: some pair's minimum lies within the band around its threshold.
pub const CODE_BAND: u8 = 2;
/// Code bit: some pair is closer than `thr − band` (overrides band for the configuration).
pub const CODE_DEEP: u8 = 4;

/// A pair (or folded) table on a sub-grid of joints: one code byte per configuration and
/// optionally the clearance [mm].
#[derive(Clone, Debug)]
pub struct PairTable {
    pub joints: Vec<usize>,
    pub codes: Vec<u8>,
    pub clearance: Option<Vec<f32>>,
    /// The checked body pair `(a, b)` whose table this is; `None` once tables are folded
    /// together (and for the reference backend's one table of every pair).
    pub pair: Option<(usize, usize)>,
}

/// Which backend computes the bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    Auto,
    Gpu,
    Cpu,
    Reference,
}

impl std::str::FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "auto" => Backend::Auto,
            "gpu" => Backend::Gpu,
            "cpu" => Backend::Cpu,
            "reference" => Backend::Reference,
            o => {
                return Err(Error::input(format!(
                    "--backend: unknown backend `{o}` (auto, gpu, cpu, reference)"
                )))
            }
        })
    }
}

/// What to compute.
#[derive(Clone, Copy, Debug, Default)]
pub struct BuildOptions {
    pub clearance: bool,
    pub certified: bool,
    /// Show progress bars on stderr (hidden anyway when stderr is not a terminal).
    pub progress: bool,
}

/// A finished build.
#[derive(Clone, Debug)]
pub struct BuildOutput {
    pub occupancy: Bitmap,
    pub clearance: Option<Vec<f16>>,
    /// Configurations whose distance lies within the band around δ.
    pub band: usize,
    pub seconds: f64,
    pub backend: &'static str,
    pub adapter: Option<serde_json::Value>,
    /// Checked pairs that collide at every configuration of their pair table, so the whole
    /// C-space collides ([`always_colliding`]); `None` when the backend has no pair tables
    /// (`reference`).
    pub always_colliding: Option<Vec<(usize, usize)>>,
}

/// The pairs of `tables` that collide at every configuration of their table, body indices in
/// table order; `None` when some table is not one pair's (the reference backend's). Called by
/// [`finish`], which every backend's pair tables pass through (cpu, gpu, each slab).
pub fn always_colliding(tables: &[PairTable]) -> Option<Vec<(usize, usize)>> {
    let mut out = Vec::new();
    for t in tables {
        let p = t.pair?;
        if !t.codes.is_empty() && t.codes.iter().all(|c| c & CODE_COLLIDE != 0) {
            out.push(p);
        }
    }
    Some(out)
}

/// Longest gpu tile (`gpu::context::DEFAULT_TILE`; software adapters use 2²⁰), for
/// [`memory_needed`].
const GPU_TILE: f64 = (1u64 << 23) as f64;

/// The gpu backend's own fixed memory: device, driver and shader compiler. Measured peak RSS of
/// the smallest bundled scene (dual-arm cell, `--backend gpu`, `tests/cli_build.rs`, which
/// compiles the shaders cold: Mesa's disk cache off): 149.4 MiB on Vulkan/lavapipe, 149.1 MiB
/// on GL/llvmpipe, where the cpu backend peaks at 25 MiB (2026-12-23; 108–110 MiB from a warm
/// cache; it was 231 and 248 MiB while software adapters had tiles of 2²³ configurations and
/// three lists per tile, issue 20).
const GPU_FIXED: f64 = (160u64 << 20) as f64;

/// What `--backend auto` costs on top of the cpu backend when it finds no hardware GPU:
/// enumerating adapters loads the drivers (Mesa's EGL and Vulkan ones where installed) into the
/// process. Measured with `build --backend auto --json` against `--backend cpu` on this
/// machine (Mesa llvmpipe and lavapipe present): +54 MiB (W1), +57 MiB (dual-arm cell),
/// +65 MiB (5° double turret).
const GPU_PROBE: f64 = (96u64 << 20) as f64;

/// Which backend a memory estimate is for: their peaks differ (the gpu backend's pair plans
/// and batch buffers against the cpu backend's per-job transients).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryFor {
    /// The `cpu` backend (and `reference`, which holds less).
    Cpu,
    /// `auto` before it takes a GPU, and after it fell back to the cpu: the cpu backend plus
    /// the adapter probe ([`GPU_PROBE`], in binaries built with the `gpu` feature).
    Auto,
    /// The `gpu` backend.
    Gpu,
}

/// [`memory_needed_for`] the `cpu` backend: what a build needs where no GPU is used.
pub fn memory_needed(scene: &Scene, opts: &BuildOptions) -> u64 {
    memory_needed_for(scene, opts, MemoryFor::Cpu)
}

/// Bytes a build on backend `on` holds at its peak, an upper bound, walking the stages in order:
/// - pair tables (1 code byte per configuration, + 4 B clearance) are held until the fold, one
///   per joint set (each pair's merged into it when done, the new one beside it meanwhile; the
///   `gpu` backend's tables are on each pair's own joints);
///   while one `cpu` job runs it also holds its chains' poses ([`cpu::pose_bytes`]: 64 B a
///   pose where tabulated, per row of the last joint where not), and where the other chain
///   has [`cpu::TABULATE_REUSE`] poses their centres and capsule ends (48 B a pose, B's
///   inverse 64 B more) and, on the per-configuration path (the bench's baseline), row
///   copies (5 B); the `gpu` backend builds one pair plan at a time (184 / 248 B per
///   chain configuration while it is built, less after, its pose window included) and holds
///   its batch buffers and block-stage survivors;
/// - besides, for later pairs ([`known`]), a bit per configuration of each joint set's tables
///   (occupancy: where one is deep) or 2 B (clearance: their least clearance, in f16);
/// - the fold ([`fold_bits`]) writes the bits (1/8 B per configuration) and the f16 clearance
///   (2 B) while the tables are still held, its code bytes only in per-thread chunks;
/// - writing streams the file from them (nothing more).
///
/// Plus the sample points and sphere trees ([`crate::scene::bounds::BYTES_PER_SAMPLE`] per
/// point), 64 MiB of fixed overhead (the binary, its libraries, the allocator), on the gpu
/// backend [`GPU_FIXED`] and for `auto` [`GPU_PROBE`]. Checked against peak RSS on every
/// bundled scene and its slab, shard and clearance variants by
/// `memory_estimates_hold_on_bundled_scenes` in `tests/cli_build.rs`, and on the public arm at
/// 2.5° and 1° by `panda_memory_estimate_holds_at_fine_grids` (peak ≤ estimate ≤ twice
/// the peak plus 96 MiB: a table's pages that stay zero are never resident). Saturates instead
/// of overflowing.
pub fn memory_needed_for(scene: &Scene, opts: &BuildOptions, on: MemoryFor) -> u64 {
    let n: f64 = scene.axes().iter().map(|a| a.count as f64).product();
    let c = if opts.clearance { 1.0 } else { 0.0 };
    let table = 1.0 + 4.0 * c;
    let chain_len = |c: &[usize]| -> f64 {
        c.iter()
            .map(|&j| scene.joints[j].axis.count as f64)
            .product()
    };
    // The device (gpu), or the drivers that `auto`'s adapter probe loaded: held throughout.
    let device = match on {
        MemoryFor::Gpu => GPU_FIXED,
        MemoryFor::Auto if cfg!(feature = "gpu") => GPU_PROBE,
        _ => 0.0,
    };
    // Tables held until the fold, one per joint set (`known::eval_tables_merged_on`: the cpu's
    // on each pair's joints, the gpu's on its own joints), and the one being done beside them;
    // what `known` settled for later pairs; one job's transients at a time.
    let (mut held_cpu, mut held_gpu, mut largest, mut peak) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut joint_sets, mut own_sets): (Vec<Vec<usize>>, Vec<Vec<usize>>) = (vec![], vec![]);
    let mut settled: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    // gpu: the largest pair plan (one is held at a time), batch buffers, survivors.
    let (mut plan_gpu, mut tile_gpu, mut surv_gpu) = (0.0f64, 0.0f64, 0.0f64);
    for job in jobs_for(scene, opts) {
        let m = job.grid(scene).len() as f64;
        // Each chain less the joints both share (`pairs::own_chains`, disjoint), as
        // `cpu::PairEval::new` holds it: its poses ([`cpu::pose_bytes`]), and where the other
        // chain has `cpu::TABULATE_REUSE` poses the world root centre 16 + capsule ends 32 B
        // per pose (B's inverse 64 more); on the per-configuration path (the bench's baseline:
        // its table offsets are not counted) row copies (5 B) unless A's joints all precede
        // B's (the table is then written in place).
        let (ca, cb) = pairs::own_chains(scene, job.a, job.b);
        let (na, nb) = (chain_len(&ca), chain_len(&cb));
        let last = |c: &[usize]| c.last().map_or(1.0, |&j| scene.joints[j].axis.count as f64);
        let reuse = cpu::TABULATE_REUSE as f64;
        let tab = |other: f64| if other >= reuse { 1.0 } else { 0.0 };
        let in_place = ca.is_empty() || cb.is_empty() || ca.iter().max() < cb.iter().min();
        let cpu_transient = cpu::pose_bytes(na, nb, last(&ca))
            + cpu::pose_bytes(nb, na, last(&cb))
            + 48.0 * na * tab(nb)
            + 112.0 * nb * tab(na)
            + if in_place { 0.0 } else { 5.0 * m };
        if on != MemoryFor::Gpu {
            peak = peak.max(held_cpu + table * m + cpu_transient + device);
        }
        // The tables so far, one per joint set; and what they settled for later pairs
        // (`known`): a bit each (occupancy), an f16 clearance (clearance), one set per joint
        // set (the cpu's table joints, the gpu's own joints: a key of both counts each once).
        if !joint_sets.contains(&job.joints) {
            joint_sets.push(job.joints.clone());
            held_cpu += table * m;
        }
        let own = job.own_joints(scene);
        match own_sets.contains(&own) {
            // Merged into the set's table once done: both held meanwhile.
            true => largest = largest.max(table * m),
            false => {
                own_sets.push(own.clone());
                held_gpu += table * m;
            }
        }
        let key = (job.joints.clone(), own);
        if !settled.contains(&key) {
            settled.push(key);
            let bits = (1.0 - c) * m / 8.0 + 2.0 * c * m;
            held_gpu += bits;
            held_cpu += bits;
        }
        // `gpu::pack::PairPlan::new`, over each chain less the joints both share: chain poses
        // (64 B; B's and their inverses, 128 B), the f32 pose list (64 B), the bounds' world
        // points (48 B) and table offsets (8 B) per configuration; once built only the last
        // three are held, beside the batch's pose window (at most 64 B per configuration).
        let (own_a, own_b) = job.own_lens(scene);
        plan_gpu = plan_gpu.max(184.0 * own_a as f64 + 248.0 * own_b as f64);
        tile_gpu = tile_gpu.max(m.min(GPU_TILE));
        // The block stage's survivors on the host (`gpu::build`): pending, fewer than an
        // eighth of a batch plus a piece (4 B each), and the batch's local copy (4 B), plus a
        // piece's survivors twice while it is collected (8 B); a piece is an eighth of a batch
        // in configurations, or one value of the table's first axis.
        let first = job
            .joints
            .first()
            .map_or(1.0, |&j| scene.joints[j].axis.count as f64);
        let piece = (GPU_TILE / block::PIECE_OF_TILE as f64)
            .max(m / first)
            .min(m);
        let eighth = m.min(GPU_TILE) / block::PIECE_OF_TILE as f64;
        surv_gpu = surv_gpu.max(8.0 * (eighth + piece) + 8.0 * piece);
    }
    if on == MemoryFor::Gpu {
        // The batch buffers: `work` holds a u32 per survivor of the longest batch and its
        // staging copy another, `clearance` an f32 and its copy. On software adapters (2²⁰
        // a batch) all four are host memory, on GPUs (2²³) only the staging copies: the larger
        // of the two is 4 B · (1 + c) · 2²³. The lanes' save slots (issue 20) are 1.2 MiB on
        // software adapters, in the fixed part.
        peak = plan_gpu + held_gpu + largest + tile_gpu * (4.0 + 4.0 * c) + surv_gpu + GPU_FIXED;
    }
    // The fold: the result beside the tables (the device still open).
    let held = if on == MemoryFor::Gpu {
        held_gpu
    } else {
        held_cpu
    };
    peak = peak.max(held + n / 8.0 + 2.0 * c * n + device);
    let points = scene.point_count() as f64 * crate::scene::bounds::BYTES_PER_SAMPLE;
    crate::resources::estimate(1, peak + points, 64 << 20)
}

/// The estimate a build on `on` is checked against: whole ([`memory_needed_for`]) or in slabs
/// of `rows` first-axis values ([`slab::memory_needed`]).
pub fn memory_needed_in(
    scene: &Scene,
    opts: &BuildOptions,
    on: MemoryFor,
    rows: Option<usize>,
) -> u64 {
    match rows {
        None => memory_needed_for(scene, opts, on),
        Some(r) => slab::memory_needed(scene, opts, r, on),
    }
}

/// Refuse (exit 2, through [`crate::resources::check_memory`]) a build on `on` whose estimate
/// ([`memory_needed_for`], or [`slab::memory_needed`] in slabs of `rows`) exceeds the budget;
/// `scene_path` names the input, and the refusal says how to lower the estimate
/// ([`lowering_hints`]). Returns the estimate.
pub fn check_memory(
    scene_path: &std::path::Path,
    scene: &Scene,
    opts: &BuildOptions,
    on: MemoryFor,
    rows: Option<usize>,
    shard: Option<&shard::ShardOf>,
) -> Result<u64> {
    let n: f64 = scene.axes().iter().map(|a| a.count as f64).product();
    let need = memory_needed_in(scene, opts, on, rows);
    crate::resources::check_memory_or(
        &format!(
            "{}: building the grid of {n:.4e} configurations{}{}{}",
            crate::term::shown(&scene_path),
            rows.map_or(String::new(), |r| format!(" in slabs of {r}")),
            if opts.clearance {
                " with clearance"
            } else {
                ""
            },
            if on == MemoryFor::Gpu {
                " on the gpu backend"
            } else {
                ""
            }
        ),
        need,
        |budget| lowering_hints(scene, opts, on, rows, shard, budget),
    )?;
    Ok(need)
}

/// How to lower a refused build's estimate below `budget`: the ways that fit, each with its
/// own estimate — slabs (the automatic size, or a quarter of the current one), shards (the
/// fewest, a power of two, whose first one fits), the cpu backend, no clearance; or, when none
/// fits alone, that none does. `scene` is what is built; under `--shard I/N` (`shard`) it is
/// shard I, and the shard count named is of the whole grid (a multiple of N: 2N, 4N, …),
/// with what merging the whole grid needs.
pub fn lowering_hints(
    scene: &Scene,
    opts: &BuildOptions,
    on: MemoryFor,
    rows: Option<usize>,
    shard: Option<&shard::ShardOf>,
    budget: u64,
) -> String {
    use crate::resources::human;
    let need = memory_needed_in;
    let mut ways = Vec::new();
    let n0 = scene.joints.first().map_or(1, |j| j.axis.count.max(1));
    let slab_rows = match rows {
        None => slab::auto_rows(scene, opts),
        Some(r) => (r / 4).max(1),
    };
    if slab_rows < n0 && rows != Some(slab_rows) && slab::slab_scene(scene, 0, slab_rows).is_ok() {
        let e = need(scene, opts, on, Some(slab_rows));
        if e <= budget {
            ways.push(format!("`--slab {slab_rows}` (about {})", human(e)));
        }
    }
    // Shards of the whole grid: its first axis has `whole0` values, this scene's `n0` of them.
    let (whole0, first_k) = shard.map_or((n0, 2), |s| (s.axis0.count.max(1), 2 * s.shard.count));
    let shard_need = |k: usize| match slab::slab_scene(scene, 0, whole0.div_ceil(k).min(n0)) {
        Ok(s) => need(&s, opts, on, rows),
        Err(_) => u64::MAX,
    };
    let mut k = first_k;
    while k <= whole0 && shard_need(k) > budget {
        k *= 2;
    }
    if k <= whole0 {
        let here: u64 = scene.axes().iter().map(|a| a.count as u64).product();
        let total = here / n0 as u64 * whole0 as u64;
        let merged = merge::memory_needed(total);
        ways.push(format!(
            "{k} shards (`--shard 1/{k}` … `--shard {k}/{k}`, about {} each; `confmap merge` then needs about {}{})",
            human(shard_need(k)),
            human(merged),
            if merged > budget { ", more than this budget" } else { "" }
        ));
    }
    if on != MemoryFor::Cpu {
        let e = need(scene, opts, MemoryFor::Cpu, rows);
        if e <= budget {
            ways.push(format!("`--backend cpu` (about {})", human(e)));
        }
    }
    if opts.clearance {
        let occ = BuildOptions {
            clearance: false,
            ..*opts
        };
        let e = need(scene, &occ, on, rows);
        if e <= budget {
            ways.push(format!("no `--clearance` (about {})", human(e)));
        }
    }
    if ways.is_empty() {
        "; no slab size, shard count or option alone brings it under the budget".into()
    } else {
        format!("; to lower it: {}", ways.join(", or "))
    }
}

/// Available memory [bytes] (see [`crate::resources::available_bytes`]).
pub fn memory_available() -> Option<u64> {
    crate::resources::available_bytes()
}

/// Per-pair thresholds for the scene: δ, plus the cell margins when certified.
pub fn jobs_for(scene: &Scene, opts: &BuildOptions) -> Vec<pairs::PairJob> {
    let margins = opts.certified.then(|| certify::margins(scene));
    pairs::jobs(scene, margins.as_deref())
}

/// How the `cpu` backend evaluates a pair table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CpuMethod {
    /// Configuration blocks with proven bounds ([`block`]); the default.
    #[default]
    Blocks,
    /// Every configuration on its own (the path before issue 19; baseline and oracle).
    PerConfig,
}

/// Build with the `cpu` backend.
pub fn build_cpu(scene: &Scene, opts: &BuildOptions) -> BuildOutput {
    build_cpu_with(scene, opts, CpuMethod::Blocks).0
}

/// Build with the `cpu` backend, every configuration queried on its own.
pub fn build_cpu_per_config(scene: &Scene, opts: &BuildOptions) -> BuildOutput {
    build_cpu_with(scene, opts, CpuMethod::PerConfig).0
}

/// [`build_cpu`] by `method`, with the block stage's figures summed over the pair tables
/// (all zero for [`CpuMethod::PerConfig`]).
pub fn build_cpu_with(
    scene: &Scene,
    opts: &BuildOptions,
    method: CpuMethod,
) -> (BuildOutput, block::BlockStats) {
    let t0 = Instant::now();
    let prep = cpu::Prepared::for_build(scene, opts.clearance);
    let jobs = jobs_for(scene, opts);
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let pb = crate::progress::bar_if(
        opts.progress,
        jobs.iter().map(|j| j.grid(scene).len() as u64).sum(),
        "pairs",
    );
    let mut total = block::BlockStats::default();
    // By blocks, what earlier pairs settled is not queried again ([`known`]).
    let skip = method == CpuMethod::Blocks;
    let rank = match skip {
        true => known::probe_rank(scene, &prep, &jobs),
        false => Vec::new(),
    };
    let tables = known::eval_tables_merged(scene, &jobs, &[], skip, &rank, |j, known| {
        let t1 = Instant::now();
        let before = pb.position();
        let (t, st) = match method {
            CpuMethod::Blocks => block::eval_pair_known(scene, &prep, j, cap, known, &pb),
            CpuMethod::PerConfig => (
                cpu::eval_pair_progress(scene, &prep, j, cap, &pb),
                block::BlockStats::default(),
            ),
        };
        pb.set_position(before + t.codes.len() as u64);
        total.merge(&st);
        if trace() {
            eprintln!(
                "trace: pair {}-{} on {} configs: {:.3} s; blocks: {} tested, {} free ({} configs), {} colliding ({} configs), {} configs queried one by one, {} settled by earlier pairs",
                scene.bodies[j.a].name,
                scene.bodies[j.b].name,
                t.codes.len(),
                t1.elapsed().as_secs_f64(),
                st.blocks_tested,
                st.free_blocks,
                st.free_configs,
                st.hit_blocks,
                st.hit_configs,
                st.exact_configs,
                st.known_configs,
            );
        }
        Ok::<_, std::convert::Infallible>((t, st.known_configs))
    });
    let Ok(tables) = tables;
    pb.finish_and_clear();
    drop(prep); // before the fold
    (
        finish(scene, tables, cap, t0, "cpu", None, opts.progress),
        total,
    )
}

/// `CONFMAP_TRACE=1` prints per-stage timings on stderr.
pub fn trace() -> bool {
    std::env::var_os("CONFMAP_TRACE").is_some_and(|v| v != "0") // any value but 0: on
}

/// Fold pair tables straight into bits ([`fold_bits`]): the pairs' own tables
/// ([`known::Merged::of`]) or those merged per joint set ([`known::eval_tables_merged`]).
pub fn finish(
    scene: &Scene,
    merged: known::Merged,
    cap: Option<f32>,
    t0: Instant,
    backend: &'static str,
    adapter: Option<serde_json::Value>,
    progress: bool,
) -> BuildOutput {
    let known::Merged { tables, always } = merged;
    let t1 = Instant::now();
    let n: u64 = scene.axes().iter().map(|a| a.count as u64).product();
    // A bar only where the fold takes long (the 6-D grid), not on every bench run.
    let pb = crate::progress::bar_if(progress && n >= FOLD_BAR_MIN, n, "fold");
    let full = fold_bits::fold_bits(scene, tables, cap, &pb);
    pb.finish_and_clear();
    if trace() {
        eprintln!("trace: fold {:.3} s", t1.elapsed().as_secs_f64());
    }
    BuildOutput {
        occupancy: full.occupancy,
        clearance: full.clearance,
        band: full.band,
        seconds: t0.elapsed().as_secs_f64(),
        backend,
        adapter,
        always_colliding: always,
    }
}

/// Grids from this many configurations show a progress bar while folding.
const FOLD_BAR_MIN: u64 = 1 << 26;

/// Occupancy bits from codes, and the band count.
pub fn pack_codes(codes: &[u8]) -> (Bitmap, usize) {
    let words: Vec<(u64, usize)> = codes
        .par_chunks(64)
        .map(|c| {
            let mut w = 0u64;
            let mut band = 0;
            for (k, &x) in c.iter().enumerate() {
                w |= ((x & CODE_COLLIDE) as u64) << k;
                band += (x & (CODE_BAND | CODE_DEEP) == CODE_BAND) as usize;
            }
            (w, band)
        })
        .collect();
    let band = words.iter().map(|x| x.1).sum();
    let bm =
        Bitmap::from_words(words.into_iter().map(|x| x.0).collect(), codes.len()).expect("packed");
    (bm, band)
}
