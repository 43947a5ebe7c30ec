//! Slabs: a build evaluated a few first-axis values at a time, each slab's bits folded into the
//! full bitmap as soon as it is produced (issue 13 item 3, W6).
//!
//! The pair decomposition stores one code byte per configuration of every pair's sub-grid, and
//! the gun–gun pair of a double turret lives on the full grid: at 0.5° that is 10 GB, while its
//! bits are 1.3 GB. A slab is the scene with its first axis restricted to values `lo .. hi`
//! (the same cut as a shard, [`super::shard`]), built by any backend; row-major order with the
//! first axis slowest makes its configurations the contiguous run
//! `lo·stride₀ .. hi·stride₀` of the full grid, so the slab's bits are OR-ed in at that offset
//! and its clearance copied there. The slab's axis values are the unsharded grid's `f64`s
//! (checked), so the bits equal an unsliced build's (`tests/slabs.rs`).

use std::cell::Cell;
use std::rc::Rc;
use std::time::Instant;

use half::f16;

use super::block::BlockStats;
use super::shard::{first_inexact, range_axis};
use super::{cpu, BuildOptions, BuildOutput};
use crate::cspace::Bitmap;
use crate::error::{Error, Result};
use crate::scene::Scene;

/// Grids above this many configurations are built in slabs unless told otherwise (below it
/// a build is exactly what it was before slabs existed).
pub const AUTO_ABOVE: u64 = 1 << 32;

/// Bytes of pair tables one automatic slab may hold (its full-grid pair table: one code byte,
/// plus 4 B of clearance, per configuration).
pub const SLAB_TABLE_BYTES: u64 = 256 << 20;

/// Environment override of the slab size: first-axis values per slab (`0` = never slab).
/// `build --slab` wins over it.
pub const SLAB_ENV: &str = "CONFMAP_SLAB";

/// How to cut a build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SlabMode {
    /// Slabs of [`auto_rows`] values above [`AUTO_ABOVE`] configurations, else none.
    #[default]
    Auto,
    /// Never.
    Off,
    /// Slabs of this many first-axis values (≥ 1).
    Rows(usize),
}

impl SlabMode {
    /// `auto`, `off` / `0`, or a whole number of first-axis values; `what` names the option.
    pub fn parse(what: &str, s: &str) -> Result<Self> {
        match s.trim() {
            "auto" => Ok(SlabMode::Auto),
            "off" | "0" => Ok(SlabMode::Off),
            t => t.parse::<usize>().map(SlabMode::Rows).map_err(|_| {
                Error::input(format!(
                    "{what}: `{}` is not auto, off or a whole number of first-axis values per slab",
                    crate::term::esc(s)
                ))
            }),
        }
    }

    /// `--slab` when given, else [`SLAB_ENV`], else auto.
    pub fn from_option(opt: Option<&str>) -> Result<Self> {
        match (opt, crate::env::var(SLAB_ENV)?) {
            (Some(s), _) => Self::parse("--slab", s),
            (None, Some(e)) => Self::parse(SLAB_ENV, &e),
            (None, None) => Ok(SlabMode::Auto),
        }
    }

    /// First-axis values per slab for `scene`, or `None` to build it whole. A slab as large as
    /// the first axis is no slab.
    pub fn rows(self, scene: &Scene, opts: &BuildOptions) -> Option<usize> {
        let n0 = scene.joints.first()?.axis.count;
        let r = match self {
            SlabMode::Off => return None,
            SlabMode::Rows(r) => r,
            SlabMode::Auto if configs(scene) > AUTO_ABOVE => auto_rows(scene, opts),
            SlabMode::Auto => return None,
        };
        (r < n0).then_some(r.max(1))
    }
}

/// Configurations of `scene`'s grid (saturating).
fn configs(scene: &Scene) -> u64 {
    scene
        .axes()
        .iter()
        .try_fold(1u64, |a, x| a.checked_mul(x.count as u64))
        .unwrap_or(u64::MAX)
}

/// First-axis values per automatic slab: as many as keep a full-grid pair table within
/// [`SLAB_TABLE_BYTES`] (0.5° double turret: 18 of 720, 40 slabs).
pub fn auto_rows(scene: &Scene, opts: &BuildOptions) -> usize {
    let n0 = scene.joints[0].axis.count.max(1) as u64;
    let per_value = configs(scene) / n0;
    let table = if opts.clearance { 5 } else { 1 };
    (SLAB_TABLE_BYTES / (per_value * table).max(1)).max(1) as usize
}

