//! The path check (contract §8, second form): the smallest surface distance along the
//! straight-line joint motion between consecutive rows of a path, by conservative advancement.
//!
//! Along a move `θ(s) = θ_k + s·Δθ`, `s ∈ [0, 1]`, a point of body A moves at most
//! `B_A = Σ_j reach_{A,j}·|Δθ_j|` (certify.rs's reach bound, radians), so a pair's surface
//! distance changes at most by `B_p = B_A + B_B` per unit `s`. If the pair is at `d` at `s`,
//! it stays above `level` until `s + (d − level)/B_p`. With `m` the smallest distance seen so
//! far and `level = m − ε` (ε = [`EPS_MM`]), the intervals cover the whole move, so the true
//! minimum is at least `m − ε`: the reported minimum is never above the true one by more than
//! ε, and nothing is missed between samples. Every step is at least `ε/(2·B_p)` long (below,
//! `level` is never above `δ − ε/2` when `m > δ`), so each move takes finitely many steps.
//!
//! Pairs are independent given `m`, so (move, pair) tasks run in parallel and share `m` as an
//! atomic minimum (a smaller `m` only lengthens later steps; the argument needs `m` to be at
//! least the final answer, which it always is). A task ends as soon as its pair is provably
//! above `level` for the rest of the move: first from the capsules, then from one exact query
//! capped at `level + B_p·(1 − s)`. Once two surfaces touch (`m = 0`) every task stops.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde_json::{json, Value};

use super::Model;
use crate::error::{Error, Result};

/// Accuracy of the reported minimum [mm] (contract §8).
pub const EPS_MM: f64 = 1e-3;

/// A path: times [s] and absolute joint angles [deg], one per scene joint, per row.
#[derive(Clone, Debug)]
pub struct Rows {
    pub t: Vec<f64>,
    pub angles: Vec<Vec<f64>>,
}

/// Where the minimum is.
#[derive(Clone, Debug)]
pub struct PathReport {
    pub min_clearance_mm: f64,
    pub at_t_s: f64,
    /// Row index of the move's start, and the fraction along it.
    pub at_move: usize,
    pub at_s: f64,
    pub pair: Option<[String; 2]>,
    pub collides: bool,
    pub safe_distance: f64,
    pub moves: usize,
    /// Exact distance queries made.
    pub queries: u64,
    pub seconds: f64,
}

impl PathReport {
    pub fn to_json(&self) -> Value {
        json!({
            "min_clearance_mm": self.min_clearance_mm,
            "at_t_s": self.at_t_s,
            "at_move": self.at_move,
            "at_s": self.at_s,
            "pair": self.pair,
            "collides": self.collides,
            "safe_distance": self.safe_distance,
            "moves": self.moves,
            "queries": self.queries,
            "seconds": self.seconds,
        })
    }
}

/// Axis names of a path CSV's header (after `t_s`), to pick the scene or group it moves.
pub fn csv_axes(path: &Path) -> Result<Vec<String>> {
    let text = crate::input::read_text(path, crate::input::Kind::PathCsv)?;
    let head = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let cols: Vec<String> = head.split(',').map(|c| c.trim().to_string()).collect();
    if cols.first().map(String::as_str) != Some("t_s") {
        return Err(Error::input(format!(
            "{}: line 1: header must start with `t_s`",
            crate::term::shown(&path)
        )));
    }
    Ok(cols[1..].to_vec())
}

/// Rows from times and absolute angles in `names` order (as the planner has them).
pub fn rows_from(
    model: &Model,
    names: &[String],
    t: Vec<f64>,
    angles: &[Vec<f64>],
) -> Result<Rows> {
    let col: Vec<usize> = model
        .scene
        .joints
        .iter()
        .map(|j| {
            names
                .iter()
                .position(|n| *n == j.name)
                .ok_or_else(|| Error::input(format!("the path has no axis for joint `{}`", j.name)))
        })
        .collect::<Result<_>>()?;
    Ok(Rows {
        t,
        angles: angles
            .iter()
            .map(|r| col.iter().map(|&c| r[c]).collect())
            .collect(),
    })
}

