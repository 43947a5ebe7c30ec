//! What the kernels read: the scene's sphere trees packed into one node and one point buffer,
//! and per checked pair a `PairPlan` (the pair decomposition of `engine::pairs`, with the chain
//! poses composed on the CPU in f64 exactly as the `cpu` backend does).
//!
//! Chains that share joints share a prefix (both are paths from the world): `T = pb⁻¹ · pa`
//! does not depend on the prefix, so the pair table lives on the remaining joints only and
//! `combine::fold` broadcasts it over the shared ones.

use crate::engine::block::BlockGeometry;
use crate::engine::cpu::Prepared;
use crate::engine::pairs::{embed_offsets, PairJob};
use crate::engine::query::BAND_MM;
use crate::engine::sphere_tree::Node;
use crate::math::Iso;
use crate::scene::Scene;

use super::structs::{GpuPose, PairParams};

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
            // Each node's box half extents as f16 rounded up (never below the f32 box, so the
            // kernels' box bound stays a lower bound), in the node's two spare words.
            p.nodes
                .extend(t.nodes.iter().zip(&t.half).map(|(n, h)| Node {
                    _pad: half_words(h.to_array()),
                    ..*n
                }));
            p.points
                .extend(t.points.iter().map(|q| [q.x, q.y, q.z, 0.0]));
        }
        p
    }
}

/// Half extents `h` as three f16, each the least f16 at or above it (infinite past f16's
/// range: the kernel's `half_up` then reads 3e38, and the box bounds nothing), packed as
/// `[x | y << 16, z]`.
pub fn half_words(h: [f32; 3]) -> [u32; 2] {
    let up = |x: f32| crate::engine::known::f16_up(x).to_bits() as u32;
    [up(h[0]) | up(h[1]) << 16, up(h[2])]
}

/// One checked pair, ready for the `pair_query` kernel.
pub struct PairPlan {
    pub a: usize,
    pub b: usize,
    /// Joints of the table the kernel fills (sorted): both chains minus their shared prefix.
    pub joints: Vec<usize>,
    /// Poses: chain A (`na`), then B's inverses (`nb`); the kernel gets each batch's window
    /// of them (`pair_query::batches`).
    pub poses: Vec<GpuPose>,
    pub na: usize,
    pub nb: usize,
    /// Where configuration `(ia, ib)` goes in the table over `joints`; `None` when it is
    /// `ia * nb + ib` (A's joints all before B's).
    pub scatter: Option<(Vec<usize>, Vec<usize>)>,
    /// The block stage's inputs ([`cull_data`]): per pose of A then B, the world root centre
    /// with the root radius in `w`, and the world capsule end points.
    pub cull: Vec<[f32; 4]>,
    /// The joints of chains A and B the table's kernel index `k = ia·nb + ib` runs over:
    /// A's (row-major in this order) then B's; the first `na_axes` are A's.
    pub axes: Vec<usize>,
    pub na_axes: usize,
    /// The bodies' part capsules (`Prepared::parts`) for the block stage's bound.
    pub parts_a: Vec<crate::engine::capsule::Capsule>,
    pub parts_b: Vec<crate::engine::capsule::Capsule>,
    /// Everything but the batch fields (`start`, `len`, `row_pitch`, `resume`, `budget`).
    pub params: PairParams,
}