/// `scene` with its first axis restricted to values `lo .. hi`; refuses (exit 2) a grid whose
/// restarted values differ from the unsliced ones in any bit (they would change the bits).
pub fn slab_scene(scene: &Scene, lo: usize, hi: usize) -> Result<Scene> {
    let full = &scene.joints[0].axis;
    let sub = range_axis(full, lo, hi);
    if let Some(j) = first_inexact(full, &sub, lo) {
        return Err(Error::input(format!(
            "{}: axis `{}` (min {}, step {}): the value at index {} is {} when a slab restarts the grid at index {lo}, {} unsliced; \
             this grid cannot be built in slabs bit-exactly (use a step and min exact in binary, e.g. 0.5, 1, 2, 5, or --slab off)",
            crate::term::shown(&scene.path), full.name, full.min, full.step, lo + j, sub.value(j), full.value(lo + j)
        )));
    }
    let mut s = scene.clone();
    s.joints[0].axis = sub;
    Ok(s)
}

/// Bytes a build in slabs of `rows` first-axis values holds at its peak: the full bits (and
/// f16 clearance) plus one slab's build ([`super::memory_needed_for`] `on` of the largest slab).
pub fn memory_needed(scene: &Scene, opts: &BuildOptions, rows: usize, on: super::MemoryFor) -> u64 {
    let rows = rows.min(scene.joints[0].axis.count);
    let slab = match slab_scene(scene, 0, rows) {
        Ok(s) => super::memory_needed_for(&s, opts, on),
        Err(_) => 0,
    };
    held_bytes(scene, opts).saturating_add(slab)
}

/// Bytes a slabbed build holds beside its slab: the full grid's bits (and f16 clearance).
pub fn held_bytes(scene: &Scene, opts: &BuildOptions) -> u64 {
    let n = configs(scene);
    crate::resources::estimate(n, if opts.clearance { 2.125 } else { 0.125 }, 0)
}

/// Build `scene` in slabs of `rows` first-axis values, each by `eval` (a backend), folding each
/// slab's bits into the full bitmap before the next is evaluated. Progress: one `slabs` bar
/// over configurations (the backends' own bars are off inside).
pub fn build_slabbed(
    scene: &Scene,
    opts: &BuildOptions,
    rows: usize,
    mut eval: impl FnMut(&Scene, &BuildOptions) -> Result<BuildOutput>,
) -> Result<BuildOutput> {
    let t0 = Instant::now();
    let n0 = scene.joints[0].axis.count;
    let rows = rows.clamp(1, n0.max(1));
    // Refuse an inexact cut before any work.
    for lo in (0..n0).step_by(rows) {
        slab_scene(scene, lo, (lo + rows).min(n0))?;
    }
    let n = configs(scene) as usize;
    let stride0 = n / n0;
    let mut occupancy = Bitmap::new(n);
    let mut clearance = opts.clearance.then(|| vec![f16::ZERO; n]);
    let inner = BuildOptions {
        progress: false,
        ..*opts
    };
    let pb = crate::progress::bar_if(opts.progress, n as u64, "slabs");
    let slabs = n0.div_ceil(rows);
    let (mut band, mut backend, mut adapter) = (0, "cpu", None);
    // A pair collides everywhere when it does in every slab.
    let mut always: Option<Vec<(usize, usize)>> = None;
    for (k, lo) in (0..n0).step_by(rows).enumerate() {
        let hi = (lo + rows).min(n0);
        pb.set_message(format!("slab {}/{slabs}", k + 1));
        let sub = slab_scene(scene, lo, hi)?;
        // The backends' bars (pairs, fold) would fight the slab bar: off while a slab runs.
        let was = crate::progress::enabled();
        crate::progress::set_enabled(false);
        let t1 = Instant::now();
        let r = eval(&sub, &inner);
        crate::progress::set_enabled(was);
        let r = r?;
        debug_assert_eq!(r.occupancy.len(), (hi - lo) * stride0);
        occupancy.or_bits_at(lo * stride0, &r.occupancy);
        if let (Some(c), Some(rc)) = (clearance.as_mut(), r.clearance.as_ref()) {
            c[lo * stride0..hi * stride0].copy_from_slice(rc);
        }
        if super::trace() {
            eprintln!(
                "trace: slab {}/{slabs} ({} values of `{}` from index {lo}): {:.3} s",
                k + 1,
                hi - lo,
                scene.joints[0].axis.name,
                t1.elapsed().as_secs_f64()
            );
        }
        band += r.band;
        always = match (k, always, r.always_colliding) {
            (0, _, a) => a,
            (_, Some(acc), Some(a)) => Some(acc.into_iter().filter(|p| a.contains(p)).collect()),
            _ => None,
        };
        backend = r.backend;
        adapter = r.adapter;
        pb.inc(((hi - lo) * stride0) as u64);
    }
    pb.finish_and_clear();
    Ok(BuildOutput {
        occupancy,
        clearance,
        band,
        seconds: t0.elapsed().as_secs_f64(),
        backend,
        adapter,
        always_colliding: always,
    })
}

