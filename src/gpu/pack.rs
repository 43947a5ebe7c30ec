//! What the kernels read: the scene's sphere trees packed into one node and one point buffer,
//! and per checked pair a `PairPlan` (the pair decomposition of `engine::pairs`, with the chain
//! poses composed on the CPU in f64 exactly as the `cpu` backend does).
//!
//! Chains that share joints share a prefix (both are paths from the world): `T = pb⁻¹ · pa`
//! does not depend on the prefix, so the pair table lives on the remaining joints only and
//! `combine::fold` broadcasts it over the shared ones.

use crate::engine::cpu::Prepared;
use crate::engine::pairs::{embed_offsets, PairJob};
use crate::engine::query::BAND_MM;
use crate::engine::sphere_tree::Node;
use crate::math::Iso;
use crate::scene::Scene;

use super::structs::{GpuPose, PairParams, CULL_BLOCK, CULL_SUB};

/// All bodies' trees, concatenated; node links and leaf ranges stay body-local.
pub struct ScenePack {
    pub nodes: Vec<Node>,
    pub points: Vec<[f32; 4]>,
    pub node_offset: Vec<u32>,
    pub point_offset: Vec<u32>,
}

impl ScenePack {
    pub fn new(prep: &Prepared) -> ScenePack {
        let mut p = ScenePack {
            nodes: Vec::new(),
            points: Vec::new(),
            node_offset: Vec::new(),
            point_offset: Vec::new(),
        };
        for t in &prep.trees {
            p.node_offset.push(p.nodes.len() as u32);
            p.point_offset.push(p.points.len() as u32);
            p.nodes.extend_from_slice(&t.nodes);
            p.points
                .extend(t.points.iter().map(|q| [q.x, q.y, q.z, 0.0]));
        }
        p
    }
}

/// One checked pair, ready for the `pair_query` kernel.
pub struct PairPlan {
    pub a: usize,
    pub b: usize,
    /// Joints of the table the kernel fills (sorted): both chains minus their shared prefix.
    pub joints: Vec<usize>,
    /// Poses: chain A (`na`), then chain B (`nb`), then B's inverses (`nb`).
    pub poses: Vec<GpuPose>,
    pub na: usize,
    pub nb: usize,
    /// Where configuration `(ia, ib)` goes in the table over `joints`; `None` when it is
    /// `ia * nb + ib` (A's joints all before B's).
    pub scatter: Option<(Vec<usize>, Vec<usize>)>,
    /// Stage `cull`'s inputs (`shaders/cull.wgsl`): per pose of A then B, the world root
    /// centre with the root radius in `w`, and the world capsule end points; then per B-block
    /// of `CULL_BLOCK` columns its representative root centre with root radius plus spread,
    /// and its representative capsule with the capsule spread in `w`. See [`cull_data`].
    pub cull: Vec<[f32; 4]>,
    /// Everything but the tile fields (`start`, `len`, `row_pitch`, `row0`).
    pub params: PairParams,
}

