//! The configuration check (contract §8, first form): at random grid configurations, the exact
//! surface distance of every checked pair against the file's bit, through the two implications
//! the sampling guarantees (contract §1):
//!
//! 1. bit 1 ⇒ some pair's surface distance ≤ its threshold (δ; plus both cell margins in a
//!    `certified` file): the samples lie on the surfaces, so surfaces are never farther apart
//!    than samples.
//! 2. surface distance ≤ δ − √3/2·d_m ⇒ bit 1: every surface point is within √3/4·d_m of a
//!    sample (thesis Eq. 2.17), so such surfaces have a sample pair within δ. For a certified
//!    file the same holds anywhere inside a free cell, so free cells are also checked at
//!    random points inside them.
//!
//! Between the two (`δ − √3/2·d_m < d ≤ δ`) neither decides: that is the `band`. Both are
//! tested with [`TOL_MM`] of slack for the build's f32 points.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde_json::{json, Value};

use super::{sampling_gap, Model, TOL_MM};
use crate::cspace::{CSpaceFile, Grid};
use crate::engine::certify;
use crate::error::Result;
use crate::math::DVec3;

/// How many configurations to check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Count {
    N(u64),
    All,
}

/// What to check.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    pub count: Count,
    pub seed: u64,
    /// Random points per free cell of a `certified` file.
    pub cell_points: usize,
    pub progress: bool,
}

/// Worst configurations kept.
pub const WORST: usize = 10;

/// How far above its threshold [mm] a pair distance is still resolved exactly (farther pairs
/// only need to be known to be farther).
fn resolve(gap: f64) -> f64 {
    gap + 1.0
}

/// The verdict on one configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Agree,
    Band,
    FalseCollision,
    MissedCollision,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Agree => "agree",
            Verdict::Band => "band",
            Verdict::FalseCollision => "false_collision",
            Verdict::MissedCollision => "missed_collision",
        }
    }
}

/// One checked configuration (or cell point) with its score: how close it came to violating
/// an implication [mm] (> 0 violates, up to [`TOL_MM`]).
#[derive(Clone, Debug)]
struct Outcome {
    index: usize,
    /// Where it was checked [deg]: the grid configuration, or a point inside its cell.
    angles: Vec<f64>,
    in_cell: bool,
    bit: bool,
    verdict: Verdict,
    score: f64,
}

#[derive(Default)]
struct Tally {
    samples: u64,
    agree: u64,
    band: u64,
    false_collision: u64,
    missed_collision: u64,
    cell_points: u64,
    worst: Vec<Outcome>,
}

fn keep_worst(w: &mut Vec<Outcome>) {
    w.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.index.cmp(&b.index)));
    w.truncate(WORST);
}

impl Tally {
    fn merge(mut self, o: Tally) -> Tally {
        self.samples += o.samples;
        self.agree += o.agree;
        self.band += o.band;
        self.false_collision += o.false_collision;
        self.missed_collision += o.missed_collision;
        self.cell_points += o.cell_points;
        self.worst.extend(o.worst);
        keep_worst(&mut self.worst);
        self
    }
}

/// The finished check.
#[derive(Clone, Debug)]
pub struct Report {
    pub samples: u64,
    pub agree: u64,
    pub band: u64,
    pub false_collision: u64,
    pub missed_collision: u64,
    /// Cell points checked (certified files).
    pub cell_points: u64,
    /// Up to [`WORST`] entries, worst first (JSON objects, see [`Report::to_json`]).
    pub worst: Vec<Value>,
    pub seconds: f64,
}

impl Report {
    /// Violations of either implication.
    pub fn violations(&self) -> u64 {
        self.false_collision + self.missed_collision
    }

    /// Contract §8 JSON.
    pub fn to_json(&self) -> Value {
        json!({
            "samples": self.samples,
            "agree": self.agree,
            "band": self.band,
            "violations": {
                "false_collision": self.false_collision,
                "missed_collision": self.missed_collision,
            },
            "cell_points": self.cell_points,
            "worst": self.worst,
            "seconds": self.seconds,
        })
    }
}

