//! Shared helpers for the export integration tests: synthetic `.cspace` files and running the
//! real binary.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

use confmap::cspace::{Axis, Bitmap, CSpaceFile};
use half::f16;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Randomized test count: `CONFMAP_TEST_COUNT` or `default`.
pub fn count(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_COUNT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

pub fn axis(name: &str, min: f64, step: f64, count: usize, wrap: bool) -> Axis {
    Axis {
        name: name.into(),
        min,
        step,
        count,
        wrap,
    }
}

/// A synthetic C-space over `axes`: a smooth blob of collisions (so pictures show shapes)
/// plus sprinkled random bits; clearance = distance-like field when `clearance`.
pub fn synthetic(axes: Vec<Axis>, seed: u64, clearance: bool) -> CSpaceFile {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let grid = confmap::cspace::Grid::new(axes.clone());
    let n = grid.len();
    let centres: Vec<Vec<f64>> = (0..3)
        .map(|_| axes.iter().map(|_| rng.random_range(0.0..1.0)).collect())
        .collect();
    let mut occ = Bitmap::new(n);
    let mut clr = Vec::with_capacity(if clearance { n } else { 0 });
    for i in 0..n {
        let idx = grid.unindex(i);
        let mut d = f64::INFINITY;
        for c in &centres {
            let mut s = 0.0;
            for (k, a) in axes.iter().enumerate() {
                let u = (idx[k] as f64 + 0.5) / a.count as f64;
                let mut du = (u - c[k]).abs();
                if a.wrap {
                    du = du.min(1.0 - du);
                }
                s += du * du;
            }
            d = d.min(s.sqrt());
        }
        let mm = (d - 0.22) * 300.0;
        let hit = mm <= 5.0 || rng.random_bool(0.02);
        occ.set(i, hit);
        if clearance {
            let v = if hit {
                mm.clamp(0.0, 5.0)
            } else {
                mm.clamp(5.01, 100.0)
            };
            clr.push(f16::from_f64(v));
        }
    }
    CSpaceFile::new(
        "synthetic",
        "00",
        5.0,
        Some(5.0),
        100.0,
        axes,
        occ,
        clearance.then_some(clr),
    )
}

/// A file with fully random bits (for exact lookup comparisons).
pub fn random_bits(axes: Vec<Axis>, seed: u64, clearance: bool) -> CSpaceFile {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n: usize = axes.iter().map(|a| a.count).product();
    let mut occ = Bitmap::new(n);
    for i in 0..n {
        occ.set(i, rng.random_bool(0.4));
    }
    let clr = clearance.then(|| {
        (0..n)
            .map(|_| f16::from_f32(rng.random_range(0.0f32..100.0)))
            .collect::<Vec<_>>()
    });
    CSpaceFile::new("random", "00", 5.0, Some(5.0), 100.0, axes, occ, clr)
}

/// The thesis' double-turret axes, at a coarse step so tests stay fast.
pub fn double_turret_axes(step: f64) -> Vec<Axis> {
    let t = (360.0 / step).round() as usize;
    let e = (70.0 / step).round() as usize + 1;
    vec![
        axis("t1", 0.0, step, t, true),
        axis("e1", -10.0, step, e, false),
        axis("t2", 0.0, step, t, true),
        axis("e2", -10.0, step, e, false),
    ]
}

/// Write `f` to `dir/name` and return the path.
pub fn write(dir: &Path, name: &str, f: &mut CSpaceFile) -> std::path::PathBuf {
    let p = dir.join(name);
    f.write(&p).expect("write synthetic cspace");
    // Re-read so the file in memory carries the section CRCs.
    p
}

/// Run the real binary with `args` in `cwd`.
pub fn confmap(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_confmap"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("run confmap")
}

/// Assert exit code and return stderr.
pub fn expect_code(o: &Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        o.status.code(),
        Some(code),
        "stderr: {err}\nstdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    err
}

/// All files below `dir` (relative names), sorted.
pub fn files_below(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    fn walk(d: &Path, base: &Path, out: &mut Vec<String>) {
        if let Ok(rd) = std::fs::read_dir(d) {
            for e in rd.flatten() {
                let p = e.path();
                if p.is_dir() {
                    walk(&p, base, out);
                } else {
                    out.push(p.strip_prefix(base).unwrap().display().to_string());
                }
            }
        }
    }
    walk(dir, dir, &mut out);
    out.sort();
    out
}