/// Stage `cull`'s inputs for chains A (poses `pa`) and B (`pb`): the world points the `cpu`
/// backend's culls use (`cpu::eval_pair`: `transform_point3a` of the root centre, capsule
/// end points by `Capsule::transformed`), identical f32 values, and per B-block of
/// `CULL_BLOCK` consecutive columns, then per sub-block of `CULL_SUB` of them, the middle
/// pose's points with the block's spread: the
/// largest distance [mm] of any pose's root centre (capsule end point) from the middle one's,
/// in f64 from those f32 values, rounded up by 1e-6 relative plus 1e-3 mm so the f32 sums of
/// `cull.wgsl` never shrink a bound.
pub fn cull_data(prep: &Prepared, a: usize, b: usize, pa: &[Iso], pb: &[Iso]) -> Vec<[f32; 4]> {
    use crate::math::Vec3A;
    let per_block = 3 * (1 + CULL_BLOCK / CULL_SUB);
    let mut out =
        Vec::with_capacity(3 * (pa.len() + pb.len()) + per_block * pb.len().div_ceil(CULL_BLOCK));
    let world = |body: usize, t: &Iso| {
        let root = prep.trees[body].root();
        let c = t.transform_point3a(Vec3A::from_array(root.center));
        let (p0, p1) = prep.capsules[body].transformed(t);
        (c, root.radius, p0, p1)
    };
    let v4 = |v: Vec3A, w: f32| [v.x, v.y, v.z, w];
    for (body, poses) in [(a, pa), (b, pb)] {
        for t in poses {
            let (c, r, p0, p1) = world(body, t);
            out.extend([v4(c, r), v4(p0, 0.0), v4(p1, 0.0)]);
        }
    }
    let wb: Vec<_> = pb.iter().map(|t| world(b, t)).collect();
    // Largest distance of `pts` from `rep`, rounded up (see above).
    let spread = |pts: &mut dyn Iterator<Item = Vec3A>, rep: Vec3A| {
        let s = pts
            .map(|p| (p.as_dvec3() - rep.as_dvec3()).length())
            .fold(0.0, f64::max);
        (s * (1.0 + 1e-6) + 1e-6 * rep.as_dvec3().length() + 1e-3) as f32
    };
    // A block's (or sub-block's) representative points and spreads, padded to
    // CULL_BLOCK / CULL_SUB sub-blocks per block (a short last block repeats its last
    // sub-block; the kernel never reads past the columns it has).
    let bound = |blk: &[(Vec3A, f32, Vec3A, Vec3A)]| {
        let (c, r, p0, p1) = blk[blk.len() / 2];
        let s_sphere = spread(&mut blk.iter().map(|w| w.0), c);
        let s_capsule =
            spread(&mut blk.iter().map(|w| w.2), p0).max(spread(&mut blk.iter().map(|w| w.3), p1));
        [v4(c, r + s_sphere), v4(p0, s_capsule), v4(p1, 0.0)]
    };
    for blk in wb.chunks(CULL_BLOCK) {
        out.extend(bound(blk));
        let subs: Vec<_> = blk.chunks(CULL_SUB).collect();
        for k in 0..CULL_BLOCK / CULL_SUB {
            out.extend(bound(subs[k.min(subs.len() - 1)]));
        }
    }
    out
}

impl PairPlan {
    pub fn new(
        scene: &Scene,
        prep: &Prepared,
        pack: &ScenePack,
        job: &PairJob,
        cap: Option<f32>,
    ) -> PairPlan {
        let (ca, cb) = (scene.chain(job.a), scene.chain(job.b));
        let sa: Vec<usize> = ca.iter().copied().filter(|j| !cb.contains(j)).collect();
        let sb: Vec<usize> = cb.iter().copied().filter(|j| !ca.contains(j)).collect();
        let mut joints: Vec<usize> = sa.iter().chain(&sb).copied().collect();
        joints.sort();
        let pa = prep.chain_poses(scene, &sa);
        let pb = prep.chain_poses(scene, &sb);
        let pb_inv: Vec<Iso> = pb.iter().map(|t| t.inverse()).collect();
        let (na, nb) = (pa.len(), pb.len());
        let poses: Vec<GpuPose> = pa
            .iter()
            .chain(&pb)
            .chain(&pb_inv)
            .map(GpuPose::from_iso)
            .collect();
        let off_a = embed_offsets(scene, &sa, &joints);
        let off_b = embed_offsets(scene, &sb, &joints);
        let contiguous = off_b.iter().enumerate().all(|(i, &o)| o == i)
            && off_a.iter().enumerate().all(|(i, &o)| o == i * nb);
        let thr = job.thr;
        // Same cull radius and search bound as `cpu::eval_pair`.
        let reach = cap.map_or(thr + BAND_MM, |c| c.max(thr + 2.0 * BAND_MM));
        let params = PairParams {
            na: na as u32,
            nb: nb as u32,
            node_a: pack.node_offset[job.a],
            point_a: pack.point_offset[job.a],
            node_b: pack.node_offset[job.b],
            point_b: pack.point_offset[job.b],
            pose_a: 0,
            pose_b: na as u32,
            pose_b_inv: (na + nb) as u32,
            thr,
            cap: cap.unwrap_or(f32::INFINITY),
            reach,
            query_cap: reach,
            cap_a: prep.capsules[job.a],
            cap_b: prep.capsules[job.b],
            ..Default::default()
        };
        PairPlan {
            a: job.a,
            b: job.b,
            joints,
            poses,
            na,
            nb,
            scatter: (!contiguous).then_some((off_a, off_b)),
            cull: cull_data(prep, job.a, job.b, &pa, &pb),
            params: PairParams {
                blocks: nb.div_ceil(CULL_BLOCK) as u32,
                ..params
            },
        }
    }

    /// Configurations of the pair table.
    pub fn len(&self) -> usize {
        self.na * self.nb
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Table index of kernel configuration `k = ia * nb + ib`.
    #[inline]
    pub fn table_index(&self, k: usize) -> usize {
        match &self.scatter {
            None => k,
            Some((oa, ob)) => oa[k / self.nb] + ob[k % self.nb],
        }
    }
}