/// Per-pair thresholds of bit 1: δ, plus both cell margins when certified (as the build).
fn thresholds(model: &Model, delta: f64, certified: bool) -> Vec<f64> {
    let m = certified.then(|| certify::margins(&model.scene));
    model
        .scene
        .pairs
        .iter()
        .map(|&(a, b)| delta + m.as_ref().map_or(0.0, |m| m[a] + m[b]))
        .collect()
}

/// `min_p (d_p − offset_p)` over the checked pairs at `angles`, exact below `cap`, and the
/// pair that attains it. Pairs are tried nearest capsule first so the bound tightens early.
fn min_key(model: &Model, angles: &[f64], offset: &[f64], cap: f64) -> (f64, Option<usize>) {
    let poses = model.poses(angles);
    let mut order: Vec<(f64, usize)> = model
        .scene
        .pairs
        .iter()
        .enumerate()
        .map(|(p, &(a, b))| (model.capsule_bound(a, b, &poses) - offset[p], p))
        .filter(|&(lb, _)| lb < cap)
        .collect();
    order.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut best = cap;
    let mut arg = None;
    for (lb, p) in order {
        if lb >= best {
            break;
        }
        let (a, b) = model.scene.pairs[p];
        let d = model.distance(a, b, &poses, best + offset[p]) - offset[p];
        if d < best {
            best = d;
            arg = Some(p);
        }
    }
    (best, arg)
}

