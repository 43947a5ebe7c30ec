//! The true surfaces of the bodies (contract §8): triangle meshes as loaded (before sampling),
//! or a body's points when it is a point cloud, each under a bounding-sphere tree, and the
//! exact distance between two of them under a rigid transform.
//!
//! Leaf tests are parry's (f64): triangle–triangle by GJK on the two support maps, point–
//! triangle by projection; point–point is `|p − q|`. The tree only prunes: a node pair whose
//! spheres are farther apart than the best distance so far cannot hold a closer pair, since a
//! triangle lies in any ball that holds its three vertices (it is their convex hull). f64
//! keeps GJK's relative tolerance (√(10·ε) ≈ 5e-8) far below the 1e-3 mm the contract allows;
//! in f32 it would be 1e-3 *relative*.

use parry3d_f64::math::{Pose, Vector as PVec};
use parry3d_f64::query::details::distance_support_map_support_map_with_params;
use parry3d_f64::query::gjk::VoronoiSimplex;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Triangle;

use crate::math::{DIso, DVec3, Vec3};

/// Primitives per leaf.
const LEAF: usize = 4;

/// What a body's surface is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Triangles of the mesh file (after `translate`), world frame at the zero pose.
    Mesh,
    /// The body's points (a `points =` cloud is its own surface).
    Points,
}

/// A node of the sphere tree; the left child follows its parent (depth-first layout).
#[derive(Clone, Copy, Debug)]
struct Node {
    center: DVec3,
    radius: f64,
    /// Leaf: first primitive in `order`; inner: index of the right child.
    first_or_right: u32,
    /// Primitives in a leaf, 0 for an inner node.
    count: u32,
}

/// A surface with its sphere tree.
#[derive(Clone, Debug)]
pub struct Surface {
    pub kind: Kind,
    /// Triangles (a point is stored as `[p, p, p]`), in tree order.
    prims: Vec<[DVec3; 3]>,
    /// Bounding sphere of each primitive (centre, radius).
    spheres: Vec<(DVec3, f64)>,
    nodes: Vec<Node>,
}

fn sphere_of(verts: impl Iterator<Item = DVec3> + Clone) -> (DVec3, f64) {
    let (lo, hi) = verts.clone().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(v), hi.max(v)),
    );
    let c = (lo + hi) * 0.5;
    let r = verts.map(|v| (v - c).length()).fold(0.0, f64::max);
    // Inflated by a few ulps of the coordinates so rounding never puts a vertex outside.
    (c, r * (1.0 + 1e-12) + 1e-12 * (1.0 + c.abs().max_element()))
}

impl Surface {
    /// A mesh surface.
    pub fn from_triangles(tris: &[[Vec3; 3]]) -> Surface {
        let prims = tris.iter().map(|t| t.map(|v| v.as_dvec3())).collect();
        Self::build(Kind::Mesh, prims)
    }

    /// A point-cloud surface.
    pub fn from_points(points: &[Vec3]) -> Surface {
        let prims = points.iter().map(|p| [p.as_dvec3(); 3]).collect();
        Self::build(Kind::Points, prims)
    }

