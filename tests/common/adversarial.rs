//! Adversarial scene generator (issue 9, item 4): the geometry real machines have and random
//! rods rarely produce. Axis-aligned boxes and cylinders, parallel and coaxial links, plates
//! whose faces graze at exactly 0°/90°/180°, parts metres from the origin, dense noisy scans with
//! duplicate points (PLY clouds), thin plates, joint grids that land on symmetric poses, and
//! δ equal to d_m. Grids are small so whole grids can be checked against the reference.
#![allow(dead_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};

type V = [f32; 3];
type Tri = [V; 3];

/// The kinds of scene, each drawn with a seed.
pub const KINDS: &[&str] = &["turrets", "far", "plates", "scan", "coaxial"];

fn quad(a: V, b: V, c: V, d: V) -> [Tri; 2] {
    [[a, b, c], [a, c, d]]
}

/// Axis-aligned box.
pub fn cuboid(lo: V, hi: V) -> Vec<Tri> {
    let p = |x: usize, y: usize, z: usize| {
        [
            if x == 0 { lo[0] } else { hi[0] },
            if y == 0 { lo[1] } else { hi[1] },
            if z == 0 { lo[2] } else { hi[2] },
        ]
    };
    let mut t = Vec::new();
    t.extend(quad(p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0)));
    t.extend(quad(p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1)));
    t.extend(quad(p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1)));
    t.extend(quad(p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0)));
    t.extend(quad(p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0)));
    t.extend(quad(p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1)));
    t
}

/// Closed cylinder along coordinate axis `axis` (0 = x, 1 = y, 2 = z) from `c0` over `len`.
pub fn cylinder(axis: usize, c0: V, r: f32, len: f32, seg: usize) -> Vec<Tri> {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let at = |k: usize, h: f32| {
        let a = std::f32::consts::TAU * k as f32 / seg as f32;
        let mut p = c0;
        p[axis] += h;
        p[u] += r * a.cos();
        p[v] += r * a.sin();
        p
    };
    let (mut e0, mut e1) = (c0, c0);
    e1[axis] += len;
    e0[axis] += 0.0;
    let mut t = Vec::new();
    for k in 0..seg {
        let (a0, a1, b0, b1) = (at(k, 0.0), at(k + 1, 0.0), at(k, len), at(k + 1, len));
        t.extend(quad(a0, a1, b1, b0));
        t.push([e0, a1, a0]);
        t.push([e1, b0, b1]);
    }
    t
}

fn shift(tris: Vec<Tri>, d: V) -> Vec<Tri> {
    tris.into_iter()
        .map(|t| t.map(|p| [p[0] + d[0], p[1] + d[1], p[2] + d[2]]))
        .collect()
}

