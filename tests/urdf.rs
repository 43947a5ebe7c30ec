//! URDF robots in scenes (contract §7): the bundled double turret from its URDF builds
//! bit-identically to the TOML scene; forward kinematics of random URDFs against an independent
//! f64 composition of their origin/axis transforms; the §7 pair rule; every bad input of §7
//! through the real binary (exit 2, message naming the URDF, the element and what is wrong,
//! nothing written); `confmap scene --json`.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

use confmap::engine::{self, BuildOptions};
use confmap::math::DVec3;
use confmap::scene::Scene;
use rand::{Rng, SeedableRng};

fn cases(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn confmap(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn bits(v: DVec3) -> [u64; 3] {
    v.to_array().map(f64::to_bits)
}

/// Same joints (bitwise axis and pivot, same grids), same points, same pairs (names without the
/// robot prefix).
fn assert_same_scene(toml: &Scene, urdf: &Scene) {
    assert_eq!(toml.joints.len(), urdf.joints.len());
    for (a, b) in toml.joints.iter().zip(&urdf.joints) {
        assert_eq!(format!("dt/{}", a.name), b.name);
        assert_eq!(a.parent, b.parent, "{}", a.name);
        assert_eq!(bits(a.dir), bits(b.dir), "{} axis", a.name);
        assert_eq!(bits(a.pivot), bits(b.pivot), "{} pivot", a.name);
        assert_eq!(a.axis.count, b.axis.count);
        assert_eq!(a.axis.min.to_bits(), b.axis.min.to_bits());
        assert_eq!(a.axis.step.to_bits(), b.axis.step.to_bits());
        assert_eq!(a.axis.wrap, b.axis.wrap);
    }
    assert_eq!(toml.bodies.len(), urdf.bodies.len());
    for (a, b) in toml.bodies.iter().zip(&urdf.bodies) {
        assert_eq!(format!("dt/{}", a.name), b.name);
        assert_eq!(a.joint, b.joint, "{}", a.name);
        let pa: Vec<[u32; 3]> = a
            .points
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        let pb: Vec<[u32; 3]> = b
            .points
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        assert!(pa == pb, "{}: points differ", a.name);
    }
    let names = |s: &Scene| -> Vec<(String, String)> {
        s.pairs
            .iter()
            .map(|&(a, b)| {
                let n = |i: usize| s.bodies[i].name.trim_start_matches("dt/").to_string();
                (n(a), n(b))
            })
            .collect()
    };
    assert_eq!(names(toml), names(urdf));
}

#[test]
fn double_turret_urdf_is_the_toml_scene() {
    for (t, u) in [
        ("scene.toml", "scene_urdf.toml"),
        ("scene_5deg.toml", "scene_urdf_5deg.toml"),
    ] {
        let d = Path::new("meshes/double_turret");
        assert_same_scene(
            &Scene::load(&d.join(t)).unwrap(),
            &Scene::load(&d.join(u)).unwrap(),
        );
    }
}

#[test]
fn double_turret_urdf_builds_bit_identically() {
    let d = Path::new("meshes/double_turret");
    let opts = BuildOptions {
        clearance: true,
        ..Default::default()
    };
    let t = engine::build_cpu(&Scene::load(&d.join("scene_5deg.toml")).unwrap(), &opts);
    let u = engine::build_cpu(
        &Scene::load(&d.join("scene_urdf_5deg.toml")).unwrap(),
        &opts,
    );
    assert!(t.occupancy == u.occupancy, "occupancy differs");
    let (ct, cu) = (t.clearance.unwrap(), u.clearance.unwrap());
    assert!(
        ct.iter().zip(&cu).all(|(a, b)| a.to_bits() == b.to_bits()),
        "clearance differs"
    );
    let colliding = t.occupancy.count_ones();
    eprintln!("5° double turret: {colliding} colliding configurations, URDF and TOML identical");
    assert!(colliding > 0);
}

// ---------------------------------------------------------------------------------------
// Forward kinematics against an independent composition.

/// Rotation about unit `a` by `t` [rad], Rodrigues, written out (not glam's).
fn rodrigues(a: DVec3, t: f64) -> [[f64; 3]; 3] {
    let (s, c) = t.sin_cos();
    let k = 1.0 - c;
    [
        [
            c + a.x * a.x * k,
            a.x * a.y * k - a.z * s,
            a.x * a.z * k + a.y * s,
        ],
        [
            a.y * a.x * k + a.z * s,
            c + a.y * a.y * k,
            a.y * a.z * k - a.x * s,
        ],
        [
            a.z * a.x * k - a.y * s,
            a.z * a.y * k + a.x * s,
            c + a.z * a.z * k,
        ],
    ]
}

fn mul(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn apply(m: [[f64; 3]; 3], v: DVec3) -> DVec3 {
    DVec3::new(
        m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
        m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
        m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
    )
}

/// A rigid transform as (rotation rows, translation).
#[derive(Clone, Copy)]
struct Tf([[f64; 3]; 3], DVec3);

impl Tf {
    const ID: Tf = Tf(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        DVec3::ZERO,
    );
    fn then(self, o: Tf) -> Tf {
        Tf(mul(self.0, o.0), apply(self.0, o.1) + self.1)
    }
    fn point(self, p: DVec3) -> DVec3 {
        apply(self.0, p) + self.1
    }
    fn inverse(self) -> Tf {
        let r = self.0;
        let t = [
            [r[0][0], r[1][0], r[2][0]],
            [r[0][1], r[1][1], r[2][1]],
            [r[0][2], r[1][2], r[2][2]],
        ];
        Tf(t, -apply(t, self.1))
    }
    /// URDF `<origin xyz rpy>`: xyz in mm here, fixed-axis rpy = Rz·Ry·Rx.
    fn origin(xyz_mm: DVec3, rpy: DVec3) -> Tf {
        let r = mul(
            rodrigues(DVec3::Z, rpy.z),
            mul(rodrigues(DVec3::Y, rpy.y), rodrigues(DVec3::X, rpy.x)),
        );
        Tf(r, xyz_mm)
    }
}

struct RandJoint {
    kind: &'static str,
    parent: usize,
    xyz_m: DVec3,
    rpy: DVec3,
    axis: DVec3,
    /// Axis index in the scene, or the held value [deg] (0 when not held).
    axis_index: Option<usize>,
    held: f64,
}

/// A random tree of `n` joints (revolute, continuous, fixed), its URDF, and a scene using it.
fn random_robot(rng: &mut impl Rng, dir: &Path, n: usize) -> (Vec<RandJoint>, DVec3, DVec3) {
    let f = |rng: &mut dyn rand::RngCore, s: f64| (rng.random::<f64>() * 2.0 - 1.0) * s;
    let mut joints = Vec::new();
    let mut n_axes = 0;
    for k in 0..n {
        let kind = ["revolute", "continuous", "fixed"][rng.random_range(0..3)];
        let axis = loop {
            let a = DVec3::new(f(rng, 1.0), f(rng, 1.0), f(rng, 1.0));
            if a.length() > 0.2 {
                break a;
            }
        };
        let is_axis = kind != "fixed" && (n_axes == 0 || rng.random_bool(0.5));
        let held = if kind != "fixed" && !is_axis {
            f(rng, 80.0)
        } else {
            0.0
        };
        joints.push(RandJoint {
            kind,
            parent: if k == 0 { 0 } else { rng.random_range(0..=k) },
            xyz_m: DVec3::new(f(rng, 0.3), f(rng, 0.3), f(rng, 0.3)),
            rpy: DVec3::new(f(rng, 3.1), f(rng, 1.5), f(rng, 3.1)),
            axis,
            axis_index: is_axis.then(|| {
                n_axes += 1;
                n_axes - 1
            }),
            held,
        });
    }
    let base_t = DVec3::new(f(rng, 500.0), f(rng, 500.0), f(rng, 500.0));
    let base_rpy = DVec3::new(f(rng, 180.0), f(rng, 89.0), f(rng, 180.0));
    let mut u = String::from("<robot name=\"r\">\n");
    for l in 0..=n {
        writeln!(
            u,
            "<link name=\"l{l}\"><collision><origin xyz=\"{} {} {}\" rpy=\"0.3 -0.2 0.1\"/><geometry><sphere radius=\"0.004\"/></geometry></collision></link>",
            f(rng, 0.1),
            f(rng, 0.1),
            f(rng, 0.1)
        )
        .unwrap();
    }
    for (k, j) in joints.iter().enumerate() {
        writeln!(
            u,
            "<joint name=\"j{k}\" type=\"{}\"><parent link=\"l{}\"/><child link=\"l{}\"/><origin xyz=\"{:e} {:e} {:e}\" rpy=\"{:e} {:e} {:e}\"/><axis xyz=\"{:e} {:e} {:e}\"/><limit lower=\"-3\" upper=\"3\"/></joint>",
            j.kind, j.parent, k + 1, j.xyz_m.x, j.xyz_m.y, j.xyz_m.z, j.rpy.x, j.rpy.y, j.rpy.z,
            j.axis.x, j.axis.y, j.axis.z
        )
        .unwrap();
    }
    u.push_str("</robot>\n");
    std::fs::write(dir.join("r.urdf"), u).unwrap();
    let mut s = format!(
        "name = \"fk\"\nsafe_distance = 5.0\npoint_spacing = 5.0\n\n[[robot]]\nname = \"r\"\nurdf = \"r.urdf\"\nbase_translate = [{:?}, {:?}, {:?}]\nbase_rpy = [{:?}, {:?}, {:?}]\n\n",
        base_t.x, base_t.y, base_t.z, base_rpy.x, base_rpy.y, base_rpy.z
    );
    // Axes in tree order so a parent axis comes first (joint k's parent link has index ≤ k).
    for (k, j) in joints.iter().enumerate() {
        if j.axis_index.is_some() {
            writeln!(
                s,
                "[[robot.axis]]\njoint = \"j{k}\"\nmin = -160.0\nmax = 160.0\nstep = 40.0\n"
            )
            .unwrap();
        }
    }
    s.push_str("[robot.hold]\n");
    for (k, j) in joints.iter().enumerate() {
        if j.axis_index.is_none() && j.kind != "fixed" {
            writeln!(s, "j{k} = {:?}", j.held).unwrap();
        }
    }
    std::fs::write(dir.join("scene.toml"), s).unwrap();
    (joints, base_t, base_rpy)
}

/// Link `l`'s frame in the world at joint values `q` (per joint, deg; axes only), composed
/// from the URDF's origins and axes.
fn link_frame(j: &[RandJoint], base: Tf, l: usize, q: &dyn Fn(usize) -> f64) -> Tf {
    if l == 0 {
        return base;
    }
    let jt = &j[l - 1];
    let angle = match jt.axis_index {
        Some(_) => q(l - 1),
        None => jt.held,
    };
    let motion = if jt.kind == "fixed" {
        Tf::ID
    } else {
        Tf(
            rodrigues(jt.axis.normalize(), angle.to_radians()),
            DVec3::ZERO,
        )
    };
    link_frame(j, base, jt.parent, q)
        .then(Tf::origin(jt.xyz_m * 1000.0, jt.rpy))
        .then(motion)
}

#[test]
fn forward_kinematics_matches_the_urdf_composition() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let tmp = tempfile::tempdir().unwrap();
    let mut worst = 0.0f64;
    for case in 0..cases(30) {
        let n = rng.random_range(1..=7);
        let (joints, bt, brpy) = random_robot(&mut rng, tmp.path(), n);
        if joints.iter().all(|j| j.axis_index.is_none()) {
            // No C-space axis at all: such a scene is refused (contract §1), nothing to compare.
            let e = Scene::load(&tmp.path().join("scene.toml")).expect_err("no axis");
            assert!(e.to_string().contains("at least one axis"), "{e}");
            continue;
        }
        let scene = Scene::load(&tmp.path().join("scene.toml")).unwrap();
        let base = Tf::origin(bt, brpy * (std::f64::consts::PI / 180.0));
        let axis_joint: Vec<usize> = (0..n).filter(|&k| joints[k].axis_index.is_some()).collect();
        assert_eq!(scene.joints.len(), axis_joint.len());
        for _ in 0..4 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-170.0..170.0)).collect();
            for (b, body) in scene.bodies.iter().enumerate() {
                let l: usize = body.name.trim_start_matches("r/l").parse().unwrap();
                let now = link_frame(&joints, base, l, &|k| q[k]);
                let zero = link_frame(&joints, base, l, &|_| 0.0);
                let moved = now.then(zero.inverse());
                // The scene's kinematics (contract §1): R_1 ∘ … ∘ R_k about world axes.
                let mut t = confmap::math::DIso::IDENTITY;
                for j in scene.chain(b) {
                    let k = axis_joint[j];
                    t *= scene.joints[j].rotation_f64(q[k]);
                }
                for p in body.points.iter().take(8) {
                    let p = p.as_dvec3();
                    let d = (t.transform_point3(p) - moved.point(p)).length();
                    worst = worst.max(d);
                    assert!(d < 1e-6, "case {case}: body {} off by {d} mm", body.name);
                }
            }
        }
    }
    eprintln!("forward kinematics: worst deviation {worst:e} mm");
}