/// The bounds' inputs for chains A (poses `pa`) and B (`pb`): per pose of A then B, the world
/// root centre with the root radius in `w`, then the world capsule end points — the points the
/// `cpu` backend's bounds use (`cpu::eval_pair`: `transform_point3a` of the root centre,
/// capsule end points by `Capsule::transformed`), identical f32 values.
pub fn cull_data(prep: &Prepared, a: usize, b: usize, pa: &[Iso], pb: &[Iso]) -> Vec<[f32; 4]> {
    use crate::math::Vec3A;
    let mut out = Vec::with_capacity(3 * (pa.len() + pb.len()));
    let v4 = |v: Vec3A, w: f32| [v.x, v.y, v.z, w];
    for (body, poses) in [(a, pa), (b, pb)] {
        let root = prep.trees[body].root();
        for t in poses {
            let c = t.transform_point3a(Vec3A::from_array(root.center));
            let (p0, p1) = prep.capsules[body].transformed(t);
            out.extend([v4(c, root.radius), v4(p0, 0.0), v4(p1, 0.0)]);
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
        let joints = job.own_joints(scene);
        let pa = prep.chain_poses(scene, &sa);
        let pb = prep.chain_poses(scene, &sb);
        let pb_inv: Vec<Iso> = pb.iter().map(|t| t.inverse()).collect();
        let (na, nb) = (pa.len(), pb.len());
        let poses: Vec<GpuPose> = pa.iter().chain(&pb_inv).map(GpuPose::from_iso).collect();
        drop(pb_inv);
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
            pose_b_inv: na as u32,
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
            axes: sa.iter().chain(&sb).copied().collect(),
            na_axes: sa.len(),
            parts_a: prep.parts[job.a].clone(),
            parts_b: prep.parts[job.b].clone(),
            params,
        }
    }

    /// True when root spheres, capsules or part capsules prove every sample pair of kernel
    /// configuration `k` farther than `level` (the `cpu` backend's `beyond_by_bounds`, on the
    /// same f32 points and poses).
    pub fn far(&self, k: usize, level: f32) -> bool {
        use crate::engine::{capsule, query};
        use crate::math::Vec3A;
        let c = &self.cull;
        let (ia, ib) = (k / self.nb, k % self.nb);
        let (a, b) = (3 * ia, 3 * (self.na + ib));
        let v = |i: usize| Vec3A::new(c[i][0], c[i][1], c[i][2]);
        if capsule::sphere_lower_bound(v(a), c[a][3], v(b), c[b][3]) > level
            || capsule::lower_bound(
                (v(a + 1), v(a + 2)),
                self.params.cap_a.radius,
                (v(b + 1), v(b + 2)),
                self.params.cap_b.radius,
            ) > level
        {
            return true;
        }
        let (pa, pbi) = (self.poses[ia].to_iso(), self.poses[self.na + ib].to_iso());
        let slack = query::pose_slack(pa.translation, pbi.translation);
        capsule::parts_beyond(&self.parts_a, &self.parts_b, &(pbi * pa), slack, level)
    }

    /// The block stage over the whole table at once (`gpu::build` goes in pieces of the first
    /// axis): the sorted survivors and what the blocks did.
    pub fn survivors(
        &self,
        scene: &Scene,
        prep: &Prepared,
        job: &PairJob,
        cap: Option<f32>,
        progress: &indicatif::ProgressBar,
    ) -> (Vec<u32>, crate::engine::block::BlockStats) {
        let geo = self.block_geometry(scene, prep, job);
        let far = |k: usize, level: f32| self.far(k, level);
        let free_at = crate::engine::block::free_level(job.thr, cap);
        let all = 0..usize::MAX;
        crate::engine::block::bound_survivors(
            &geo,
            all,
            free_at,
            &|_| self.params.reach,
            &far,
            progress,
        )
    }

    /// The block stage's geometry over the kernel's axes ([`PairPlan::axes`]): values per
    /// axis, each axis' step of `k`, and the bound's mm per step (`engine::block::weights`).
    pub fn block_geometry(&self, scene: &Scene, prep: &Prepared, job: &PairJob) -> BlockGeometry {
        let w = crate::engine::block::weights(scene, prep, job);
        let na_axes = self.na_axes;
        let dims: Vec<usize> = self
            .axes
            .iter()
            .map(|&j| scene.joints[j].axis.count)
            .collect();
        // Row-major within each chain, A's index times nb.
        let mut strides = vec![0usize; dims.len()];
        let mut s = 1;
        for i in (na_axes..dims.len()).rev() {
            strides[i] = s;
            s *= dims[i];
        }
        let mut s = self.nb;
        for i in (0..na_axes).rev() {
            strides[i] = s;
            s *= dims[i];
        }
        let per_step: Vec<f64> = self
            .axes
            .iter()
            .map(|j| {
                let k = job.joints.iter().position(|x| x == j).expect("chain joint");
                w[k] * scene.joints[*j].axis.step.to_radians()
            })
            .collect();
        let inner = crate::engine::block::next_to_last(scene, prep, job, &per_step, |j| {
            self.axes.iter().position(|x| *x == j)
        });
        BlockGeometry {
            dims,
            strides,
            per_step,
            inner,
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

#[cfg(test)]
mod tests {
    use super::half_words;
    use rand::{Rng, SeedableRng};

    /// `half_up` of `shaders/pair_query.wgsl`, the same integer operations.
    fn half_up(b: u32) -> f32 {
        let e = (b >> 10) & 0x1f;
        let v = f32::from_bits(((e + 112) << 23) | ((b & 0x3ff) << 13));
        if e == 31 {
            3.0e38
        } else {
            v
        }
    }

    /// The kernel reads every half extent back at or above its f32 value, and within f16's
    /// rounding of it in f16's normal range.
    #[test]
    fn half_extents_read_back_never_below() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(43);
        let mut xs = vec![
            0.0f32, 1e-9, 6.0e-5, 6.2e-5, 0.5, 1.0, 65504.0, 65505.0, 7e4, 1e7,
        ];
        xs.extend((0..100_000).map(|_| 10f32.powf(rng.random_range(-6.0..6.0))));
        for x in xs {
            let [xy, z] = half_words([x, x, x]);
            for got in [half_up(xy & 0xffff), half_up(xy >> 16), half_up(z)] {
                assert!(got >= x, "{x} read back as {got}");
                if (6.2e-5..=65504.0).contains(&x) {
                    assert!(got <= x * (1.0 + 1.0 / 1024.0), "{x} read back as {got}");
                }
            }
        }
    }
}
