//! Bounding-sphere tree over one body's points, in the body's own (zero-pose) frame.
//!
//! The exact acceleration structure of the `cpu` backend (issue 2 item 4b) and, uploaded as
//! is, of the GPU kernels: a binary tree in depth-first order with `#[repr(C)]` nodes that
//! WGSL reads directly. Culling with it is conservative: radii are inflated by a relative
//! epsilon so float rounding can never prune a pair that is within the threshold.

use bytemuck::{Pod, Zeroable};

use crate::math::{Vec3, Vec3A};

/// Points per leaf at most (and lanes per leaf in [`LeafLanes`]): the leaves of clearance
/// builds' trees. Branch and bound, which must look at every leaf pair near the minimum,
/// measured fastest with leaves of 32 (W1 with clearance 1.43–1.45 s against 1.49–1.54 s with
/// 16, 2.1 s with 8, 1.65 s with 64), the threshold walk of occupancy builds with 16 (the
/// 0.5° shard 10/40 of W6 0.89–0.91 s against 0.96–0.97 s with 32; W1 alike).
pub const LEAF_SIZE: usize = 32;

/// Points per leaf in occupancy builds' trees (`cpu::Prepared::for_build`).
pub const LEAF_OCCUPANCY: usize = 16;

/// One node. Keep in sync with `struct Node` in `shaders/common.wgsl`.
///
/// Internal node: `count == 0`, left child is the next node (`index + 1`), right child is
/// `right_or_first`. Leaf: points `right_or_first .. right_or_first + count` of
/// [`SphereTree::points`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Node {
    pub center: [f32; 3],
    pub radius: f32,
    pub right_or_first: u32,
    pub count: u32,
    /// Unused on the CPU (which reads [`SphereTree::half`]); the gpu pack stores the node
    /// box's half extents here as three f16 rounded up (`gpu::pack::ScenePack`).
    pub _pad: [u32; 2],
}

impl Node {
    pub fn center(&self) -> Vec3 {
        Vec3::from_array(self.center)
    }
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

/// A sphere tree: nodes in depth-first order, points reordered so each leaf is contiguous.
#[derive(Clone, Debug)]
pub struct SphereTree {
    pub nodes: Vec<Node>,
    pub points: Vec<Vec3>,
    /// Each leaf's points again as x, y, z lanes padded to [`LEAF_SIZE`] with far-away
    /// points, so the leaf-pair distance loop vectorises (CPU only; indexed by `leaf_slot`).
    pub lanes: Vec<LeafLanes>,
    /// Per node, its index in `lanes` (`u32::MAX` for internal nodes).
    pub leaf_slot: Vec<u32>,
    /// Points per leaf at most (the size it was built with).
    pub leaf: usize,
    /// Per node, the half extents of its points' axis-aligned box about its centre (the box's
    /// middle), inflated as the radius is: the traversals bound a node pair by the larger of
    /// the sphere and the box distance (`query::node_bound`; the gpu pack stores them rounded
    /// up to f16 in each node's spare words).
    pub half: Vec<Vec3A>,
}

/// A leaf's points in structure-of-arrays form; padding lanes sit at [`PAD`].
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct LeafLanes {
    pub x: [f32; LEAF_SIZE],
    pub y: [f32; LEAF_SIZE],
    pub z: [f32; LEAF_SIZE],
}

/// Coordinate of padding lanes: far enough that no distance involving it is ever a minimum,
/// small enough that its square stays finite in f32.
pub const PAD: f32 = 1.0e15;

impl SphereTree {
    /// Build by median split on the longest box axis, leaves of at most [`LEAF_SIZE`] points.
    pub fn build(points: &[Vec3]) -> SphereTree {
        Self::build_with_leaf(points, LEAF_SIZE)
    }

    /// Build with leaves of at most `leaf` (1 ..= [`LEAF_SIZE`]) points; the GPU kernels use
    /// smaller leaves than the CPU (see `gpu::GPU_LEAF_SIZE`). Results never depend on it.
    pub fn build_with_leaf(points: &[Vec3], leaf: usize) -> SphereTree {
        assert!(!points.is_empty(), "sphere tree of no points");
        assert!(
            (1..=LEAF_SIZE).contains(&leaf),
            "leaf size {leaf} out of 1..={LEAF_SIZE}"
        );
        let mut pts = points.to_vec();
        let mut nodes = Vec::with_capacity(2 * points.len() / leaf + 2);
        let mut half = Vec::with_capacity(2 * points.len() / leaf + 2);
        let n = pts.len();
        build_rec(&mut pts, 0, n, &mut nodes, &mut half, leaf);
        let mut lanes = Vec::new();
        let mut leaf_slot = vec![u32::MAX; nodes.len()];
        for (i, nd) in nodes.iter().enumerate() {
            if nd.is_leaf() {
                let mut l = LeafLanes {
                    x: [PAD; LEAF_SIZE],
                    y: [PAD; LEAF_SIZE],
                    z: [PAD; LEAF_SIZE],
                };
                for (k, p) in pts[nd.right_or_first as usize..][..nd.count as usize]
                    .iter()
                    .enumerate()
                {
                    (l.x[k], l.y[k], l.z[k]) = (p.x, p.y, p.z);
                }
                leaf_slot[i] = lanes.len() as u32;
                lanes.push(l);
            }
        }
        SphereTree {
            nodes,
            points: pts,
            lanes,
            leaf_slot,
            half,
            leaf,
        }
    }