#[test]
fn zero_pose_places_links_by_their_origins() {
    // A sphere centred on each link frame lands where the URDF origins put it.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    let tmp = tempfile::tempdir().unwrap();
    let (joints, bt, brpy) = random_robot(&mut rng, tmp.path(), 5);
    let text = std::fs::read_to_string(tmp.path().join("r.urdf")).unwrap();
    let text = text.replace("rpy=\"0.3 -0.2 0.1\"", "rpy=\"0 0 0\"");
    // Centre every sphere on its link frame.
    let re: Vec<String> = text
        .lines()
        .map(|l| {
            if let Some(i) = l.find("<collision><origin xyz=\"") {
                let j = l[i..].find("\" rpy").unwrap() + i;
                format!("{}<collision><origin xyz=\"0 0 0{}", &l[..i], &l[j..])
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(tmp.path().join("r.urdf"), re.join("\n")).unwrap();
    let scene = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    let base = Tf::origin(bt, brpy * (std::f64::consts::PI / 180.0));
    for body in &scene.bodies {
        let l: usize = body.name.trim_start_matches("r/l").parse().unwrap();
        let c = link_frame(&joints, base, l, &|_| 0.0).1;
        let mean =
            body.points.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / body.points.len() as f64;
        assert!(
            (mean - c).length() < 0.5,
            "{}: centre {mean} vs {c}",
            body.name
        );
        for p in &body.points {
            assert!(((p.as_dvec3() - c).length() - 4.0).abs() < 1e-3);
        }
    }
}

// ---------------------------------------------------------------------------------------
// The pair rule of §7.

const CHAIN: &str = r#"<?xml version="1.0"?>
<robot name="chain">
  <link name="base"><collision><geometry><box size="0.1 0.02 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0.05 0"/><geometry><cylinder radius="0.01" length="0.05"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.01"/></geometry></collision>
                  <collision><origin xyz="0 0.02 0"/><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
  <link name="l3"><collision><geometry><mesh filename="package://parts/plate.stl"/></geometry></collision></link>
  <link name="slide"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="bare"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><origin xyz="0 0.01 0"/><axis xyz="0 1 0"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0.05 0"/><axis xyz="1 0 0"/><limit lower="-1.6" upper="1.6"/></joint>
  <joint name="p1" type="prismatic"><parent link="base"/><child link="slide"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1"/></joint>
  <joint name="fix" type="fixed"><parent link="l3"/><child link="bare"/></joint>
</robot>
"#;

/// 2 mm squares in metres (the plate of `tests/cli_build.rs`, scaled).
const PLATE_STL: &str = "solid b
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.02 0 0
vertex 0 0.02 0
endloop
endfacet
endsolid b
";

const CHAIN_SCENE: &str = r#"name = "chain"
safe_distance = 2.0
point_spacing = 2.0

[packages]
parts = "meshes"

[[robot]]
name = "c"
urdf = "urdf/chain.urdf"
base_translate = [0.0, 0.0, 0.0]
base_rpy = [0.0, 0.0, 0.0]

[[robot.axis]]
joint = "j1"
min = 0.0
max = 330.0
step = 30.0
wrap = true

[[robot.axis]]
joint = "j3"
min = -90.0
max = 90.0
step = 30.0

[robot.hold]
j2 = 20.0
p1 = 50.0
"#;

/// The chain robot in a fresh temp dir; `patch` edits (scene, urdf, srdf) texts.
fn chain_dir(patch: impl Fn(&mut String, &mut String)) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir_all(d.join("urdf")).unwrap();
    std::fs::create_dir_all(d.join("meshes")).unwrap();
    std::fs::write(d.join("meshes/plate.stl"), PLATE_STL).unwrap();
    let (mut s, mut u) = (CHAIN_SCENE.to_string(), CHAIN.to_string());
    patch(&mut s, &mut u);
    std::fs::write(d.join("scene.toml"), s).unwrap();
    std::fs::write(d.join("urdf/chain.urdf"), u).unwrap();
    tmp
}

fn pair_names(s: &Scene) -> Vec<String> {
    s.pairs
        .iter()
        .map(|&(a, b)| format!("{}-{}", s.bodies[a].name, s.bodies[b].name))
        .collect()
}

#[test]
fn pair_rule_of_section_7() {
    let tmp = chain_dir(|_, _| {});
    let s = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    let names: Vec<&str> = s.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["c/base", "c/l1", "c/l2", "c/l3", "c/slide"]);
    let carried: Vec<Option<&str>> = s
        .bodies
        .iter()
        .map(|b| b.joint.map(|j| s.joints[j].name.as_str()))
        .collect();
    // l2 rides on j1 through the held j2; l3 on j3 whose parent axis is j1; base and the
    // held slide are fixed.
    assert_eq!(
        carried,
        [None, Some("c/j1"), Some("c/j1"), Some("c/j3"), None]
    );
    assert_eq!(s.joints[1].parent, Some(0));
    // base–l1, l2–l3 adjacent; l1–l2 rigid; base–slide both fixed (rigid). l1–l3 sit on
    // neighbouring axes but are not adjacent links: checked.
    assert_eq!(
        pair_names(&s),
        [
            "c/base-c/l2",
            "c/base-c/l3",
            "c/l1-c/l3",
            "c/l1-c/slide",
            "c/l2-c/slide",
            "c/l3-c/slide"
        ]
    );
    // The held prismatic joint moved the slide by 50 mm along z.
    let z = s.bodies[4].points.iter().map(|p| p.z as f64).sum::<f64>()
        / s.bodies[4].points.len() as f64;
    assert!((z - 50.0).abs() < 0.5, "slide at z = {z}");
    // A mimic joint follows its held joint: p1 = 0.1 m/rad · j2 + 0.01 m, not its own hold.
    let tmp = chain_dir(|s, u| {
        *s = s.replace("p1 = 50.0\n", "");
        *u = u.replace(
            "<limit lower=\"-0.1\" upper=\"0.1\"/>",
            "<limit lower=\"-0.1\" upper=\"0.1\"/><mimic joint=\"j2\" multiplier=\"0.1\" offset=\"0.01\"/>",
        );
    });
    let m = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    let zm = m.bodies[4].points.iter().map(|p| p.z as f64).sum::<f64>()
        / m.bodies[4].points.len() as f64;
    let want = 1000.0 * (0.1 * 20f64.to_radians() + 0.01);
    assert!(
        (zm - want).abs() < 0.5,
        "mimic slide at z = {zm}, want {want}"
    );
    // SRDF and [[ignore]] (prefixed names) remove pairs.
    let tmp = chain_dir(|s, _| {
        s.push_str("\n[[ignore]]\na = \"c/l3\"\nb = \"c/slide\"\n");
        *s = s.replace("base_rpy", "srdf = \"urdf/chain.srdf\"\nbase_rpy");
    });
    std::fs::write(
        tmp.path().join("urdf/chain.srdf"),
        "<robot name=\"chain\"><disable_collisions link1=\"l3\" link2=\"l1\" reason=\"Never\"/><disable_collisions link1=\"bare\" link2=\"base\"/></robot>",
    )
    .unwrap();
    let s = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    assert_eq!(
        pair_names(&s),
        ["c/base-c/l2", "c/base-c/l3", "c/l1-c/slide", "c/l2-c/slide"]
    );
}

#[test]
fn scene_bodies_can_ride_on_robot_joints() {
    // A [[body]] of the scene on a robot axis follows §1 against the robot's bodies.
    let tmp = chain_dir(|s, _| {
        s.push_str("\n[[body]]\nname = \"tool\"\njoint = \"c/j3\"\nmesh = \"meshes/plate.stl\"\ntranslate = [0.0, 200.0, 0.0]\n");
    });
    let s = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    let pairs = pair_names(&s);
    let with_tool: Vec<&String> = pairs.iter().filter(|p| p.contains("tool")).collect();
    // Same joint as l3, and on the child joint of l1/l2's j1: skipped; base and slide checked.
    assert_eq!(with_tool, ["c/base-tool", "c/slide-tool"]);
}

#[test]
fn scene_json_lists_joints_bodies_pairs() {
    let tmp = chain_dir(|_, _| {});
    let (code, out, err) = confmap(tmp.path(), &["scene", "scene.toml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints"].as_array().unwrap().len(), 2);
    assert_eq!(v["joints"][1]["name"], "c/j3");
    assert_eq!(v["joints"][1]["parent"], "c/j1");
    assert_eq!(v["joints"][1]["grid"]["count"], 7);
    assert_eq!(v["bodies"][2]["joint"], "c/j1");
    assert!(v["bodies"][2]["points"].as_u64().unwrap() > 0);
    assert_eq!(v["pairs"].as_array().unwrap().len(), 6);
    // The pivot of j3: base 10 mm, j2 100 mm up, then 50 mm along y turned 20° about x.
    let piv: Vec<f64> = v["joints"][1]["pivot"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let a = 20f64.to_radians();
    let want = [0.0, 110.0 + 50.0 * a.cos(), 50.0 * a.sin()];
    for k in 0..3 {
        assert!((piv[k] - want[k]).abs() < 1e-9, "{piv:?} vs {want:?}");
    }
    // Plain TOML scenes too.
    let (code, out, _) = confmap(
        Path::new(env!("CARGO_MANIFEST_DIR")),
        &["scene", "meshes/double_turret/scene_5deg.toml", "--json"],
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["bodies"].as_array().unwrap().len(), 9);
    assert_eq!(v["pairs"].as_array().unwrap().len(), 24);
}

// ---------------------------------------------------------------------------------------
// Bad input (contract §7): exit 2, the URDF named with the element and what is wrong, nothing
// written.

fn refuse(name: &str, patch: impl Fn(&mut String, &mut String), want: &[&str]) {
    let tmp = chain_dir(patch);
    let (code, out, err) = confmap(tmp.path(), &["build", "scene.toml", "-o", "out/x.cspace"]);
    assert_eq!(code, 2, "{name}: exit {code}, stderr {err}");
    assert!(out.is_empty(), "{name}: stdout {out}");
    for w in want {
        assert!(err.contains(w), "{name}: `{w}` not in: {err}");
    }
    // docs/urdf.md: every error about a robot starts with the scene and the robot.
    if name != "unknown robot field" {
        assert!(
            err.starts_with("error: scene.toml: [[robot]] `c`: "),
            "{name}: no scene/robot prefix: {err}"
        );
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{name}: not one line: {err}"
        );
    }
    assert!(!tmp.path().join("out").exists(), "{name}: wrote output");
}

#[test]
fn bad_input_is_refused_with_the_urdf_element_named() {
    let u = "chain.urdf";
    refuse("not xml", |_, u| u.truncate(200), &[u, "not a valid URDF"]);
    refuse(
        "not a robot",
        |_, u| *u = "<model/>".into(),
        &[u, "<model>", "<robot>"],
    );
    refuse(
        "unknown axis joint",
        |s, _| *s = s.replace("joint = \"j3\"", "joint = \"j9\""),
        &["[[robot.axis]] #2", "`j9` is not a joint of", u],
    );
    refuse(
        "unknown held joint",
        |s, _| *s = s.replace("j2 = 20.0", "jx = 20.0"),
        &["[robot.hold]", "`jx`", u],
    );
    refuse(
        "unknown parent link",
        |_, u| *u = u.replace("<parent link=\"l2\"/>", "<parent link=\"l9\"/>"),
        &[u, "<joint name=\"j3\">", "unknown parent link `l9`"],
    );
    refuse(
        "axis on a fixed joint",
        |s, _| *s = s.replace("joint = \"j3\"", "joint = \"fix\""),
        &[
            u,
            "<joint name=\"fix\" type=\"fixed\">",
            "cannot be a C-space axis",
        ],
    );
    refuse(
        "axis on a prismatic joint",
        |s, _| {
            *s = s
                .replace("joint = \"j3\"", "joint = \"p1\"")
                .replace("p1 = 50.0", "")
        },
        &[
            u,
            "<joint name=\"p1\" type=\"prismatic\">",
            "cannot be a C-space axis",
        ],
    );
    refuse(
        "axis on a planar joint",
        |s, u| {
            *u = u.replace("type=\"prismatic\"", "type=\"planar\"");
            *s = s
                .replace("joint = \"j3\"", "joint = \"p1\"")
                .replace("p1 = 50.0", "");
        },
        &[u, "type=\"planar\"", "cannot be a C-space axis"],
    );
    refuse(
        "axis outside the limits",
        |s, _| *s = s.replace("min = -90.0\nmax = 90.0", "min = -120.0\nmax = 90.0"),
        &[u, "<joint name=\"j3\"", "outside the joint's <limit>"],
    );
    refuse(
        "wrap on a revolute joint",
        |s, _| {
            *s = s.replace(
                "min = -90.0\nmax = 90.0\nstep = 30.0",
                "min = -90.0\nmax = 90.0\nstep = 30.0\nwrap = true",
            )
        },
        &[
            u,
            "<joint name=\"j3\"",
            "`wrap = true` needs a continuous joint",
        ],
    );
    refuse(
        "held prismatic outside its limits",
        |s, _| *s = s.replace("p1 = 50.0", "p1 = 150.0"),
        &[u, "<joint name=\"p1\"", "outside its <limit>"],
    );
    refuse(
        "missing mesh",
        |_, u| *u = u.replace("package://parts/plate.stl", "package://parts/nothere.stl"),
        &[u, "link `l3`", "nothere.stl", "missing"],
    );
    refuse(
        "mesh path is a folder",
        |_, u| *u = u.replace("package://parts/plate.stl", "../meshes"),
        &[u, "link `l3`", "not a regular file"],
    );
    refuse(
        "package path that climbs out of its package (issue 25)",
        |_, u| {
            *u = u.replace(
                "package://parts/plate.stl",
                "package://parts/../../../etc/passwd",
            )
        },
        &[u, "link `l3`", "leaves its folder", "refused"],
    );
    refuse(
        "unresolvable package",
        |_, u| *u = u.replace("package://parts/", "package://other_pkg/"),
        &[u, "link `l3`", "package://other_pkg", "[packages]"],
    );
    refuse(
        "dae",
        |_, u| *u = u.replace("package://parts/plate.stl", "package://parts/plate.dae"),
        &[u, "link `l3`", "plate.dae", "COLLADA", "convert"],
    );
    refuse(
        "missing urdf",
        |s, _| *s = s.replace("urdf/chain.urdf", "urdf/none.urdf"),
        &["none.urdf", "cannot read"],
    );
    refuse(
        "cycle",
        |_, u| {
            *u = u.replace("<joint name=\"fix\" type=\"fixed\"><parent link=\"l3\"/><child link=\"bare\"/></joint>", "<joint name=\"fix\" type=\"fixed\"><parent link=\"l3\"/><child link=\"bare\"/></joint><joint name=\"back\" type=\"fixed\"><parent link=\"bare\"/><child link=\"base\"/></joint>")
        },
        &[u, "root"],
    );
    refuse(
        "bad origin",
        |_, u| *u = u.replace("<origin xyz=\"0.2 0 0\"/>", "<origin xyz=\"0.2 0\"/>"),
        &[u, "<origin>", "three finite numbers"],
    );
    refuse(
        "negative radius",
        |_, u| {
            *u = u.replace(
                "<sphere radius=\"0.01\"/></geometry></collision>\n",
                "<sphere radius=\"-0.01\"/></geometry></collision>\n",
            )
        },
        &[u, "<sphere>", "must be > 0"],
    );
    refuse(
        "link name unfit for a body name",
        |_, u| *u = u.replace("\"l3\"", "\"l 3\""),
        &[u, "link `l 3`", "must match"],
    );
    refuse(
        "child of two joints",
        |_, u| *u = u.replace("<child link=\"bare\"/>", "<child link=\"l2\"/>"),
        &[u, "<joint name=\"fix\">", "already the child of joint `j2`"],
    );
    refuse(
        "axis on a floating joint",
        |s, u| {
            *u = u.replace("type=\"prismatic\"", "type=\"floating\"");
            *s = s
                .replace("joint = \"j3\"", "joint = \"p1\"")
                .replace("p1 = 50.0", "");
        },
        &[u, "type=\"floating\"", "cannot be a C-space axis"],
    );
    refuse(
        "bad box size",
        |_, u| *u = u.replace("<box size=\"0.1 0.02 0.1\"/>", "<box size=\"0.1 0.02\"/>"),
        &[u, "<box>", "`size`", "three finite numbers"],
    );
    refuse(
        "mimic of an axis",
        |_, u| {
            *u = u.replace(
                "<limit lower=\"-0.1\" upper=\"0.1\"/>",
                "<limit lower=\"-0.1\" upper=\"0.1\"/><mimic joint=\"j1\"/>",
            )
        },
        &[u, "<joint name=\"p1\" type=\"prismatic\">", "mimics `j1`"],
    );
    refuse(
        "missing srdf",
        |s, _| *s = s.replace("base_rpy", "srdf = \"urdf/bad.srdf\"\nbase_rpy"),
        &["bad.srdf", "cannot read"],
    );
    refuse(
        "unknown robot field",
        |s, _| *s = s.replace("base_rpy", "base_rotation"),
        &["scene.toml", "base_rotation"],
    );
    refuse(
        "axis order",
        |s, _| {
            let a = "[[robot.axis]]\njoint = \"j1\"\nmin = 0.0\nmax = 330.0\nstep = 30.0\nwrap = true\n\n";
            *s = s.replace(a, "") + "\n" + a;
            // move [robot.hold] last again
            *s = s.replace("[robot.hold]\nj2 = 20.0\np1 = 50.0\n", "")
                + "[robot.hold]\nj2 = 20.0\np1 = 50.0\n";
        },
        &[u, "<joint name=\"j3\"", "before the axis above it"],
    );
}

#[test]
fn srdf_with_unknown_link_is_refused() {
    let tmp = chain_dir(|s, _| *s = s.replace("base_rpy", "srdf = \"urdf/chain.srdf\"\nbase_rpy"));
    std::fs::write(
        tmp.path().join("urdf/chain.srdf"),
        "<robot name=\"chain\">\n<disable_collisions link1=\"l1\" link2=\"nolink\"/></robot>",
    )
    .unwrap();
    let (code, _, err) = confmap(tmp.path(), &["build", "scene.toml", "-o", "out/x.cspace"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("chain.srdf:2")
            && err.contains("<disable_collisions>")
            && err.contains("`nolink`"),
        "{err}"
    );
    assert!(!tmp.path().join("out").exists());
}

#[test]
fn dual_arm_cell_is_as_documented() {
    let s = Scene::load(Path::new("meshes/dual_arm_cell/scene.toml")).unwrap();
    let axes: Vec<(&str, usize)> = s
        .joints
        .iter()
        .map(|j| (j.name.as_str(), j.axis.count))
        .collect();
    assert_eq!(
        axes,
        [
            ("left/joint_1", 37),
            ("left/joint_2", 19),
            ("right/joint_1", 37),
            ("right/joint_2", 19)
        ]
    );
    assert_eq!(s.bodies.len(), 14);
    // URDF z turned to the scene's y: the base joints turn about y.
    assert!((s.joints[0].dir - DVec3::Y).length() < 1e-12);
    assert!((s.joints[2].dir - DVec3::Y).length() < 1e-12);
    let has = |a: &str, b: &str| {
        s.pairs.iter().any(|&(x, y)| {
            let (x, y) = (&s.bodies[x].name, &s.bodies[y].name);
            (x == a && y == b) || (x == b && y == a)
        })
    };
    // SRDF-disabled (proven Never), adjacent and rigid pairs are skipped; non-adjacent links
    // on neighbouring axes are checked (`link_1`–`link_3` collides in parts of the full
    // ranges, so the SRDF no longer disables it).
    assert!(!has("left/base_link", "left/link_2"));
    assert!(has("left/link_1", "left/link_3"));
    assert!(!has("left/link_1", "left/link_2"));
    assert!(!has("left/link_2", "left/link_5"));
    assert!(has("left/link_1", "left/link_4"));
    assert!(has("left/link_6", "right/link_6"));
    let out = engine::build_cpu(&s, &BuildOptions::default());
    let n = out.occupancy.count_ones();
    eprintln!(
        "dual-arm cell: {n} of {} configurations collide",
        out.occupancy.len()
    );
    assert!(n > 0 && n < out.occupancy.len() / 2);
}

#[test]
fn unexpanded_xacro_is_refused_as_xacro() {
    let u = "chain.urdf";
    // The Husky's IMU origin, as people paste it from a .urdf.xacro.
    refuse(
        "xacro substitution",
        |_, u| {
            *u = u.replace(
                "<origin xyz=\"0.2 0 0\"/>",
                "<origin xyz=\"$(optenv HUSKY_IMU_XYZ 0.19 0 0.149)\"/>",
            )
        },
        &[
            u,
            "<origin>",
            "`xyz` = \"$(optenv HUSKY_IMU_XYZ 0.19 0 0.149)\"",
            "xacro, not URDF",
            "xacro urdf/chain.urdf > urdf/chain.urdf.urdf",
        ],
    );
    refuse(
        "xacro property",
        |_, u| {
            *u = u.replace(
                "<box size=\"0.01 0.01 0.01\"/>",
                "<box size=\"${s} 0.01 0.01\"/>",
            )
        },
        &[u, "<box>", "`size`", "xacro, not URDF"],
    );
    refuse(
        "xacro element",
        |_, u| {
            *u = u.replace(
                "<robot name=\"chain\">",
                "<robot name=\"chain\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\"><xacro:property name=\"s\" value=\"1\"/>",
            )
        },
        &[
            u,
            "<xacro:property>",
            "xacro, not URDF",
            "xacro urdf/chain.urdf",
        ],
    );
    refuse(
        "xacro prefix undeclared",
        |_, u| {
            *u = u.replace(
                "<link name=\"bare\"/>",
                "<xacro:include filename=\"x.xacro\"/><link name=\"bare\"/>",
            )
        },
        &[
            u,
            "not a valid URDF",
            "xacro, not URDF",
            "xacro urdf/chain.urdf",
        ],
    );
}

#[test]
fn malformed_mesh_scale_stays_refused() {
    let u = "chain.urdf";
    refuse(
        "four-number scale",
        |_, u| {
            *u = u.replace(
                "package://parts/plate.stl\"/>",
                "package://parts/plate.stl\" scale=\"1 1 1 1\"/>",
            )
        },
        &[u, "<mesh>", "`scale` = \"1 1 1 1\"", "three finite numbers"],
    );
    refuse(
        "zero scale",
        |_, u| {
            *u = u.replace(
                "package://parts/plate.stl\"/>",
                "package://parts/plate.stl\" scale=\"1 0 1\"/>",
            )
        },
        &[u, "<mesh>", "link `l3`", "`scale` = \"1 0 1\"", "zero"],
    );
}

/// Mean of a body's points.
fn centre(s: &Scene, body: &str) -> DVec3 {
    let b = s.bodies.iter().find(|b| b.name == body).unwrap();
    b.points.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / b.points.len() as f64
}

#[test]
fn urdfs_as_published_load() {
    // A negative scale mirrors (example-robot-data's Talos, Tiago): the plate at x, y ∈ [0, 20]
    // mm lands at x ∈ [-20, 0].
    let plain = Scene::load(&chain_dir(|_, _| {}).path().join("scene.toml")).unwrap();
    let tmp = chain_dir(|_, u| {
        *u = u.replace(
            "package://parts/plate.stl\"/>",
            "package://parts/plate.stl\" scale=\"-1 1 1\"/>",
        )
    });
    let mirrored = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    let (a, b) = (centre(&plain, "c/l3"), centre(&mirrored, "c/l3"));
    assert!(a.x > 5.0 && (a.x + b.x).abs() < 1e-3, "{a} vs {b}");
    // `package:///pkg/…` (Talos) resolves as `package://pkg/…`.
    let tmp = chain_dir(|_, u| *u = u.replace("package://parts/", "package:///parts/"));
    let s = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    assert_eq!(centre(&s, "c/l3"), a);
    // A mimic of a joint the URDF lacks is an ordinary joint (alex_psyonic_hands): held.
    let tmp = chain_dir(|_, u| {
        *u = u.replace(
            "<limit lower=\"-0.1\" upper=\"0.1\"/>",
            "<limit lower=\"-0.1\" upper=\"0.1\"/><mimic joint=\"index_q1\" multiplier=\"2\"/>",
        )
    });
    let s = Scene::load(&tmp.path().join("scene.toml")).unwrap();
    assert!((centre(&s, "c/slide").z - 50.0).abs() < 0.5);
    // Floating, planar and spherical joints stay at their zero pose when they are no axis,
    // held at 0 too; the slide then sits at its <origin>, z = 0.
    for kind in ["floating", "planar", "spherical"] {
        for hold in ["", "p1 = 0.0\n"] {
            let tmp = chain_dir(|s, u| {
                *u = u.replace("type=\"prismatic\"", &format!("type=\"{kind}\""));
                *s = s.replace("p1 = 50.0\n", hold);
            });
            let (code, out, err) = confmap(tmp.path(), &["scene", "scene.toml", "--json"]);
            assert_eq!(code, 0, "{kind} {hold:?}: {err}");
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            assert_eq!(v["bodies"][4]["name"], "c/slide");
            let s = Scene::load(&tmp.path().join("scene.toml")).unwrap();
            assert!(centre(&s, "c/slide").z.abs() < 0.5, "{kind}");
        }
    }
}

#[test]
fn multi_dof_joints_are_refused_as_axes_or_held_off_zero() {
    let u = "chain.urdf";
    for kind in ["floating", "planar", "spherical"] {
        let ty = format!("<joint name=\"p1\" type=\"{kind}\">");
        refuse(
            &format!("axis on a {kind} joint"),
            |s, u| {
                *u = u.replace("type=\"prismatic\"", &format!("type=\"{kind}\""));
                *s = s
                    .replace("joint = \"j3\"", "joint = \"p1\"")
                    .replace("p1 = 50.0", "");
            },
            &[
                u,
                &ty,
                "cannot be a C-space axis",
                "more than one degree of freedom",
            ],
        );
        refuse(
            &format!("{kind} held off zero"),
            |_, u| *u = u.replace("type=\"prismatic\"", &format!("type=\"{kind}\"")),
            &[u, &ty, "held at 50", "only be held at 0"],
        );
    }
    refuse(
        "unknown joint type",
        |_, u| *u = u.replace("type=\"prismatic\"", "type=\"ball\""),
        &[
            u,
            "<joint name=\"p1\">",
            "unknown joint type `ball`",
            "spherical",
        ],
    );
}

#[test]
fn build_names_the_pair_that_collides_everywhere() {
    // A speck where j1's axis (y) leaves l1's cylinder (along z, radius 10 mm about y = 60
    // mm): a point on the axis stays put as j1 turns, so c/l1 – speck collides at every
    // configuration.
    let tmp = chain_dir(|s, _| {
        s.push_str("\n[[body]]\nname = \"speck\"\njoint = \"world\"\nmesh = \"meshes/plate.stl\"\ntranslate = [0.0, 70.0, 0.0]\n");
    });
    let gpu_required = std::env::var("CONFMAP_REQUIRE_GPU").is_ok_and(|v| v == "1");
    for extra in [
        &["--backend", "cpu"][..],
        &["--backend", "cpu", "--slab", "3"],
        &["--backend", "gpu"],
    ] {
        let mut args = vec!["build", "scene.toml", "-o", "x.cspace", "--json"];
        args.extend(extra);
        let (code, out, err) = confmap(tmp.path(), &args);
        if extra[1] == "gpu" && code != 0 && !gpu_required {
            eprintln!("!!! skipping the gpu backend (no adapter here): {err}");
            continue;
        }
        assert_eq!(code, 0, "{extra:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(
            v["always_colliding"],
            serde_json::json!([{"a": "c/l1", "b": "speck"}]),
            "{extra:?}"
        );
        assert_eq!(v["colliding"], v["configs"], "{extra:?}");
        for w in [
            "pair `c/l1` – `speck` collides at every configuration",
            "[[ignore]] entry in the scene (a = \"c/l1\", b = \"speck\")",
            "<disable_collisions",
            "confmap collision-matrix scene.toml",
        ] {
            assert!(err.contains(w), "{extra:?}: `{w}` not in {err}");
        }
    }
    // The reference backend has no pair tables: it cannot tell (null).
    let (code, out, _) = confmap(
        tmp.path(),
        &[
            "build",
            "scene.toml",
            "-o",
            "x.cspace",
            "--json",
            "--backend",
            "reference",
        ],
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["always_colliding"].is_null());
    // The chain as it is: no such pair, nothing said.
    let tmp = chain_dir(|_, _| {});
    let (code, out, err) = confmap(
        tmp.path(),
        &[
            "build",
            "scene.toml",
            "-o",
            "x.cspace",
            "--json",
            "--backend",
            "cpu",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["always_colliding"], serde_json::json!([]));
    assert!(!err.contains("every configuration"), "{err}");
}