    fn build(kind: Kind, prims: Vec<[DVec3; 3]>) -> Surface {
        assert!(!prims.is_empty(), "a surface needs a primitive");
        let mut order: Vec<u32> = (0..prims.len() as u32).collect();
        let centroid = |i: u32| {
            let t = &prims[i as usize];
            (t[0] + t[1] + t[2]) / 3.0
        };
        let mut nodes = Vec::with_capacity(2 * prims.len() / LEAF + 2);
        fn rec(
            nodes: &mut Vec<Node>,
            order: &mut [u32],
            base: usize,
            prims: &[[DVec3; 3]],
            centroid: &dyn Fn(u32) -> DVec3,
        ) {
            let (center, radius) = sphere_of(
                order
                    .iter()
                    .flat_map(|&i| prims[i as usize].iter().copied()),
            );
            let me = nodes.len();
            nodes.push(Node {
                center,
                radius,
                first_or_right: base as u32,
                count: order.len() as u32,
            });
            if order.len() <= LEAF {
                return;
            }
            let (lo, hi) = order.iter().fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), &i| (lo.min(centroid(i)), hi.max(centroid(i))),
            );
            let ext = hi - lo;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = order.len() / 2;
            order.select_nth_unstable_by(mid, |&a, &b| {
                centroid(a)[axis].total_cmp(&centroid(b)[axis])
            });
            nodes[me].count = 0;
            let (l, r) = order.split_at_mut(mid);
            rec(nodes, l, base, prims, centroid);
            nodes[me].first_or_right = nodes.len() as u32;
            rec(nodes, r, base + mid, prims, centroid);
        }
        rec(&mut nodes, &mut order, 0, &prims, &centroid);
        let prims: Vec<[DVec3; 3]> = order.iter().map(|&i| prims[i as usize]).collect();
        let spheres = prims.iter().map(|t| sphere_of(t.iter().copied())).collect();
        Surface {
            kind,
            prims,
            spheres,
            nodes,
        }
    }

    /// Number of primitives (triangles or points).
    pub fn len(&self) -> usize {
        self.prims.len()
    }

    /// True when the surface has no primitive (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    /// Every vertex (mesh) or point (cloud), for bounding volumes.
    pub fn vertices(&self) -> Vec<Vec3> {
        let per = if self.kind == Kind::Mesh { 3 } else { 1 };
        self.prims
            .iter()
            .flat_map(|t| t[..per].iter().map(|v| v.as_vec3()))
            .collect()
    }

    /// Bounding sphere of the whole surface (centre, radius), own frame.
    pub fn bounding_sphere(&self) -> (DVec3, f64) {
        (self.nodes[0].center, self.nodes[0].radius)
    }
}

fn pv(v: DVec3) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

/// Exact distance between primitive `a` (already in B's frame) and `b`.
#[inline]
fn prim_distance(ka: Kind, a: &[DVec3; 3], kb: Kind, b: &[DVec3; 3]) -> f64 {
    match (ka, kb) {
        (Kind::Points, Kind::Points) => (a[0] - b[0]).length(),
        (Kind::Points, Kind::Mesh) => {
            Triangle::new(pv(b[0]), pv(b[1]), pv(b[2])).distance_to_local_point(pv(a[0]), true)
        }
        (Kind::Mesh, Kind::Points) => {
            Triangle::new(pv(a[0]), pv(a[1]), pv(a[2])).distance_to_local_point(pv(b[0]), true)
        }
        (Kind::Mesh, Kind::Mesh) => {
            let ta = Triangle::new(pv(a[0]), pv(a[1]), pv(a[2]));
            let tb = Triangle::new(pv(b[0]), pv(b[1]), pv(b[2]));
            // GJK on A − B; start along the centroid difference.
            let dir = (a[0] + a[1] + a[2] - b[0] - b[1] - b[2]) / 3.0;
            distance_support_map_support_map_with_params(
                &Pose::IDENTITY,
                &ta,
                &tb,
                &mut VoronoiSimplex::new(),
                Some(pv(dir)),
            )
        }
    }
}

