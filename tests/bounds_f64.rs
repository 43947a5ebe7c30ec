//! Issue 9, item 3: every cull and lower bound is conservative in f32, checked against an f64
//! brute force on millions of random and adversarial inputs: parallel, anti-parallel,
//! collinear, crossing and degenerate segments, coordinates up to 10⁴ mm, points exactly on
//! spheres, poses rounded to f32 as the backends round them. `CONFMAP_TEST_CASES` scales the
//! counts (default 2 000 000 segment pairs).
//!
//! The first version's `seg_seg_dist` (Ericson's distance at his parameters) fails this test
//! by up to 1.2 mm at 10⁴ mm and 0.03 mm at 300 mm: that is the missed-collision defect.

use confmap::engine::capsule::{self, seg_seg_dist, seg_seg_lower_bound, sphere_lower_bound};
use confmap::engine::query::{
    leaf_skip_radius, lower_bound as node_lower_bound, node_bound, pose_slack,
};
use confmap::engine::sphere_tree::SphereTree;
use confmap::math::{DIso, DMat3, DVec3, Iso, Vec3, Vec3A};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cases(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .map(|n| n.max(1) * (default / 6).max(1))
        .unwrap_or(default)
}

fn d(v: Vec3A) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Exact (f64) segment–segment distance: the minimum over the four endpoint–segment distances
/// and the interior critical point when it lies inside the square.
fn seg_seg_f64(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    let ps = |a: DVec3, b: DVec3, p: DVec3| {
        let ab = b - a;
        let l2 = ab.length_squared();
        let t = if l2 > 0.0 {
            ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * t - p).length()
    };
    let mut m = ps(p2, q2, p1)
        .min(ps(p2, q2, q1))
        .min(ps(p1, q1, p2))
        .min(ps(p1, q1, q2));
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, b, c, f) = (d1.dot(d1), d2.dot(d2), d1.dot(d2), d1.dot(r), d2.dot(r));
    let den = a * e - b * b;
    if den > 1e-15 * a * e && den > 0.0 {
        let s = (b * f - c * e) / den;
        let t = (a * f - b * c) / den;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            m = m.min(((p1 + d1 * s) - (p2 + d2 * t)).length());
        }
    }
    m
}

fn unit(rng: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.length() > 1e-3 {
            return v.normalize();
        }
    }
}

