//! The `cpu` backend: pair tables on their sub-grids (`pairs`), sphere-tree queries
//! (`query`), all cores (rayon). Exact over the sample points (thesis Eq. 2.16).

use rayon::prelude::*;

use super::capsule::{self, Capsule};
use super::pairs::{embed_offsets, PairJob};
use super::query::{self, Contact, BAND_MM};
use super::sphere_tree::SphereTree;
use super::{PairTable, CODE_BAND, CODE_COLLIDE, CODE_DEEP};
use crate::math::{DIso, Iso, Vec3A};
use crate::scene::Scene;

/// Per-scene data shared by all pair evaluations.
///
/// Everything here lives in a *shifted* world whose origin is the centre of the scene's
/// bounding box (`origin`): distances do not change under a translation, but f32 rounding
/// scales with coordinate magnitude, so a cell exported in plant coordinates (parts metres
/// from the CAD origin) keeps the precision of one modelled at the origin (issue 9).
pub struct Prepared {
    pub trees: Vec<SphereTree>,
    pub capsules: Vec<Capsule>,
    /// Per joint, the rotation `R(θ)` for every grid value (f64), conjugated by the shift:
    /// `Tr(−origin) · R(θ) · Tr(origin)`, so chains compose as before.
    pub tables: Vec<Vec<DIso>>,
    /// World point that became the origin [mm].
    pub origin: crate::math::DVec3,
}

impl Prepared {
    pub fn new(scene: &Scene) -> Prepared {
        Self::with_leaf(scene, super::sphere_tree::LEAF_SIZE)
    }

    /// With sphere-tree leaves of at most `leaf` points (the GPU backend uses its own size).
    pub fn with_leaf(scene: &Scene, leaf: usize) -> Prepared {
        let origin = scene_centre(scene);
        let shifted: Vec<Vec<crate::math::Vec3>> = scene
            .bodies
            .par_iter()
            .map(|b| {
                b.points
                    .iter()
                    .map(|p| (p.as_dvec3() - origin).as_vec3())
                    .collect()
            })
            .collect();
        let (to, back) = (
            DIso::from_translation(-origin),
            DIso::from_translation(origin),
        );
        Prepared {
            trees: shifted
                .par_iter()
                .map(|p| SphereTree::build_with_leaf(p, leaf))
                .collect(),
            capsules: shifted.iter().map(|p| Capsule::fit(p)).collect(),
            tables: scene
                .joints
                .iter()
                .map(|j| j.table_f64().iter().map(|r| to * *r * back).collect())
                .collect(),
            origin,
        }
    }

    /// Poses of a chain over its own sub-grid (row-major over the chain's joints), composed
    /// in f64, stored f32.
    pub fn chain_poses(&self, scene: &Scene, chain: &[usize]) -> Vec<Iso> {
        let g = super::pairs::sub_grid(scene, chain);
        (0..g.len())
            .map(|i| {
                let idx = g.unindex(i);
                let mut t = DIso::IDENTITY;
                for (k, &j) in chain.iter().enumerate() {
                    t *= self.tables[j][idx[k]];
                }
                to_f32(&t)
            })
            .collect()
    }
}

/// Centre of the bounding box of every body's points (f64), the shifted world's origin.
fn scene_centre(scene: &Scene) -> crate::math::DVec3 {
    use crate::math::DVec3;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for b in &scene.bodies {
        for p in &b.points {
            lo = lo.min(p.as_dvec3());
            hi = hi.max(p.as_dvec3());
        }
    }
    if lo.is_finite() && hi.is_finite() {
        (lo + hi) * 0.5
    } else {
        DVec3::ZERO
    }
}

pub fn to_f32(t: &DIso) -> Iso {
    Iso::from_mat3_translation(t.matrix3.as_mat3(), t.translation.as_vec3())
}

/// Classify one relative pose: code bits and clearance.
#[inline]
fn classify(
    ta: &SphereTree,
    tb: &SphereTree,
    t: &Iso,
    slack: f32,
    thr: f32,
    cap: Option<f32>,
    hint: &mut query::Hint,
) -> (u8, f32) {
    match cap {
        None => match query::threshold(ta, tb, t, slack, thr, hint) {
            Contact::Free => (0, f32::INFINITY),
            Contact::Near(d) => (if d <= thr { CODE_COLLIDE } else { 0 } | CODE_BAND, d),
            Contact::Hit => (CODE_COLLIDE | CODE_DEEP, 0.0),
        },
        Some(cap) => {
            let d = query::min_distance(ta, tb, t, slack, cap.max(thr + 2.0 * BAND_MM), hint);
            (code_of_distance(d, thr), d.min(cap))
        }
    }
}

/// Code bits of an exact minimum distance against threshold `thr`.
#[inline]
pub fn code_of_distance(d: f32, thr: f32) -> u8 {
    let mut c = 0;
    if d <= thr {
        c |= CODE_COLLIDE;
    }
    if (d - thr).abs() <= BAND_MM {
        c |= CODE_BAND;
    } else if d < thr {
        c |= CODE_DEEP;
    }
    c
}

/// Evaluate one pair over its sub-grid. `cap`: compute clearance saturated there.
pub fn eval_pair(scene: &Scene, prep: &Prepared, job: &PairJob, cap: Option<f32>) -> PairTable {
    eval_pair_progress(scene, prep, job, cap, &indicatif::ProgressBar::hidden())
}

