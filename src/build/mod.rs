//! Build backends (thesis ch. 2): `reference` (Alg. 2.1/2.2 as written, the oracle), `cpu`
//! (pair decomposition + sphere trees + all cores), `gpu` (WGSL kernels, issue 3).
//! All give the same bits except configurations whose distance lies within
//! [`query::BAND_MM`] of δ.

pub mod capsule;
pub mod certify;
pub mod combine;
pub mod cross_check;
pub mod cpu;
pub mod pairs;
pub mod query;
pub mod reference;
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
}

/// Bytes a build holds at its peak: the full code table and the largest pair table (1 byte a
/// configuration each), the packed bits, and with clearance two f32 tables and the f16 output.
pub fn memory_needed(scene: &Scene, opts: &BuildOptions) -> u64 {
    let n: u64 = scene.axes().iter().map(|a| a.count as u64).product();
    let per = if opts.clearance {
        2.0 + 0.125 + 10.0
    } else {
        2.125
    };
    (n as f64 * per) as u64 + (64 << 20)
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

/// Build with the `cpu` backend.
pub fn build_cpu(scene: &Scene, opts: &BuildOptions) -> BuildOutput {
    let t0 = Instant::now();
    let prep = cpu::Prepared::new(scene);
    let jobs = jobs_for(scene, opts);
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let pb = crate::cli::progress(
        jobs.iter().map(|j| j.grid(scene).len() as u64).sum(),
        "pairs",
    );
    if !opts.progress {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let tables: Vec<PairTable> = jobs
        .iter()
        .map(|j| {
            let t1 = Instant::now();
            let before = pb.position();
            let t = cpu::eval_pair_progress(scene, &prep, j, cap, &pb);
            pb.set_position(before + t.codes.len() as u64);
            if trace() {
                eprintln!(
                    "trace: pair {}-{} on {} configs: {:.3} s",
                    scene.bodies[j.a].name,
                    scene.bodies[j.b].name,
                    t.codes.len(),
                    t1.elapsed().as_secs_f64()
                );
            }
            t
        })
        .collect();
    pb.finish_and_clear();
    finish(scene, tables, cap, t0, "cpu", None)
}

/// `CONFMAP_TRACE=1` prints per-stage timings on stderr.
pub fn trace() -> bool {
    std::env::var_os("CONFMAP_TRACE").is_some_and(|v| v != "0")
}

/// Fold pair tables and pack the result.
pub fn finish(
    scene: &Scene,
    tables: Vec<PairTable>,
    cap: Option<f32>,
    t0: Instant,
    backend: &'static str,
    adapter: Option<serde_json::Value>,
) -> BuildOutput {
    let all: Vec<usize> = (0..scene.joints.len()).collect();
    let t1 = Instant::now();
    let full = combine::fold(scene, tables, &all, cap);
    if trace() {
        eprintln!("trace: fold {:.3} s", t1.elapsed().as_secs_f64());
    }
    let (occupancy, band) = pack_codes(&full.codes);
    let clearance = full.clearance.map(|c| {
        let cap = cap.unwrap_or(f32::INFINITY);
        c.par_iter().map(|&d| f16::from_f32(d.min(cap))).collect()
    });
    BuildOutput {
        occupancy,
        clearance,
        band,
        seconds: t0.elapsed().as_secs_f64(),
        backend,
        adapter,
    }
}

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