/// An adversarial segment pair: kinds cycle through random, parallel, anti-parallel, nearly
/// parallel, collinear, crossing, axis-aligned, and degenerate (point) segments.
fn segment_pair(rng: &mut ChaCha8Rng, i: usize) -> [DVec3; 4] {
    let scale = [1.0, 30.0, 300.0, 1000.0, 1e4][i % 5];
    let far = if i.is_multiple_of(7) { 1e4 } else { 0.0 };
    let base = unit(rng) * far;
    let p1 = base + unit(rng) * rng.random_range(0.0..scale);
    let axis_aligned = |rng: &mut ChaCha8Rng| {
        let mut v = DVec3::ZERO;
        v[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        v
    };
    let dir = if i % 11 < 3 {
        axis_aligned(rng)
    } else {
        unit(rng)
    };
    let l1 = rng.random_range(0.0..1.0) * scale;
    let q1 = p1 + dir * l1;
    let kind = (i / 5) % 8;
    let off = unit(rng) * [0.0, 1e-3, 1.0, 6.0, 50.0][rng.random_range(0..5)];
    let along = dir * rng.random_range(-1.5..1.5) * scale;
    let l2 = rng.random_range(0.0..1.0) * scale;
    match kind {
        0 => {
            let p2 = p1 + unit(rng) * rng.random_range(0.0..scale);
            [p1, q1, p2, p2 + unit(rng) * l2]
        }
        1 => [p1, q1, p1 + along + off, p1 + along + off + dir * l2],
        2 => [p1, q1, p1 + along + off, p1 + along + off - dir * l2],
        3 => {
            let tilt = (dir + unit(rng) * 10f64.powf(rng.random_range(-7.0..-2.0))).normalize();
            [p1, q1, p1 + along + off, p1 + along + off + tilt * l2]
        }
        4 => [p1, q1, p1 + along, p1 + along + dir * l2],
        5 => {
            // Crossing: B passes through a point of A (distance 0 up to rounding).
            let m = p1 + dir * l1 * rng.random_range(0.0..1.0);
            let u = unit(rng);
            [p1, q1, m - u * l2 * 0.5, m + u * l2 * 0.5]
        }
        6 => {
            let perp = dir.any_orthonormal_vector();
            [p1, q1, p1 + along + off, p1 + along + off + perp * l2]
        }
        _ => {
            // Degenerate: one or both segments are points.
            let p2 = p1 + along + off;
            if rng.random_bool(0.5) {
                [p1, p1, p2, p2 + unit(rng) * l2]
            } else {
                [p1, q1, p2, p2]
            }
        }
    }
}

fn f(v: DVec3) -> Vec3A {
    Vec3A::new(v.x as f32, v.y as f32, v.z as f32)
}

#[test]
fn segment_lower_bound_never_exceeds_f64_distance() {
    let n = cases(2_000_000);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut worst_new, mut worst_old) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut loose = 0usize;
    let mut per_kind = [0usize; 8];
    for i in 0..n {
        let s = segment_pair(&mut rng, i);
        let (a, b, c, e) = (f(s[0]), f(s[1]), f(s[2]), f(s[3]));
        // Exact distance of the f32 segments themselves.
        let exact = seg_seg_f64(d(a), d(b), d(c), d(e));
        let lb = seg_seg_lower_bound(a, b, c, e) as f64;
        assert!(
            lb <= exact,
            "case {i}: lower bound {lb} > exact {exact} for {a:?} {b:?} {c:?} {e:?}"
        );
        worst_new = worst_new.max(lb - exact);
        worst_old = worst_old.max(seg_seg_dist(a, b, c, e) as f64 * (1.0 - 1e-5) - 1e-3 - exact);
        let mag = (d(a) - d(c)).length() + (d(b) - d(a)).length() + (d(e) - d(c)).length();
        // Touching segments (exact ≈ 0) have no separation direction: a loose bound there
        // culls nothing anyway; count looseness where a cull could happen.
        if exact > 1.0 && exact - lb > 1e-3 + 1e-4 * mag {
            loose += 1;
            per_kind[(i / 5) % 8] += 1;
        }
    }
    eprintln!(
        "{n} segment pairs: new bound at most {worst_new:.3e} mm above exact (must be ≤ 0), \
         first version's at most {worst_old:.3e} mm; {loose} bounds of pairs > 1 mm apart looser than 1e-3 + 1e-4·size"
    );
    eprintln!("loose per kind {per_kind:?}");
    // The bound may be loose where the parameters are noise, but rarely: a loose bound only
    // costs a cull.
    assert!(loose * 1000 < n, "{loose} of {n} bounds are loose");
}

fn random_pose(rng: &mut ChaCha8Rng, reach: f64) -> DIso {
    let r = DMat3::from_axis_angle(unit(rng), rng.random_range(0.0..std::f64::consts::TAU));
    // Grid-like poses too: exact right angles make faces parallel.
    let r = if rng.random_bool(0.3) {
        DMat3::from_axis_angle(
            DVec3::Y,
            std::f64::consts::FRAC_PI_2 * rng.random_range(0..4) as f64,
        )
    } else {
        r
    };
    DIso::from_mat3_translation(r, unit(rng) * rng.random_range(0.0..reach))
}

fn to_f32(t: &DIso) -> Iso {
    Iso::from_mat3_translation(t.matrix3.as_mat3(), t.translation.as_vec3())
}