    /// The root sphere.
    pub fn root(&self) -> &Node {
        &self.nodes[0]
    }

    /// Invariant checker: every point of a subtree lies in its node's sphere and box, every
    /// point is in exactly one leaf, child links are in range.
    pub fn check(&self) -> Result<(), String> {
        let mut covered = vec![0u8; self.points.len()];
        self.check_rec(0, &mut covered)?;
        if covered.iter().any(|&c| c != 1) {
            return Err("a point is in no leaf or in several".into());
        }
        Ok(())
    }

    fn check_rec(&self, i: usize, covered: &mut [u8]) -> Result<(Vec<usize>, usize), String> {
        let nd = self.nodes.get(i).ok_or("node index out of range")?;
        let (pts, end) = if nd.is_leaf() {
            let a = nd.right_or_first as usize;
            let b = a + nd.count as usize;
            if b > self.points.len() {
                return Err("leaf range out of bounds".into());
            }
            for c in &mut covered[a..b] {
                *c += 1;
            }
            ((a..b).collect(), i + 1)
        } else {
            let (mut l, lend) = self.check_rec(i + 1, covered)?;
            if lend != nd.right_or_first as usize {
                return Err(format!(
                    "node {i}: right child {} is not after the left subtree {lend}",
                    nd.right_or_first
                ));
            }
            let (r, rend) = self.check_rec(nd.right_or_first as usize, covered)?;
            l.extend(r);
            (l, rend)
        };
        let h = self.half.get(i).ok_or("node without a box")?;
        for &p in &pts {
            let d = self.points[p] - nd.center();
            if d.length() > nd.radius {
                return Err(format!("node {i}: point {p} outside its sphere"));
            }
            if Vec3A::from(d.abs()).cmpgt(*h).any() {
                return Err(format!("node {i}: point {p} outside its box"));
            }
        }
        Ok((pts, end))
    }
}

fn build_rec(
    pts: &mut [Vec3],
    lo: usize,
    hi: usize,
    nodes: &mut Vec<Node>,
    half: &mut Vec<Vec3A>,
    leaf: usize,
) {
    let slice = &mut pts[lo..hi];
    let (mut mn, mut mx) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in slice.iter() {
        mn = mn.min(*p);
        mx = mx.max(*p);
    }
    let c = (mn + mx) * 0.5;
    let r = slice
        .iter()
        .map(|p| (*p - c).length())
        .fold(0.0f32, f32::max);
    // Inflate so rounding in a transformed centre never hides a contact.
    let r = r * (1.0 + 1e-5) + 1e-4 * (1.0 + c.abs().max_element());
    let me = nodes.len();
    // The box about the same f32 centre, inflated as the radius: the centre's rounding is far
    // below 1e-4 per mm of it.
    let h = (mx - mn) * 0.5 * (1.0 + 1e-5) + Vec3::splat(1e-4 * (1.0 + c.abs().max_element()));
    half.push(Vec3A::from(h));
    nodes.push(Node {
        center: c.to_array(),
        radius: r,
        right_or_first: lo as u32,
        count: (hi - lo) as u32,
        _pad: [0; 2],
    });
    if hi - lo <= leaf {
        return;
    }
    let ext = mx - mn;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = (hi - lo) / 2;
    slice.select_nth_unstable_by(mid, |a, b| a[axis].total_cmp(&b[axis]));
    nodes[me].count = 0;
    build_rec(pts, lo, lo + mid, nodes, half, leaf);
    nodes[me].right_or_first = nodes.len() as u32;
    build_rec(pts, lo + mid, hi, nodes, half, leaf);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    #[test]
    fn trees_are_well_formed() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for n in [1usize, 2, 7, 8, 9, 100, 1000] {
            let pts: Vec<Vec3> = (0..n)
                .map(|_| {
                    Vec3::new(
                        rng.random_range(-500.0..500.0),
                        rng.random_range(0.0..50.0),
                        rng.random_range(-5.0..5.0),
                    )
                })
                .collect();
            SphereTree::build(&pts).check().unwrap();
        }
    }
}