/// Read a path CSV (`t_s,<axis names…>`, absolute angles, as `plan -o` writes): columns are
/// matched to `model.scene`'s joints by name (every joint must have one).
pub fn read_csv(model: &Model, path: &Path) -> Result<Rows> {
    let f = crate::term::shown(&path).to_string();
    let text = crate::input::read_text(path, crate::input::Kind::PathCsv)?;
    let bad = |m: String| Error::input(format!("{f}: {m}"));
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, head) = lines.next().ok_or_else(|| bad("empty file".into()))?;
    let cols: Vec<&str> = head.split(',').map(|c| c.trim()).collect();
    if cols.first() != Some(&"t_s") {
        return Err(bad(format!(
            "line 1: header must start with `t_s`, got `{}`",
            cols.first().unwrap_or(&"")
        )));
    }
    let joints = &model.scene.joints;
    let col_of: Vec<usize> = joints
        .iter()
        .map(|j| {
            cols.iter().position(|c| *c == j.name).ok_or_else(|| {
                bad(format!(
                    "line 1: no column for joint `{}` of {} (columns {:?})",
                    j.name,
                    crate::term::shown(&model.scene.path),
                    &cols[1..]
                ))
            })
        })
        .collect::<Result<_>>()?;
    let mut rows = Rows {
        t: vec![],
        angles: vec![],
    };
    for (ln, line) in lines {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| {
                bad(format!(
                    "line {}: expected {} finite numbers",
                    ln + 1,
                    cols.len()
                ))
            })?;
        if v.len() != cols.len() {
            return Err(bad(format!(
                "line {}: {} values, the header has {} columns",
                ln + 1,
                v.len(),
                cols.len()
            )));
        }
        let mut a = Vec::with_capacity(joints.len());
        for (j, &c) in joints.iter().zip(&col_of) {
            let x = v[c];
            let ax = &j.axis;
            if !ax.wrap && (x < ax.min - 1e-6 || x > ax.max() + 1e-6) {
                return Err(bad(format!(
                    "line {}: `{}` = {x} is outside [{}, {}]",
                    ln + 1,
                    j.name,
                    ax.min,
                    ax.max()
                )));
            }
            a.push(x);
        }
        rows.t.push(v[0]);
        rows.angles.push(a);
    }
    if rows.t.is_empty() {
        return Err(bad("no rows".into()));
    }
    Ok(rows)
}

/// `plan --verify SCENE`: the path check of a planned path (grid angles in `grid`'s axis
/// order, times at the plan's speed).
pub fn check_plan(
    scene: &Path,
    grid: &crate::cspace::Grid,
    t: Vec<f64>,
    angles: &[Vec<f64>],
    progress: bool,
) -> Result<PathReport> {
    let scene = crate::scene::Scene::load(scene)?;
    let names: Vec<String> = grid.axes.iter().map(|a| a.name.clone()).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let sub = Model::scene_for_axes(&scene, &refs).map_err(|e| e.context("--verify"))?;
    let model = Model::new(&sub)?;
    let rows = rows_from(&model, &names, t, angles)?;
    Ok(check(&model, &rows, progress))
}

/// Joint motion of move `k` [deg]: wrap axes the short way round.
fn delta(model: &Model, rows: &Rows, k: usize) -> Vec<f64> {
    model
        .scene
        .joints
        .iter()
        .enumerate()
        .map(|(j, jt)| {
            let d = rows.angles[k + 1][j] - rows.angles[k][j];
            if jt.axis.wrap {
                (d + 180.0).rem_euclid(360.0) - 180.0
            } else {
                d
            }
        })
        .collect()
}

fn at(rows: &Rows, dth: &[f64], k: usize, s: f64) -> Vec<f64> {
    rows.angles[k]
        .iter()
        .zip(dth)
        .map(|(a, d)| a + s * d)
        .collect()
}

struct Best {
    d: f64,
    k: usize,
    s: f64,
    pair: Option<(usize, usize)>,
}

