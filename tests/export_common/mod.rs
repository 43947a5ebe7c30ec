//! Shared helpers for the export integration tests: synthetic `.cspace` files and running the
//! real binary.
#![allow(clippy::disallowed_methods)]
// tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

use confmap::cspace::{Axis, Bitmap, CSpaceFile};
use half::f16;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Randomized test count: `default` × `CONFMAP_EXPORT_SCALE` (an integer, default 1; CI may
/// raise it, a soak run raises it a lot).
pub fn count(default: usize) -> usize {
    let scale = std::env::var("CONFMAP_EXPORT_SCALE")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(1);
    default * scale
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

/// A toy double-turret scene computed analytically, so sample pictures look like a real
/// C-space (thesis Fig. 2.14 in miniature): two turrets 1.8 m apart, barrels 2.6 m long
/// (radius 60 mm) on pivots 0.95 m high, hulls as boxes, walls, a post and a tower. Clearance is the
/// sampled surface distance over the checked pairs, saturated at 100 mm; collision ≤ 5 mm.
pub fn toy_double_turret(step: f64) -> CSpaceFile {
    let axes = double_turret_axes(step);
    let grid = confmap::cspace::Grid::new(axes.clone());
    type V = [f64; 3];
    let pivots: [V; 2] = [[0.0, 950.0, 0.0], [1800.0, 950.0, 0.0]];
    let hull = |p: V| {
        (
            [p[0] - 600.0, 0.0, p[2] - 600.0],
            [p[0] + 600.0, 900.0, p[2] + 600.0],
        )
    };
    let obstacles = [
        ([-900.0, 0.0, 1500.0], [900.0, 1300.0, 1800.0]), // wall in front of turret 1
        ([1100.0, 0.0, -1900.0], [1400.0, 2400.0, -1600.0]), // post between and behind
        ([3600.0, 0.0, -300.0], [3900.0, 1100.0, 300.0]), // low block right of turret 2
        ([-1700.0, 0.0, -1700.0], [-1300.0, 3000.0, -1300.0]), // tower behind turret 1
        ([2300.0, 0.0, 1900.0], [3300.0, 700.0, 2300.0]), // low wall in front of turret 2
    ];
    let hulls = [hull(pivots[0]), hull(pivots[1])];
    const L: f64 = 2600.0;
    const R: f64 = 60.0;
    const K: usize = 16;
    let dir = |t: f64, e: f64| -> V {
        let (t, e) = (t.to_radians(), e.to_radians());
        [e.cos() * t.cos(), e.sin(), -e.cos() * t.sin()]
    };
    let box_dist = |p: V, b: &(V, V)| -> f64 {
        (0..3)
            .map(|k| (b.0[k] - p[k]).max(0.0).max(p[k] - b.1[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let seg_dist = |p: V, a: V, d: V| -> f64 {
        let w = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
        let u = (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]).clamp(0.0, L); // d is a unit vector
        let q = [
            a[0] + d[0] * u - p[0],
            a[1] + d[1] * u - p[1],
            a[2] + d[2] * u - p[2],
        ];
        (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt()
    };
    let n = grid.len();
    let mut occ = Bitmap::new(n);
    let mut clr = Vec::with_capacity(n);
    for i in 0..n {
        let ang = grid.angles(&grid.unindex(i));
        let d = [dir(ang[0], ang[1]), dir(ang[2], ang[3])];
        let mut best = f64::INFINITY;
        for b in 0..2 {
            let o = 1 - b;
            for s in 0..=2 * K {
                let u = L * s as f64 / (2 * K) as f64;
                let p = [
                    pivots[b][0] + d[b][0] * u,
                    pivots[b][1] + d[b][1] * u,
                    pivots[b][2] + d[b][2] * u,
                ];
                best = best.min(seg_dist(p, pivots[o], d[o]) - 2.0 * R);
                if u < 0.3 * L {
                    continue; // the part near the pivot sits above its own hull
                }
                best = best.min(box_dist(p, &hulls[o]) - R);
                for ob in &obstacles {
                    best = best.min(box_dist(p, ob) - R);
                }
            }
        }
        let c = best.clamp(0.0, 100.0);
        occ.set(i, best <= 5.0);
        clr.push(f16::from_f64(c));
    }
    CSpaceFile::new(
        "toy-double-turret",
        "00",
        5.0,
        Some(5.0),
        100.0,
        axes,
        occ,
        Some(clr),
    )
}

/// Breadth-first shortest 8-connected path on the 2-D section (`h`, `v`) of `f` with the other
/// axes held at `at` (indices), wrap-aware; rows of a `plan -o` CSV (5 °/s).
pub fn bfs_path_csv(
    f: &CSpaceFile,
    h: usize,
    v: usize,
    at: &[usize],
    from: (usize, usize),
    to: (usize, usize),
) -> Option<String> {
    let grid = f.grid();
    let (ah, av) = (&f.header.axes[h], &f.header.axes[v]);
    let id = |a: usize, b: usize| a * av.count + b;
    let free = |a: usize, b: usize| {
        let mut idx = at.to_vec();
        idx[h] = a;
        idx[v] = b;
        !f.occupancy.get(grid.index(&idx))
    };
    let mut prev = vec![usize::MAX; ah.count * av.count];
    let mut q = std::collections::VecDeque::new();
    if !free(from.0, from.1) || !free(to.0, to.1) {
        return None;
    }
    prev[id(from.0, from.1)] = id(from.0, from.1);
    q.push_back(from);
    while let Some((a, b)) = q.pop_front() {
        if (a, b) == to {
            break;
        }
        for da in -1isize..=1 {
            for db in -1isize..=1 {
                let (Some(na), Some(nb)) = (ah.offset(a, da), av.offset(b, db)) else {
                    continue;
                };
                if prev[id(na, nb)] == usize::MAX && free(na, nb) {
                    prev[id(na, nb)] = id(a, b);
                    q.push_back((na, nb));
                }
            }
        }
    }
    if prev[id(to.0, to.1)] == usize::MAX {
        return None;
    }
    let mut cells = vec![id(to.0, to.1)];
    while *cells.last().unwrap() != id(from.0, from.1) {
        cells.push(prev[*cells.last().unwrap()]);
    }
    cells.reverse();
    let names: Vec<&str> = f.header.axes.iter().map(|a| a.name.as_str()).collect();
    let mut out = format!("t_s,{}\n", names.join(","));
    for (k, c) in cells.iter().enumerate() {
        let mut idx = at.to_vec();
        idx[h] = c / av.count;
        idx[v] = c % av.count;
        let ang = grid.angles(&idx);
        let t = k as f64 * ah.step / 5.0;
        out += &format!(
            "{t},{}\n",
            ang.iter()
                .map(|a| a.to_string())
                .collect::<Vec<_>>()
                .join(",")
        );
    }
    Some(out)
}