/// [`eval_pair`], advancing `pb` by the configurations done.
pub fn eval_pair_progress(
    scene: &Scene,
    prep: &Prepared,
    job: &PairJob,
    cap: Option<f32>,
    progress: &indicatif::ProgressBar,
) -> PairTable {
    let (ca, cb) = (scene.chain(job.a), scene.chain(job.b));
    let (ta, tb) = (&prep.trees[job.a], &prep.trees[job.b]);
    let n = job.grid(scene).len();
    let mut codes = vec![0u8; n];
    let mut clr = cap.map(|c| vec![c; n]);
    let thr = job.thr;
    // Cull radius: beyond it the pair is free and saturated.
    let reach = cap.map_or(thr + BAND_MM, |c| c.max(thr + 2.0 * BAND_MM));
    let disjoint = ca.iter().all(|j| !cb.contains(j));
    if disjoint {
        let pa = prep.chain_poses(scene, &ca);
        let pb = prep.chain_poses(scene, &cb);
        let pb_inv: Vec<Iso> = pb.iter().map(|t| t.inverse()).collect();
        let (ra, rb) = (ta.root().radius, tb.root().radius);
        let wa: Vec<Vec3A> = pa
            .iter()
            .map(|t| t.transform_point3a(ta.root().center().into()))
            .collect();
        let wb: Vec<Vec3A> = pb
            .iter()
            .map(|t| t.transform_point3a(tb.root().center().into()))
            .collect();
        let (cap_a, cap_b) = (&prep.capsules[job.a], &prep.capsules[job.b]);
        let sa: Vec<_> = pa.iter().map(|t| cap_a.transformed(t)).collect();
        let sb: Vec<_> = pb.iter().map(|t| cap_b.transformed(t)).collect();
        let off_a = embed_offsets(scene, &ca, &job.joints);
        let off_b = embed_offsets(scene, &cb, &job.joints);
        let nb = pb.len();
        let eval_row = |ia: usize, out_c: &mut [u8], mut out_d: Option<&mut [f32]>| {
            let mut hint = [0u32; 2];
            for ib in 0..nb {
                // Cheapest first: root spheres, then capsules, then the trees.
                if capsule::sphere_lower_bound(wa[ia], ra, wb[ib], rb) > reach
                    || capsule::lower_bound(sa[ia], cap_a.radius, sb[ib], cap_b.radius) > reach
                {
                    continue;
                }
                let t = pb_inv[ib] * pa[ia];
                let slack = query::pose_slack(pa[ia].translation, pb_inv[ib].translation);
                let (c, d) = classify(ta, tb, &t, slack, thr, cap, &mut hint);
                out_c[ib] = c;
                if let Some(o) = out_d.as_deref_mut() {
                    o[ib] = d;
                }
            }
            progress.inc(nb as u64);
        };
        let contiguous = off_b.iter().enumerate().all(|(i, &o)| o == i)
            && off_a.iter().enumerate().all(|(i, &o)| o == i * nb);
        if contiguous {
            match clr.as_mut() {
                Some(cl) => codes
                    .par_chunks_mut(nb)
                    .zip(cl.par_chunks_mut(nb))
                    .enumerate()
                    .for_each(|(ia, (c, d))| eval_row(ia, c, Some(d))),
                None => codes
                    .par_chunks_mut(nb)
                    .enumerate()
                    .for_each(|(ia, c)| eval_row(ia, c, None)),
            }
        } else {
            let rows: Vec<(Vec<u8>, Vec<f32>)> = (0..pa.len())
                .into_par_iter()
                .map(|ia| {
                    let mut c = vec![0u8; nb];
                    let mut d = vec![cap.unwrap_or(0.0); nb];
                    eval_row(ia, &mut c, cap.map(|_| d.as_mut_slice()));
                    (c, d)
                })
                .collect();
            for (ia, (c, d)) in rows.iter().enumerate() {
                for ib in 0..nb {
                    let k = off_a[ia] + off_b[ib];
                    codes[k] = c[ib];
                    if let Some(cl) = clr.as_mut() {
                        cl[k] = d[ib];
                    }
                }
            }
        }
    } else {
        // Chains share joints: compose both poses per configuration.
        let g = job.grid(scene);
        let pose = |idx: &[usize], chain: &[usize]| {
            let mut t = DIso::IDENTITY;
            for &j in chain {
                let k = job.joints.iter().position(|x| *x == j).unwrap();
                t *= prep.tables[j][idx[k]];
            }
            t
        };
        let results: Vec<(u8, f32)> = (0..n)
            .into_par_iter()
            .map_init(
                || [0u32; 2],
                |hint, i| {
                    let idx = g.unindex(i);
                    let t = to_f32(&(pose(&idx, &cb).inverse() * pose(&idx, &ca)));
                    let slack = query::pose_slack(t.translation, Vec3A::ZERO);
                    let (c, d) = classify(ta, tb, &t, slack, thr, cap, hint);
                    (c, cap.map_or(d, |cp| d.min(cp)))
                },
            )
            .collect();
        for (i, (c, d)) in results.into_iter().enumerate() {
            codes[i] = c;
            if let Some(cl) = clr.as_mut() {
                cl[i] = d;
            }
        }
    }
    PairTable {
        joints: job.joints.clone(),
        codes,
        clearance: clr,
    }
}
