//! The `reference` backend: thesis Algorithm 2.1 (ObtainConfSpace) and 2.2 (CheckCollision)
//! with Functions 2.1 CheckLap, 2.2 RemovePoints and 2.3 FindDistance, in f64. Slow on
//! purpose: it is the oracle the fast backends are tested against.
//!
//! One deliberate fix: CheckLap as written intersects the clouds' exact AABBs, so two clouds
//! whose boxes are separated by a gap smaller than δ are never compared although a pair may
//! be within δ (Eq. 2.16). Here both boxes are inflated by the threshold before intersecting;
//! a pair within the threshold always lies inside the inflated intersection box.

use std::time::Instant;

use rayon::prelude::*;

use super::cpu::code_of_distance;
use super::pairs::PairJob;
use super::{BuildOptions, BuildOutput, PairTable, CODE_DEEP};
use crate::cspace::Grid;
use crate::math::{DIso, DVec3};
use crate::scene::Scene;

/// Axis-aligned box, `[min, max]` per coordinate.
#[derive(Clone, Copy, Debug)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

fn aabb(pc: &[DVec3]) -> Aabb {
    let mut b = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };
    for p in pc {
        b.min = b.min.min(*p);
        b.max = b.max.max(*p);
    }
    b
}

/// Function 2.1 CheckLap, boxes inflated by `m` (see module doc): `(Lap, IB)`.
pub fn check_lap(pc1: &[DVec3], pc2: &[DVec3], m: f64) -> (bool, Aabb) {
    let (b1, b2) = (aabb(pc1), aabb(pc2));
    let mut ib = Aabb {
        min: DVec3::ZERO,
        max: DVec3::ZERO,
    };
    let mut lap = true;
    for i in 0..3 {
        // Lines 2–6 and 7–11: the larger minimum and the smaller maximum.
        ib.min[i] = (b1.min[i] - m).max(b2.min[i] - m);
        ib.max[i] = (b1.max[i] + m).min(b2.max[i] + m);
        // Lines 13–17.
        lap &= ib.min[i] <= ib.max[i];
    }
    (lap, ib)
}

/// Function 2.2 RemovePoints: the points of `pc` inside `ib`.
pub fn remove_points(pc: &[DVec3], ib: &Aabb) -> Vec<DVec3> {
    pc.iter()
        .filter(|p| (0..3).all(|i| p[i] >= ib.min[i] && p[i] <= ib.max[i]))
        .copied()
        .collect()
}

/// Function 2.3 FindDistance, reduced to its minimum (the g×h matrix is never stored).
pub fn find_distance_min(pc1: &[DVec3], pc2: &[DVec3]) -> f64 {
    let mut best = f64::INFINITY;
    for p in pc1 {
        for q in pc2 {
            best = best.min((*p - *q).length_squared());
        }
    }
    best.sqrt()
}

/// Per-scene data: rotation tables.
pub struct RefPrep {
    tables: Vec<Vec<DIso>>,
}

impl RefPrep {
    pub fn new(scene: &Scene) -> RefPrep {
        RefPrep {
            tables: scene.joints.iter().map(|j| j.table_f64()).collect(),
        }
    }
}

/// CheckCollision (Alg. 2.2) for one configuration `idx` (full-grid indices), over `jobs`.
/// Returns the code bits and the minimum distance over pairs (∞ when no box overlapped).
/// With `cap`, boxes are inflated by the cap so the minimum is exact up to it.
pub fn eval_config(
    scene: &Scene,
    prep: &RefPrep,
    jobs: &[PairJob],
    idx: &[usize],
    cap: Option<f64>,
) -> (u8, f64) {
    eval_with(scene, jobs, cap, |j| prep.tables[j][idx[j]])
}

/// CheckCollision at arbitrary joint angles [deg] (off the grid too), e.g. to check that the
/// motion between two certified cells is free.
pub fn eval_angles(scene: &Scene, jobs: &[PairJob], angles: &[f64], cap: Option<f64>) -> (u8, f64) {
    eval_with(scene, jobs, cap, |j| {
        scene.joints[j].rotation_f64(angles[j])
    })
}

fn eval_with(
    scene: &Scene,
    jobs: &[PairJob],
    cap: Option<f64>,
    rot: impl Fn(usize) -> DIso,
) -> (u8, f64) {
    // Alg. 2.1 line 5: update the moving clouds at this configuration.
    let mut world: Vec<Option<Vec<DVec3>>> = vec![None; scene.bodies.len()];
    let mut cloud = |b: usize| -> Vec<DVec3> {
        if world[b].is_none() {
            let mut t = DIso::IDENTITY;
            for j in scene.chain(b) {
                t *= rot(j);
            }
            world[b] = Some(
                scene.bodies[b]
                    .points
                    .iter()
                    .map(|p| t.transform_point3(p.as_dvec3()))
                    .collect(),
            );
        }
        world[b].clone().unwrap()
    };
    let mut code = 0u8;
    let mut min = f64::INFINITY;
    for job in jobs {
        let (a, b) = (cloud(job.a), cloud(job.b));
        let thr = job.thr as f64;
        let m = cap.map_or(thr, |c| c.max(thr)) + 2.0 * super::query::BAND_MM as f64;
        let (lap, ib) = check_lap(&a, &b, m);
        if !lap {
            continue;
        }
        let d = find_distance_min(&remove_points(&a, &ib), &remove_points(&b, &ib));
        if d.is_finite() {
            code |= code_of_distance(d as f32, job.thr);
            min = min.min(d);
        }
        // Alg. 2.2 line 10: return at the first collision (when nothing else is needed).
        if cap.is_none() && code & CODE_DEEP != 0 {
            break;
        }
    }
    (code, min)
}

/// Evaluate configurations by linear full-grid index (all cores).
pub fn eval_many(
    scene: &Scene,
    jobs: &[PairJob],
    configs: &[usize],
    cap: Option<f64>,
) -> Vec<(u8, f64)> {
    let prep = RefPrep::new(scene);
    let g = Grid::new(scene.axes());
    configs
        .par_iter()
        .map(|&i| eval_config(scene, &prep, jobs, &g.unindex(i), cap))
        .collect()
}

/// Build the whole C-space with Alg. 2.1's loop (every configuration).
pub fn build_reference(scene: &Scene, opts: &BuildOptions) -> BuildOutput {
    let t0 = Instant::now();
    let jobs = super::jobs_for(scene, opts);
    let g = Grid::new(scene.axes());
    let cap = opts.clearance.then_some(scene.clearance_cap);
    let pb = crate::progress::bar_if(opts.progress, g.len() as u64, "reference");
    let prep = RefPrep::new(scene);
    let res: Vec<(u8, f64)> = (0..g.len())
        .into_par_iter()
        .map(|i| {
            let r = eval_config(scene, &prep, &jobs, &g.unindex(i), cap);
            if i % 256 == 0 {
                pb.inc(256);
            }
            r
        })
        .collect();
    pb.finish_and_clear();
    let codes: Vec<u8> = res.iter().map(|r| r.0).collect();
    let clearance = cap.map(|c| res.iter().map(|r| r.1.min(c) as f32).collect());
    let all: Vec<usize> = (0..scene.joints.len()).collect();
    let table = PairTable {
        joints: all,
        codes,
        clearance,
        // Every pair at once: the reference knows no single pair's table.
        pair: None,
    };
    super::finish(
        scene,
        super::known::Merged::of(vec![table]),
        cap.map(|c| c as f32),
        t0,
        "reference",
        None,
        opts.progress,
    )
}