/// Capsule culls with poses rounded to f32: the bound never exceeds the f64 distance between
/// the exactly moved segments less the radii (points of the capsules).
#[test]
fn capsule_and_sphere_culls_are_conservative_under_f32_poses() {
    let n = cases(600_000);
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut worst = f64::NEG_INFINITY;
    for i in 0..n {
        let reach = [10.0, 500.0, 1e4][i % 3];
        let s = segment_pair(&mut rng, i);
        // Local capsules: segment endpoints in f32, radius as `Capsule::fit` inflates it.
        let (la, lb) = ((f(s[0]), f(s[1])), (f(s[2]), f(s[3])));
        let infl =
            |p: Vec3A, q: Vec3A| 1e-4 * (1.0 + p.abs().max_element().max(q.abs().max_element()));
        let (ra_true, rb_true) = (
            rng.random_range(0.0..30.0f32),
            rng.random_range(0.0..30.0f32),
        );
        let (ra, rb) = (
            ra_true * (1.0 + 1e-5) + infl(la.0, la.1),
            rb_true * (1.0 + 1e-5) + infl(lb.0, lb.1),
        );
        let (pa, pb) = (random_pose(&mut rng, reach), random_pose(&mut rng, reach));
        let (fa, fb) = (to_f32(&pa), to_f32(&pb));
        let cap = capsule::lower_bound(
            (fa.transform_point3a(la.0), fa.transform_point3a(la.1)),
            ra,
            (fb.transform_point3a(lb.0), fb.transform_point3a(lb.1)),
            rb,
        ) as f64;
        let exact_seg = seg_seg_f64(
            pa.transform_point3(d(la.0)),
            pa.transform_point3(d(la.1)),
            pb.transform_point3(d(lb.0)),
            pb.transform_point3(d(lb.1)),
        );
        let exact = exact_seg - ra_true as f64 - rb_true as f64;
        assert!(
            cap <= exact,
            "case {i}: capsule bound {cap} > exact {exact}"
        );
        worst = worst.max(cap - exact);
        // Spheres with points exactly on them: centres `la.0`, `lb.0`, the point of each sphere
        // nearest the other, moved exactly.
        let (ca, cb) = (la.0, lb.0);
        let sa =
            sphere_lower_bound(fa.transform_point3a(ca), ra, fb.transform_point3a(cb), rb) as f64;
        let (wa, wb) = (pa.transform_point3(d(ca)), pb.transform_point3(d(cb)));
        let exact_s = (wa - wb).length() - ra_true as f64 - rb_true as f64;
        assert!(
            sa <= exact_s,
            "case {i}: sphere bound {sa} > exact {exact_s}"
        );
    }
    eprintln!("{n} capsule pairs under f32 poses: bound at most {worst:.3e} mm above exact");
}

/// The node-pair bound of the traversal under a relative pose composed in f32 from two f32
/// poses, as the backends compose it: never above the f64 distance of any two points of the
/// nodes, with points placed exactly on the node spheres.
#[test]
fn node_bound_is_conservative_under_composed_f32_poses() {
    let n = cases(300_000);
    let mut rng = ChaCha8Rng::seed_from_u64(29);
    for i in 0..n {
        let reach = [10.0, 500.0, 1e4][i % 3];
        let far = if i % 4 == 0 { 1e4 } else { 300.0 };
        // Two small clouds whose trees give the nodes: leaf-size clouds on spheres.
        let cloud = |rng: &mut ChaCha8Rng| {
            let c = unit(rng) * rng.random_range(0.0..far);
            let r = rng.random_range(0.0..40.0);
            (0..6)
                .map(|_| (c + unit(rng) * r).as_vec3())
                .collect::<Vec<Vec3>>()
        };
        let (a, b) = (
            SphereTree::build(&cloud(&mut rng)),
            SphereTree::build(&cloud(&mut rng)),
        );
        let (pa, pb) = (random_pose(&mut rng, reach), random_pose(&mut rng, reach));
        let (fa, fb) = (to_f32(&pa), to_f32(&pb));
        let fbi = fb.inverse();
        let t = fbi * fa;
        let slack = pose_slack(fa.translation, fbi.translation);
        let lb = node_lower_bound(&t, a.root(), b.root(), slack) as f64;
        let (ta, tb) = (pa, pb.inverse());
        let mut exact = f64::INFINITY;
        for p in &a.points {
            for q in &b.points {
                let pw = (tb * ta).transform_point3(p.as_dvec3());
                exact = exact.min((pw - q.as_dvec3()).length());
            }
        }
        assert!(
            lb <= exact,
            "case {i}: node bound {lb} > exact point distance {exact}"
        );
    }
}