/// Binary STL.
pub fn write_stl(path: &Path, tris: &[Tri]) {
    let mut b = vec![0u8; 80];
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend([0u8; 12]);
        for p in t {
            for c in p {
                b.extend(c.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    std::fs::write(path, b).unwrap();
}

/// ASCII PLY point cloud.
pub fn write_ply_points(path: &Path, pts: &[[f64; 3]]) {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        pts.len()
    );
    for p in pts {
        writeln!(s, "{} {} {}", p[0], p[1], p[2]).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

/// A scanned vertical post: points on a cylinder surface at spacing `h`, noise ±`noise`,
/// every tenth point duplicated exactly and some twice.
fn scan_post(
    rng: &mut impl Rng,
    c: [f64; 3],
    r: f64,
    height: f64,
    h: f64,
    noise: f64,
) -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    let nu = ((std::f64::consts::TAU * r) / h).ceil() as usize;
    let nv = (height / h).ceil() as usize;
    for i in 0..nu {
        for j in 0..=nv {
            let a = std::f64::consts::TAU * i as f64 / nu as f64;
            let p = [
                c[0] + r * a.cos() + rng.random_range(-noise..=noise),
                c[1] + j as f64 * h,
                c[2] + r * a.sin() + rng.random_range(-noise..=noise),
            ];
            pts.push(p);
            if pts.len() % 10 == 0 {
                pts.push(p);
            }
            if pts.len() % 37 == 0 {
                pts.push(p);
                pts.push(p);
            }
        }
    }
    pts
}

struct Builder {
    dir: PathBuf,
    toml: String,
    offset: V,
}

impl Builder {
    fn new(dir: &Path, name: &str, delta: f32, dm: f32, cap: f32, offset: V) -> Builder {
        Builder {
            dir: dir.to_path_buf(),
            toml: format!(
                "name = \"{name}\"\nsafe_distance = {delta}\npoint_spacing = {dm}\nclearance_cap = {cap}\n\n"
            ),
            offset,
        }
    }

    fn at(&self, p: V) -> V {
        [
            p[0] + self.offset[0],
            p[1] + self.offset[1],
            p[2] + self.offset[2],
        ]
    }

    #[allow(clippy::too_many_arguments)]
    fn joint(
        &mut self,
        name: &str,
        parent: &str,
        axis: V,
        pivot: V,
        min: f32,
        max: f32,
        step: f32,
        wrap: bool,
    ) {
        let p = self.at(pivot);
        writeln!(
            self.toml,
            "[[joint]]\nname = \"{name}\"\nparent = \"{parent}\"\naxis = [{}, {}, {}]\npivot = [{}, {}, {}]\nmin = {min}\nmax = {max}\nstep = {step}\nwrap = {wrap}\n",
            axis[0], axis[1], axis[2], p[0], p[1], p[2]
        )
        .unwrap();
    }

    fn mesh(&mut self, name: &str, joint: &str, tris: Vec<Tri>) {
        let file = format!("{name}.stl");
        write_stl(&self.dir.join(&file), &shift(tris, self.offset));
        writeln!(
            self.toml,
            "[[body]]\nname = \"{name}\"\njoint = \"{joint}\"\nmesh = \"{file}\"\n"
        )
        .unwrap();
    }

    fn points(&mut self, name: &str, joint: &str, pts: Vec<[f64; 3]>) {
        let file = format!("{name}.ply");
        let o = self.offset.map(|c| c as f64);
        let moved: Vec<[f64; 3]> = pts
            .iter()
            .map(|p| [p[0] + o[0], p[1] + o[1], p[2] + o[2]])
            .collect();
        write_ply_points(&self.dir.join(&file), &moved);
        writeln!(
            self.toml,
            "[[body]]\nname = \"{name}\"\njoint = \"{joint}\"\npoints = \"{file}\"\n"
        )
        .unwrap();
    }

    fn finish(self, name: &str) -> PathBuf {
        let p = self.dir.join(format!("{name}.toml"));
        std::fs::write(&p, self.toml).unwrap();
        p
    }
}

/// Two small turrets (box hull, horizontal cylinder gun on an elevation axis through the
/// hull top), posts, a wall and a scanned post; traverse grids through 0/90/180/270°,
/// elevation through exactly 0°. The shape of the scene of issue 9, scaled for whole-grid
/// reference runs.
fn turrets(b: &mut Builder, rng: &mut impl Rng) {
    let sep = rng.random_range(110.0..140.0f32);
    let step_t = [30.0, 45.0][rng.random_range(0..2)];
    for (k, x) in [(1, -sep / 2.0), (2, sep / 2.0)] {
        let (t, e) = (format!("t{k}"), format!("e{k}"));
        b.joint(
            &t,
            "world",
            [0.0, 1.0, 0.0],
            [x, 0.0, 0.0],
            0.0,
            360.0 - step_t,
            step_t,
            true,
        );
        b.joint(
            &e,
            &t,
            [-1.0, 0.0, 0.0],
            [x, 30.0, 0.0],
            -10.0,
            20.0,
            10.0,
            false,
        );
        b.mesh(
            &format!("H{k}"),
            &t,
            cuboid([x - 24.0, 0.0, -24.0], [x + 24.0, 30.0, 24.0]),
        );
        // Gun: a cylinder along z from the pivot, radius and length chosen so it reaches the
        // other hull at some traverse angles with elevation 0.
        let len = sep - rng.random_range(5.0..30.0);
        b.mesh(
            &format!("G{k}"),
            &e,
            cylinder(2, [x, 30.0, 0.0], 5.0, len, 12),
        );
    }
    b.mesh("P1", "world", cylinder(1, [0.0, 0.0, 55.0], 5.0, 45.0, 10));
    b.mesh(
        "W",
        "world",
        cuboid([-80.0, 0.0, -75.0], [80.0, 40.0, -73.0]),
    );
    let scan = scan_post(rng, [0.0, 0.0, -45.0], 6.0, 40.0, 3.0, 0.4);
    b.points("S", "world", scan);
}

/// Thin plates on two parallel vertical axes: at 0°, 90°, 180° their faces are parallel, some
/// at exactly δ, some just inside, some just outside.
fn plates(b: &mut Builder, rng: &mut impl Rng, delta: f32) {
    let gap = [delta, delta - 0.5, delta + 0.5, 2.0 * delta][rng.random_range(0..4)];
    b.joint(
        "a",
        "world",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        0.0,
        330.0,
        30.0,
        true,
    );
    b.joint(
        "b",
        "world",
        [0.0, 1.0, 0.0],
        [100.0, 0.0, 0.0],
        -90.0,
        90.0,
        15.0,
        false,
    );
    b.joint(
        "c",
        "a",
        [0.0, 0.0, 1.0],
        [0.0, 30.0, 0.0],
        -45.0,
        45.0,
        45.0,
        false,
    );
    // Plate A: 1 mm thick, spanning x ∈ [0, 80], its face at z = 0 … 1.
    b.mesh("A", "a", cuboid([0.0, 0.0, -1.0], [80.0, 40.0, 0.0]));
    // Plate B: parallel to A at the zero pose, separated by `gap` in z.
    b.mesh("B", "b", cuboid([20.0, 0.0, gap], [100.0, 40.0, gap + 1.0]));
    b.mesh("C", "c", cuboid([0.0, 30.0, -3.0], [60.0, 33.0, 3.0]));
    b.mesh(
        "F",
        "world",
        cuboid([-20.0, 0.0, 40.0 + gap], [120.0, 3.0, 41.0 + gap]),
    );
}

/// A dense noisy scan (many duplicates) against an arm sweeping across it.
fn scan(b: &mut Builder, rng: &mut impl Rng) {
    b.joint(
        "s",
        "world",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        0.0,
        350.0,
        10.0,
        true,
    );
    b.joint(
        "l",
        "s",
        [0.0, 0.0, 1.0],
        [0.0, 20.0, 0.0],
        -30.0,
        30.0,
        15.0,
        false,
    );
    b.mesh("Arm", "l", cuboid([0.0, 17.0, -4.0], [90.0, 23.0, 4.0]));
    let post = scan_post(rng, [60.0, 0.0, 0.0], 8.0, 30.0, 2.0, 0.6);
    b.points("Scan", "world", post);
    let post2 = scan_post(rng, [-45.0, 0.0, 45.0], 5.0, 40.0, 2.0, 0.2);
    b.points("Scan2", "world", post2);
}

/// Coaxial cylinders: a faceted shaft turning inside a faceted sleeve just over δ away (their
/// capsules are collinear); a key on the shaft against a fixed stop; a paddle grazing the stop at 0°.
fn coaxial(b: &mut Builder, rng: &mut impl Rng, delta: f32) {
    // The radial gap stays above δ (faceted surfaces put vertex-to-facet distances below a
    // gap of exactly δ at every angle); the capsules are collinear, the hard case for culls.
    let clearance = delta + [2.0, 3.0][rng.random_range(0..2)];
    b.joint(
        "r",
        "world",
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        0.0,
        345.0,
        15.0,
        true,
    );
    b.joint(
        "p",
        "world",
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        -40.0,
        40.0,
        20.0,
        false,
    );
    b.mesh("Shaft", "r", cylinder(0, [-40.0, 0.0, 0.0], 10.0, 80.0, 16));
    b.mesh(
        "Sleeve",
        "world",
        cylinder(0, [-50.0, 0.0, 0.0], 10.0 + clearance, 100.0, 16),
    );
    b.mesh("Key", "r", cuboid([55.0, -3.0, 0.0], [65.0, 3.0, 30.0]));
    b.mesh(
        "Stop",
        "world",
        cuboid([50.0, 20.0, 5.0], [70.0, 35.0, 25.0]),
    );
    // A paddle on a vertical axis whose face grazes the stop at exactly δ at 0°.
    b.mesh(
        "Paddle",
        "p",
        cuboid([70.0 + delta, 20.0, -20.0], [75.0 + delta, 35.0, 40.0]),
    );
}

/// Points on the side of a cylinder along x (radius `r`, from `x0` over `len`) at spacing `h`.
fn cylinder_points(r: f64, x0: f64, len: f64, h: f64) -> Vec<[f64; 3]> {
    let nu = ((std::f64::consts::TAU * r) / h).ceil() as usize;
    let nv = (len / h).ceil() as usize;
    let mut pts = Vec::with_capacity(nu * (nv + 1));
    for i in 0..nu {
        let a = std::f64::consts::TAU * i as f64 / nu as f64;
        for j in 0..=nv {
            pts.push([x0 + len * j as f64 / nv as f64, r * a.cos(), r * a.sin()]);
        }
    }
    pts
}

/// Issue 20 item 4: a scene of long traversals. A dense shaft (points 1.5–2 mm apart on a
/// cylinder 300 mm long) turns inside a dense sleeve just over δ away, tilted a little by a
/// second joint so the shaft's ends graze or cross δ: every leaf of the shaft has leaves of
/// the sleeve within δ, so one configuration's traversal takes 10⁵ and more node-pair steps
/// (the test asserts it), in both kernels. Clearance cap 30–100 mm. Returns the scene file.
pub fn long_traversals(dir: &Path, seed: u64) -> PathBuf {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let delta = 5.0f32;
    let name = format!("long-traversals-{seed}");
    let cap = [30.0, 60.0, 100.0][rng.random_range(0..3)];
    let mut b = Builder::new(dir, &name, delta, delta, cap, [0.0; 3]);
    let h = rng.random_range(1.5..2.0);
    let r = 40.0;
    let gap = delta as f64 + rng.random_range(1.0..2.0);
    b.joint(
        "r",
        "world",
        [1.0, 0.0, 0.0],
        [0.0; 3],
        0.0,
        300.0,
        60.0,
        true,
    );
    b.joint(
        "p",
        "world",
        [0.0, 1.0, 0.0],
        [0.0; 3],
        -0.8,
        0.8,
        0.4,
        false,
    );
    b.points("Shaft", "r", cylinder_points(r, -150.0, 300.0, h));
    b.points("Sleeve", "p", cylinder_points(r + gap, -200.0, 400.0, h));
    b.finish(&name)
}

/// Write scene `kind` with `seed` into `dir`; returns the scene file.
pub fn scene(dir: &Path, kind: &str, seed: u64) -> PathBuf {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let dm = [5.0f32, 6.0][rng.random_range(0..2)];
    let delta = dm; // δ = d_m: the tightest Eq. 2.17 allows (≥ √3/2·d_m).
    let name = format!("adv-{kind}-{seed}");
    let offset = if kind == "far" {
        [4000.0, -2500.0, 7000.0]
    } else {
        [0.0; 3]
    };
    let mut b = Builder::new(dir, &name, delta, dm, 60.0, offset);
    match kind {
        "turrets" | "far" => turrets(&mut b, &mut rng),
        "plates" => plates(&mut b, &mut rng, delta),
        "scan" => scan(&mut b, &mut rng),
        "coaxial" => coaxial(&mut b, &mut rng, delta),
        _ => panic!("unknown kind {kind}"),
    }
    b.finish(&name)
}