/// A slab evaluator for the `cpu` backend that computes the pairs without the first joint (a
/// turret against the obstacles: their sub-grids are the same in every slab) once, on
/// `scene`, and reuses them in every slab; the rest as [`super::build_cpu`] on the slab. The
/// fold is order-independent (OR, min), so the bits are [`super::build_cpu`]'s.
pub fn cpu_eval(
    scene: &Scene,
    opts: &BuildOptions,
) -> impl FnMut(&Scene, &BuildOptions) -> Result<BuildOutput> {
    cpu_eval_with(scene, opts, super::CpuMethod::Blocks)
}

/// [`cpu_eval`] with the pair tables evaluated by `method`.
pub fn cpu_eval_with(
    scene: &Scene,
    opts: &BuildOptions,
    method: super::CpuMethod,
) -> impl FnMut(&Scene, &BuildOptions) -> Result<BuildOutput> {
    cpu_eval_counted(scene, opts, method, Rc::default())
}

/// [`cpu_eval_with`] that also adds what the block stage did to `stats`: the pairs without
/// the first joint once, the others in every slab (so the sums equal an unsliced build's,
/// whose tables are the same; the per-configuration method adds nothing).
pub fn cpu_eval_counted(
    scene: &Scene,
    opts: &BuildOptions,
    method: super::CpuMethod,
    stats: Rc<Cell<BlockStats>>,
) -> impl FnMut(&Scene, &BuildOptions) -> Result<BuildOutput> {
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let skip = method == super::CpuMethod::Blocks;
    let eval = move |s: &Scene,
                     prep: &cpu::Prepared,
                     j: &super::pairs::PairJob,
                     known: Option<&super::known::Known>| {
        let (t, st) = match method {
            super::CpuMethod::Blocks => super::block::eval_pair_known(
                s,
                prep,
                j,
                cap,
                known,
                &indicatif::ProgressBar::hidden(),
            ),
            super::CpuMethod::PerConfig => (
                cpu::eval_pair_per_config(s, prep, j, cap),
                BlockStats::default(),
            ),
        };
        let mut sum = stats.get();
        sum.merge(&st);
        stats.set(sum);
        (t, st.known_configs)
    };
    let prep = cpu::Prepared::for_build(scene, opts.clearance);
    let fixed_jobs: Vec<_> = super::jobs_for(scene, opts)
        .into_iter()
        .filter(|j| !j.joints.contains(&0))
        .collect();
    let rank = move |s: &Scene, prep: &cpu::Prepared, jobs: &[super::pairs::PairJob]| match skip {
        true => super::known::probe_rank(s, prep, jobs),
        false => Vec::new(),
    };
    let fixed_rank = rank(scene, &prep, &fixed_jobs);
    let Ok(fixed) =
        super::known::eval_tables_merged(scene, &fixed_jobs, &[], skip, &fixed_rank, |j, k| {
            Ok::<_, std::convert::Infallible>(eval(scene, &prep, j, k))
        });
    drop(prep);
    move |sub: &Scene, o: &BuildOptions| {
        let t0 = Instant::now();
        let prep = cpu::Prepared::for_build(sub, o.clearance);
        let jobs: Vec<_> = super::jobs_for(sub, o)
            .into_iter()
            .filter(|j| j.joints.contains(&0))
            .collect();
        let r = rank(sub, &prep, &jobs);
        let mut merged =
            super::known::eval_tables_merged(sub, &jobs, &fixed.tables, skip, &r, |j, k| {
                Ok(eval(sub, &prep, j, k))
            })?;
        drop(prep); // before the fold

        // The slab's pairs and then the fixed ones, as the tables were listed before slabs
        // merged them (their joint sets differ: the slab's have the first joint).
        merged.tables.extend(fixed.tables.iter().cloned());
        if let (Some(a), Some(f)) = (merged.always.as_mut(), fixed.always.as_ref()) {
            a.extend(f.iter().copied());
        }
        Ok(super::finish(sub, merged, cap, t0, "cpu", None, o.progress))
    }
}