/// The points of `tree`'s node `i`: its subtree's leaves are contiguous in `tree.points`.
fn node_points(tree: &SphereTree, i: usize) -> &[Vec3] {
    let (mut lo, mut hi) = (i, i);
    while !tree.nodes[lo].is_leaf() {
        lo += 1;
    }
    while !tree.nodes[hi].is_leaf() {
        hi = tree.nodes[hi].right_or_first as usize;
    }
    let first = tree.nodes[lo].right_or_first as usize;
    &tree.points[first..tree.nodes[hi].right_or_first as usize + tree.nodes[hi].count as usize]
}

/// The `cpu` traversals' node-pair bound with B's node boxes (`query::node_bound`) under a
/// relative pose composed in f32 as the backends compose it: never above the f64 distance of
/// any two points of the nodes, for every node pair of two trees. B's clouds are thin slabs
/// and boxes, axis-aligned or not (where the box is what bounds them), some far from the origin;
/// A's centre comes close to B's faces. Most bounds the box raises are checked here.
#[test]
fn box_node_bound_is_conservative_under_composed_f32_poses() {
    let n = cases(60_000);
    let mut rng = ChaCha8Rng::seed_from_u64(37);
    let (mut pairs, mut raised, mut worst) = (0usize, 0usize, f64::NEG_INFINITY);
    for i in 0..n {
        let reach = [10.0, 500.0, 1e4][i % 3];
        let far = if i % 4 == 0 { 1e4 } else { 300.0 };
        let blob = |rng: &mut ChaCha8Rng| {
            let c = unit(rng) * rng.random_range(0.0..far);
            let r = rng.random_range(0.0..40.0);
            (0..12)
                .map(|_| (c + unit(rng) * r).as_vec3())
                .collect::<Vec<Vec3>>()
        };
        // A slab of half extents e (one of them thin, sometimes zero), on its faces or inside,
        // turned by a right angle about y or, sometimes, by any rotation.
        let slab = |rng: &mut ChaCha8Rng| {
            let c = unit(rng) * rng.random_range(0.0..far);
            let mut e = DVec3::new(
                rng.random_range(1.0..300.0),
                rng.random_range(1.0..300.0),
                rng.random_range(1.0..300.0),
            );
            e[rng.random_range(0..3)] = [0.0, 0.5, 5.0][rng.random_range(0..3)];
            let turn = if rng.random_bool(0.2) {
                DMat3::from_axis_angle(unit(rng), rng.random_range(0.0..std::f64::consts::TAU))
            } else {
                DMat3::IDENTITY
            };
            (0..40)
                .map(|_| {
                    let mut u = DVec3::new(
                        rng.random_range(-1.0..=1.0),
                        rng.random_range(-1.0..=1.0),
                        rng.random_range(-1.0..=1.0),
                    );
                    if rng.random_bool(0.7) {
                        u[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    }
                    (c + turn * (u * e)).as_vec3()
                })
                .collect::<Vec<Vec3>>()
        };
        let (a, b) = (
            SphereTree::build(&blob(&mut rng)),
            SphereTree::build(&slab(&mut rng)),
        );
        a.check().unwrap();
        b.check().unwrap();
        let (mut pa, pb) = (random_pose(&mut rng, reach), random_pose(&mut rng, reach));
        // Half the cases: A's cloud moved to just above one of B's faces.
        if i % 2 == 0 {
            let (ca, cb) = (a.root().center().as_dvec3(), b.root().center().as_dvec3());
            let k = rng.random_range(0..3);
            let h = b.half[0][k] as f64;
            let mut off = DVec3::ZERO;
            off[k] = (h + a.root().radius as f64 + rng.random_range(-5.0..20.0))
                * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let want = pb.transform_point3(cb + off);
            pa.translation += want - pa.transform_point3(ca);
        }
        let (fa, fb) = (to_f32(&pa), to_f32(&pb));
        let fbi = fb.inverse();
        let t = fbi * fa;
        let slack = pose_slack(fa.translation, fbi.translation);
        let rel = pb.inverse() * pa;
        for ia in 0..a.nodes.len() {
            for ib in 0..b.nodes.len() {
                let lb = node_bound(&t, &a, &b, ia as u32, ib as u32, slack) as f64;
                let sphere = node_lower_bound(&t, &a.nodes[ia], &b.nodes[ib], slack) as f64;
                let mut exact = f64::INFINITY;
                for p in node_points(&a, ia) {
                    let pw = rel.transform_point3(p.as_dvec3());
                    for q in node_points(&b, ib) {
                        exact = exact.min((pw - q.as_dvec3()).length());
                    }
                }
                assert!(
                    lb <= exact,
                    "case {i}: nodes {ia}, {ib}: bound {lb} > exact point distance {exact}"
                );
                pairs += 1;
                if lb > sphere {
                    raised += 1;
                    worst = worst.max(lb - exact);
                }
            }
        }
    }
    eprintln!(
        "{pairs} node pairs: the box raised {raised} bounds, the closest {:.3e} mm below exact",
        -worst
    );
    assert!(
        raised * 4 > pairs,
        "the box raised only {raised} of {pairs} bounds"
    );
}

/// Part capsules (`capsule::parts`, the bound between the root capsules and the trees): every
/// point lies in some part's capsule, and `parts_beyond` never claims two bodies farther than
/// their f64 point distance under a relative pose composed in f32 as the backends compose it.
#[test]
fn part_bound_is_conservative_under_composed_f32_poses() {
    let n = cases(50_000);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut tight = 0usize;
    for i in 0..n {
        let reach = [10.0, 500.0, 1e4][i % 3];
        let far = if i % 4 == 0 { 1e4 } else { 300.0 };
        // Barrel-like clouds: points near a segment, a blob at one end (what parts are for).
        let cloud = |rng: &mut ChaCha8Rng| {
            let c = unit(rng) * rng.random_range(0.0..far);
            let (dir, len) = (unit(rng), rng.random_range(1.0..400.0));
            let r = rng.random_range(0.0..20.0);
            let m = rng.random_range(2..48);
            (0..m)
                .map(|k| {
                    let along = if k % 5 == 0 {
                        0.0
                    } else {
                        rng.random_range(0.0..len)
                    };
                    let rad = if k % 5 == 0 { 3.0 * r } else { r };
                    (c + dir * along + unit(rng) * rad).as_vec3()
                })
                .collect::<Vec<Vec3>>()
        };
        let (a, b) = (
            SphereTree::build(&cloud(&mut rng)),
            SphereTree::build(&cloud(&mut rng)),
        );
        let (qa, qb) = (capsule::parts(&a), capsule::parts(&b));
        for (tree, parts) in [(&a, &qa), (&b, &qb)] {
            for p in &tree.points {
                let inside = parts.iter().any(|c| {
                    let (s0, s1) = (
                        DVec3::from(c.p0.map(f64::from)),
                        DVec3::from(c.p1.map(f64::from)),
                    );
                    let (ab, ap) = (s1 - s0, p.as_dvec3() - s0);
                    let t = if ab.length_squared() > 0.0 {
                        (ap.dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    (s0 + ab * t - p.as_dvec3()).length() <= c.radius as f64
                });
                assert!(inside, "case {i}: a point outside every part capsule");
            }
        }
        let (pa, pb) = (random_pose(&mut rng, reach), random_pose(&mut rng, reach));
        let (fa, fb) = (to_f32(&pa), to_f32(&pb));
        let fbi = fb.inverse();
        let t = fbi * fa;
        let slack = pose_slack(fa.translation, fbi.translation);
        let rel = pb.inverse() * pa;
        let mut exact = f64::INFINITY;
        for p in &a.points {
            for q in &b.points {
                exact = exact.min((rel.transform_point3(p.as_dvec3()) - q.as_dvec3()).length());
            }
        }
        // The level as an f32 at or above the exact distance: "beyond" there would be wrong.
        let level = {
            let l = exact as f32;
            if (l as f64) < exact {
                l.next_up()
            } else {
                l
            }
        };
        assert!(
            !capsule::parts_beyond(&qa, &qb, &t, slack, level),
            "case {i}: parts claim farther than the exact point distance {exact}"
        );
        tight += capsule::parts_beyond(&qa, &qb, &t, slack, (exact * 0.9 - 1.0) as f32) as usize;
    }
    eprintln!("{n} part-capsule pairs: beyond 90 % of the exact distance less 1 mm in {tight}");
    assert!(
        tight > 0,
        "the part bound never settled anything: a test that cannot fail"
    );
}

/// The leaf pair's skip test on A's unmoved points (`query::leaf_skip_radius`: B's leaf centre
/// moved into A's frame by `t⁻¹`) under relative poses composed in f32 from chains of f32
/// poses: wherever it skips a point, the per-point test on the moved point skips it too, and
/// every point of B's leaf is at least the bound from the moved point (f64). Bounds are put at
/// the largest value the test still skips at, so a margin too small fails here.
#[test]
fn leaf_skip_on_unmoved_points_is_conservative_under_composed_f32_poses() {
    let n = cases(100_000);
    let mut rng = ChaCha8Rng::seed_from_u64(37);
    let mut skipped = 0usize;
    for i in 0..n {
        let reach = [10.0, 500.0, 1e4][i % 3];
        let far = if i % 4 == 0 { 1e4 } else { 300.0 };
        let leaf = |rng: &mut ChaCha8Rng| {
            let c = unit(rng) * rng.random_range(0.0..far);
            let r = rng.random_range(0.0..30.0);
            let m = rng.random_range(1..=16);
            (0..m)
                .map(|_| (c + unit(rng) * rng.random_range(0.0..r)).as_vec3())
                .collect::<Vec<Vec3>>()
        };
        let (a, b) = (
            SphereTree::build(&leaf(&mut rng)),
            SphereTree::build(&leaf(&mut rng)),
        );
        let (na, nb) = (a.root(), b.root());
        assert!(na.is_leaf() && nb.is_leaf());
        // Chains of three f32 poses on each side, composed in f32 as forward kinematics does.
        let chain = |rng: &mut ChaCha8Rng| {
            (0..3).fold(Iso::IDENTITY, |acc, _| {
                acc * to_f32(&random_pose(rng, reach))
            })
        };
        let (fa, fb) = (chain(&mut rng), chain(&mut rng));
        let fbi = fb.inverse();
        let t = fbi * fa;
        let slack = pose_slack(fa.translation, fbi.translation);
        let t_inv = t.inverse();
        let cb = Vec3A::from_array(nb.center);
        let c = t_inv.transform_point3a(cb);
        let base = leaf_skip_radius(&t, na, nb, c, 0.0, slack);
        for p in &a.points {
            let p = Vec3A::from(*p);
            let dd = p - c;
            let d2 = dd.x * dd.x + dd.y * dd.y + dd.z * dd.z;
            // The largest bound the test skips at (`d2 < r²` false), found by stepping down.
            let mut bound = d2.sqrt() - base;
            while {
                let r = leaf_skip_radius(&t, na, nb, c, bound, slack);
                d2 < r * r
            } {
                bound = bound.next_down();
            }
            if bound <= 0.0 {
                continue;
            }
            skipped += 1;
            let moved = t.transform_point3a(p);
            let per_point = (moved - cb).length() - nb.radius - slack;
            assert!(
                per_point >= bound,
                "case {i}: skipped on unmoved points at bound {bound}, the moved point's test gives {per_point}"
            );
            for q in &b.points {
                let e = (d(moved) - q.as_dvec3()).length();
                assert!(
                    e >= bound as f64,
                    "case {i}: skipped at bound {bound}, a point of B is {e} from the moved point"
                );
            }
        }
    }
    eprintln!("{n} leaf pairs under composed f32 poses: {skipped} points skipped at the edge");
    assert!(
        skipped > n,
        "the skip test hardly ever fired: a test that cannot fail"
    );
}