/// Check a file against the surfaces. `file`'s axes must be `model.scene`'s joints
/// (see [`Model::scene_for_file`]).
pub fn check(model: &Model, file: &CSpaceFile, opts: &Options) -> Result<Report> {
    let t0 = Instant::now();
    let grid = file.grid();
    let len = grid.len() as u64;
    let delta = file.header.safe_distance;
    let gap = sampling_gap(file.header.point_spacing);
    let certified = file.header.certified;
    let thr = thresholds(model, delta, certified);
    let plain = vec![delta; thr.len()];
    let cap = resolve(gap);
    let indices: Option<Vec<usize>> = match opts.count {
        Count::N(n) if n < len => {
            crate::resources::check_memory(
                &format!("--samples {n}"),
                crate::resources::estimate(n, 16.0, 0),
            )?;
            let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
            let mut v = rand::seq::index::sample(&mut rng, len as usize, n as usize).into_vec();
            v.sort_unstable();
            Some(v)
        }
        _ => None,
    };
    let total = indices.as_ref().map_or(len, |v| v.len() as u64);
    let pb = crate::progress::bar_if(opts.progress, total, "configs");
    let one = |i: usize| -> Tally {
        let t = check_one(model, file, &grid, i, &thr, &plain, gap, cap, opts);
        pb.inc(1);
        t
    };
    let tally = match &indices {
        Some(v) => v
            .par_iter()
            .fold(Tally::default, |acc, &i| acc.merge(one(i)))
            .reduce(Tally::default, Tally::merge),
        None => (0..len as usize)
            .into_par_iter()
            .fold(Tally::default, |acc, i| acc.merge(one(i)))
            .reduce(Tally::default, Tally::merge),
    };
    pb.finish_and_clear();
    let worst = tally
        .worst
        .iter()
        .map(|o| describe(model, file, &grid, o, &thr, delta))
        .collect();
    Ok(Report {
        samples: tally.samples,
        agree: tally.agree,
        band: tally.band,
        false_collision: tally.false_collision,
        missed_collision: tally.missed_collision,
        cell_points: tally.cell_points,
        worst,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

#[allow(clippy::too_many_arguments)]
fn check_one(
    model: &Model,
    file: &CSpaceFile,
    grid: &Grid,
    i: usize,
    thr: &[f64],
    plain: &[f64],
    gap: f64,
    cap: f64,
    opts: &Options,
) -> Tally {
    let idx = grid.unindex(i);
    let angles = grid.angles(&idx);
    let bit = file.occupancy.get(i);
    let mut t = Tally {
        samples: 1,
        ..Tally::default()
    };
    let (verdict, score) = if bit {
        let (k, _) = min_key(model, &angles, thr, cap);
        let v = if k > TOL_MM {
            Verdict::FalseCollision
        } else if k > -gap {
            Verdict::Band
        } else {
            Verdict::Agree
        };
        (v, k)
    } else {
        let (k, _) = min_key(model, &angles, plain, cap);
        let v = if k <= -gap - TOL_MM {
            Verdict::MissedCollision
        } else if k <= 0.0 {
            Verdict::Band
        } else {
            Verdict::Agree
        };
        (v, -gap - k)
    };
    let mut worst = Outcome {
        index: i,
        angles: angles.clone(),
        in_cell: false,
        bit,
        verdict,
        score,
    };
    let mut verdict = verdict;
    if file.header.certified && !bit && opts.cell_points > 0 {
        // Free cell: anywhere within ±step/2 (inside the range of a non-wrap axis).
        let mut rng =
            ChaCha8Rng::seed_from_u64(opts.seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        for _ in 0..opts.cell_points {
            let at: Vec<f64> = grid
                .axes
                .iter()
                .zip(&angles)
                .map(|(ax, &a)| {
                    let x = a + ax.step * (rng.random::<f64>() - 0.5);
                    if ax.wrap {
                        x
                    } else {
                        x.clamp(ax.min, ax.max())
                    }
                })
                .collect();
            let (k, _) = min_key(model, &at, plain, cap);
            t.cell_points += 1;
            let s = -gap - k;
            if k <= -gap - TOL_MM {
                verdict = Verdict::MissedCollision;
            }
            if s > worst.score {
                worst = Outcome {
                    angles: at,
                    in_cell: true,
                    score: s,
                    verdict: if k <= -gap - TOL_MM {
                        Verdict::MissedCollision
                    } else {
                        worst.verdict
                    },
                    ..worst
                };
            }
        }
    }
    match verdict {
        Verdict::Agree => t.agree = 1,
        Verdict::Band => t.band = 1,
        Verdict::FalseCollision => t.false_collision = 1,
        Verdict::MissedCollision => t.missed_collision = 1,
    }
    t.worst.push(worst);
    t
}

/// A worst entry with its distances resolved without a cap: the surface distance of the
/// deciding pair, and the smallest distance over that pair's sample points (the build's view).
fn describe(
    model: &Model,
    file: &CSpaceFile,
    grid: &Grid,
    o: &Outcome,
    thr: &[f64],
    delta: f64,
) -> Value {
    let offset: Vec<f64> = if o.bit {
        thr.to_vec()
    } else {
        vec![delta; thr.len()]
    };
    let (k, p) = min_key(model, &o.angles, &offset, f64::INFINITY);
    let (pair, points_mm, surface_mm, thr_mm) = match p {
        Some(p) => {
            let (a, b) = model.scene.pairs[p];
            let poses = model.poses(&o.angles);
            let violation = matches!(
                o.verdict,
                Verdict::FalseCollision | Verdict::MissedCollision
            );
            let pa: Vec<DVec3> = model.scene.bodies[a]
                .points
                .iter()
                .filter(|_| violation)
                .map(|q| poses[a].transform_point3(q.as_dvec3()))
                .collect();
            // Brute force over the samples: only for violations (worst entries are few).
            let pts = violation.then(|| {
                model.scene.bodies[b]
                    .points
                    .par_iter()
                    .map(|q| {
                        let q = poses[b].transform_point3(q.as_dvec3());
                        pa.iter()
                            .map(|x| (*x - q).length_squared())
                            .fold(f64::INFINITY, f64::min)
                    })
                    .reduce(|| f64::INFINITY, f64::min)
                    .sqrt()
            });
            (
                Value::from(model.pair_names(a, b).to_vec()),
                Value::from(pts),
                Value::from(k + offset[p]),
                Value::from(offset[p]),
            )
        }
        None => (Value::Null, Value::Null, Value::Null, Value::Null),
    };
    let idx = grid.unindex(o.index);
    json!({
        "verdict": o.verdict.name(),
        "index": idx,
        "angles": grid.angles(&idx),
        "checked_at": o.angles,
        "in_cell": o.in_cell,
        "bit": o.bit as u8,
        "pair": pair,
        "surface_mm": surface_mm,
        "points_mm": points_mm,
        "threshold_mm": thr_mm,
        "clearance_mm": file.clearance_at(o.index),
        "score_mm": o.score,
    })
}