/// Smallest surface distance along the whole motion (see the module docs), saturated at the
/// scene's `clearance_cap`.
pub fn check(model: &Model, rows: &Rows, progress: bool) -> PathReport {
    let t0 = Instant::now();
    let delta_mm = model.scene.safe_distance;
    let n = rows.t.len();
    // A good `m` first: the rows themselves. Saturated at the clearance cap, as stored
    // clearances are: far-apart surfaces cost the most to resolve and matter least.
    let cap = model.scene.clearance_cap;
    let at_rows: Vec<(f64, Option<(usize, usize)>)> = (0..n)
        .into_par_iter()
        .map(|k| model.min_distance(&model.poses(&rows.angles[k]), cap))
        .collect();
    let mut best = Best {
        d: f64::INFINITY,
        k: 0,
        s: 0.0,
        pair: None,
    };
    for (k, &(d, p)) in at_rows.iter().enumerate() {
        if d < best.d {
            best = Best {
                d,
                k: k.min(n.saturating_sub(2)),
                s: if k + 1 == n && n > 1 { 1.0 } else { 0.0 },
                pair: p,
            };
        }
    }
    let m = AtomicU64::new(best.d.to_bits()); // d ≥ 0: bit order is value order
    let best = Mutex::new(best);
    let queries = AtomicU64::new(0);
    let pairs = &model.scene.pairs;
    let tasks: Vec<(usize, usize)> = (0..n.saturating_sub(1))
        .flat_map(|k| (0..pairs.len()).map(move |p| (k, p)))
        .collect();
    let pb = crate::progress::bar_if(progress, tasks.len() as u64, "moves×pairs");
    let level = |m: f64| {
        if m > delta_mm {
            (m - EPS_MM).max(delta_mm - EPS_MM / 2.0)
        } else {
            m - EPS_MM
        }
    };
    tasks.par_iter().for_each(|&(k, p)| {
        let (a, b) = pairs[p];
        let dth = delta(model, rows, k);
        let bound = model.displacement_bound(a, &dth) + model.displacement_bound(b, &dth);
        if bound <= 0.0 {
            // The pair does not move relative to itself: the rows settle it.
            pb.inc(1);
            return;
        }
        let mut s = 0.0f64;
        let mut q = 0u64;
        while s < 1.0 {
            let mm = f64::from_bits(m.load(Ordering::Relaxed));
            if mm <= 0.0 {
                break; // surfaces touch: nothing can be smaller, the path collides
            }
            let lev = level(mm);
            let rest = bound * (1.0 - s);
            let poses = model.poses(&at(rows, &dth, k, s));
            let lb = model.capsule_bound(a, b, &poses);
            if lb >= lev + rest {
                break;
            }
            // A capsule step when it covers a good share of what is left, else an exact query.
            let d = if lb - lev >= 0.25 * rest {
                lb
            } else {
                q += 1;
                let lim = lev + rest + 1e-9;
                let d = model.distance(a, b, &poses, lim);
                if d >= lim {
                    break;
                }
                if d < mm {
                    m.fetch_min(d.to_bits(), Ordering::Relaxed);
                    let mut g = best.lock().expect("not poisoned");
                    if d < g.d {
                        *g = Best {
                            d,
                            k,
                            s,
                            pair: Some((a, b)),
                        };
                    }
                }
                d
            };
            let lev = level(f64::from_bits(m.load(Ordering::Relaxed)));
            // d ≥ m > lev (or d = lb > lev): the step is positive, at least ε/(2·B_p).
            s += ((d - lev) / bound).max(EPS_MM / (2.0 * bound));
        }
        queries.fetch_add(q, Ordering::Relaxed);
        pb.inc(1);
    });
    pb.finish_and_clear();
    let g = best.into_inner().expect("not poisoned");
    let at_t_s = if n > 1 {
        rows.t[g.k] + g.s * (rows.t[g.k + 1] - rows.t[g.k])
    } else {
        rows.t[0]
    };
    PathReport {
        min_clearance_mm: g.d,
        at_t_s,
        at_move: g.k,
        at_s: g.s,
        pair: g.pair.map(|(a, b)| model.pair_names(a, b)),
        collides: g.d <= delta_mm,
        safe_distance: delta_mm,
        moves: n.saturating_sub(1),
        queries: queries.into_inner() + n as u64,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

/// Clearance along the path at `per_move` evenly spaced points of every move (for the plot),
/// saturated at the scene's clearance cap: `(t [s], distance [mm])`.
pub fn profile(model: &Model, rows: &Rows, per_move: usize) -> Vec<(f64, f64)> {
    let n = rows.t.len();
    let cap = model.scene.clearance_cap;
    let mut pts: Vec<(usize, usize)> = (0..n.saturating_sub(1))
        .flat_map(|k| (0..per_move).map(move |i| (k, i)))
        .collect();
    pts.push((n - 1, 0));
    pts.par_iter()
        .map(|&(k, i)| {
            if k + 1 == n {
                let d = model.min_distance(&model.poses(&rows.angles[k]), cap).0;
                return (rows.t[k], d);
            }
            let s = i as f64 / per_move as f64;
            let dth = delta(model, rows, k);
            let d = model
                .min_distance(&model.poses(&at(rows, &dth, k, s)), cap)
                .0;
            (rows.t[k] + s * (rows.t[k + 1] - rows.t[k]), d)
        })
        .collect()
}