/// Smallest distance between surface `a` moved by `t` (A's frame → B's frame) and surface
/// `b`, or `limit` when every pair is at least `limit` apart (branch and bound: the result is
/// exact below `limit`).
pub fn distance(a: &Surface, b: &Surface, t: &DIso, limit: f64) -> f64 {
    let mut best = limit;
    let bound = |na: &Node, nb: &Node| {
        (t.transform_point3(na.center) - nb.center).length() - na.radius - nb.radius
    };
    let mut stack: Vec<(u32, u32, f64)> = Vec::with_capacity(64);
    stack.push((0, 0, bound(&a.nodes[0], &b.nodes[0])));
    let mut moved = [[DVec3::ZERO; 3]; LEAF];
    while let Some((ia, ib, lb)) = stack.pop() {
        if lb >= best {
            continue;
        }
        let (na, nb) = (&a.nodes[ia as usize], &b.nodes[ib as usize]);
        if na.count > 0 && nb.count > 0 {
            let (fa, fb) = (na.first_or_right as usize, nb.first_or_right as usize);
            for (k, pa) in (fa..fa + na.count as usize).enumerate() {
                let (ca, ra) = a.spheres[pa];
                let ca = t.transform_point3(ca);
                let mut done = false;
                for pb in fb..fb + nb.count as usize {
                    let (cb, rb) = b.spheres[pb];
                    if (ca - cb).length() - ra - rb >= best {
                        continue;
                    }
                    if !done {
                        moved[k] = a.prims[pa].map(|v| t.transform_point3(v));
                        done = true;
                    }
                    let d = prim_distance(a.kind, &moved[k], b.kind, &b.prims[pb]);
                    if d < best {
                        best = d;
                    }
                }
            }
            continue;
        }
        // Split the larger sphere unless it is a leaf; visit the nearer child pair first.
        let split_a = na.count == 0 && (nb.count > 0 || na.radius >= nb.radius);
        let (c0, c1) = if split_a {
            ((ia + 1, ib), (na.first_or_right, ib))
        } else {
            ((ia, ib + 1), (ia, nb.first_or_right))
        };
        let d0 = bound(&a.nodes[c0.0 as usize], &b.nodes[c0.1 as usize]);
        let d1 = bound(&a.nodes[c1.0 as usize], &b.nodes[c1.1 as usize]);
        let (near, far) = if d0 <= d1 {
            ((c0, d0), (c1, d1))
        } else {
            ((c1, d1), (c0, d0))
        };
        if far.1 < best {
            stack.push((far.0 .0, far.0 .1, far.1));
        }
        if near.1 < best {
            stack.push((near.0 .0, near.0 .1, near.1));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_mesh(rng: &mut impl Rng, n: usize, off: DVec3) -> Vec<[Vec3; 3]> {
        (0..n)
            .map(|_| {
                let c = off
                    + DVec3::new(
                        rng.random_range(-50.0..50.0),
                        rng.random_range(-50.0..50.0),
                        rng.random_range(-50.0..50.0),
                    );
                [0, 1, 2].map(|_| {
                    (c + DVec3::new(
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-8.0..8.0),
                    ))
                    .as_vec3()
                })
            })
            .collect()
    }

    /// The tree never changes the answer: equal to the brute-force minimum over all
    /// primitive pairs (the same parry leaf tests, no pruning), seeded random meshes.
    #[test]
    fn tree_distance_equals_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for case in 0..40 {
            let ta = random_mesh(&mut rng, 30 + case, DVec3::ZERO);
            let tb = random_mesh(&mut rng, 25, DVec3::new(90.0 + case as f64, 10.0, 0.0));
            let (sa, sb) = if case % 3 == 0 {
                let pts: Vec<Vec3> = ta.iter().map(|t| t[0]).collect();
                (Surface::from_points(&pts), Surface::from_triangles(&tb))
            } else {
                (Surface::from_triangles(&ta), Surface::from_triangles(&tb))
            };
            let t = DIso::from_axis_angle(
                DVec3::new(0.3, 1.0, 0.2).normalize(),
                rng.random_range(-1.0..1.0),
            ) * DIso::from_translation(DVec3::new(0.0, rng.random_range(-20.0..20.0), 0.0));
            let mut brute = f64::INFINITY;
            for pa in &sa.prims {
                let m = pa.map(|v| t.transform_point3(v));
                for pb in &sb.prims {
                    brute = brute.min(prim_distance(sa.kind, &m, sb.kind, pb));
                }
            }
            let d = distance(&sa, &sb, &t, f64::INFINITY);
            assert!(
                (d - brute).abs() < 1e-9,
                "case {case}: tree {d} brute {brute}"
            );
            // Below the limit exact, above it saturated.
            assert_eq!(distance(&sa, &sb, &t, brute * 0.5), brute * 0.5);
        }
    }

    #[test]
    fn triangle_distance_known_cases() {
        let tri = |z: f32| {
            [
                Vec3::new(0.0, 0.0, z),
                Vec3::new(10.0, 0.0, z),
                Vec3::new(0.0, 10.0, z),
            ]
        };
        let a = Surface::from_triangles(&[tri(0.0)]);
        let b = Surface::from_triangles(&[tri(3.5)]);
        assert!((distance(&a, &b, &DIso::IDENTITY, 1e9) - 3.5).abs() < 1e-9);
        // Crossing triangles touch: distance 0.
        let c = Surface::from_triangles(&[[
            Vec3::new(2.0, 2.0, -1.0),
            Vec3::new(2.0, 2.0, 1.0),
            Vec3::new(3.0, 1.0, 0.0),
        ]]);
        assert!(distance(&a, &c, &DIso::IDENTITY, 1e9) < 1e-9);
        // A point above the face.
        let p = Surface::from_points(&[Vec3::new(1.0, 1.0, 7.0)]);
        assert!((distance(&p, &a, &DIso::IDENTITY, 1e9) - 7.0).abs() < 1e-9);
    }
}
