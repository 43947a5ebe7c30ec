//! `confmap collision-matrix` (issue 21 item 1): a robot whose answer is known by
//! construction (a pair colliding only in a ~1.4° window of one joint, an always-overlapping
//! pair, far-apart pairs, parent–child pairs, a scene body), the SRDF and JSON through the
//! real binary, and on the bundled dual-arm cell every proven `Never` pair checked at random
//! continuous configurations with the engine's exact per-configuration query. On a real
//! public arm (the Franka panda of `example-robot-data`, when `CONFMAP_URDF_CORPUS` is set)
//! every `Never`, `Always` and `Sometimes` answer is checked against exact f64 mesh distances
//! and the engine on a fine grid (docs/collision_matrix.md, "A public arm").
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use confmap::cspace::Axis;
use confmap::engine::cpu::{to_f32, Prepared};
use confmap::engine::pairs::PairJob;
use confmap::engine::query;
use confmap::engine::CODE_COLLIDE;
use confmap::math::{DIso, Vec3A};
use confmap::math::{DMat3, DVec3, Vec3};
use confmap::matrix::{self, Class, Matrix, Options};
use confmap::scene::primitive::Primitive;
use confmap::scene::urdf::{Geometry, JointKind, Urdf};
use confmap::verify::surface::{self, Surface};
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

/// The known robot (URDF metres, z up; δ = 3 mm, d_m = 2 mm):
/// - `arm` (on `j1`, about z, ±90°) is a 4 mm cube at radius 500 mm;
/// - `post` (fixed to the base) is a 2 × 2 × 20 mm box at radius 500 mm, 60°: the cube passes
///   it, surfaces within δ, over about (2 + 1 + 3)·2/500 rad ≈ 1.4° of `j1` around 60°;
/// - `hub` (fixed to `arm`, so on `j1`) is a 30 mm sphere on the axis, crossing the base's
///   100 × 100 × 20 mm box at every angle: always colliding with `base_link`;
/// - `wall` is a scene body (points) at radius 500 mm, −45°.
fn known_robot(dir: &Path) -> PathBuf {
    let urdf = r#"<?xml version="1.0"?>
<robot name="matrix_bot">
  <link name="base_link"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
  <link name="post"><collision><origin xyz="0.25 0.4330127019 0"/><geometry><box size="0.002 0.002 0.02"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.5 0 0"/><geometry><box size="0.004 0.004 0.004"/></geometry></collision></link>
  <link name="hub"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
  <joint name="post_mount" type="fixed"><parent link="base_link"/><child link="post"/></joint>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1.5707963268" upper="1.5707963268" effort="1" velocity="1"/></joint>
  <joint name="hub_mount" type="fixed"><parent link="arm"/><child link="hub"/></joint>
</robot>
"#;
    std::fs::write(dir.join("bot.urdf"), urdf).unwrap();
    let (c, s) = (
        45f64.to_radians().cos() * 500.0,
        -45f64.to_radians().sin() * 500.0,
    );
    let mut wall = String::new();
    for dz in [-4.0, -2.0, 0.0, 2.0, 4.0] {
        wall.push_str(&format!("{c} {s} {dz}\n"));
    }
    std::fs::write(dir.join("wall.xyz"), wall).unwrap();
    let scene = r#"name = "matrix-test"
safe_distance = 3.0
point_spacing = 2.0

[[robot]]
name = "r"
urdf = "bot.urdf"

[[robot.axis]]
joint = "j1"
min = -10.0
max = 10.0
step = 5.0

[[body]]
name = "wall"
joint = "world"
points = "wall.xyz"
"#;
    let p = dir.join("scene.toml");
    std::fs::write(&p, scene).unwrap();
    p
}

fn class_of(m: &Matrix, a: &str, b: &str) -> (Class, Option<Vec<(usize, f64)>>) {
    let name = |i: usize| match m.fr.link_of[i] {
        Some(l) => m.fr.urdf.links[l].name.clone(),
        None => m.fr.scene.bodies[i].name.clone(),
    };
    let e = m
        .entries
        .iter()
        .find(|e| (name(e.a) == a && name(e.b) == b) || (name(e.a) == b && name(e.b) == a))
        .unwrap_or_else(|| panic!("no pair {a} {b}"));
    (e.class, e.proof.as_ref().and_then(|p| p.example.clone()))
}

fn run(scene: &Path, robot: Option<&str>, step: f64, max_boxes: u64) -> Matrix {
    let opts = Options { step, max_boxes };
    matrix::run(scene, robot, &opts, &indicatif::ProgressBar::hidden()).unwrap()
}

#[test]
fn known_robot_classes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = known_robot(dir.path());
    let m = run(&scene, None, 0.25, 20_000);
    assert_eq!(class_of(&m, "base_link", "arm").0, Class::Adjacent);
    assert_eq!(class_of(&m, "base_link", "post").0, Class::Adjacent);
    assert_eq!(class_of(&m, "arm", "hub").0, Class::Adjacent);
    assert_eq!(class_of(&m, "base_link", "hub").0, Class::Always);
    assert_eq!(class_of(&m, "post", "hub").0, Class::Never);
    assert_eq!(class_of(&m, "hub", "wall").0, Class::Never);
    assert_eq!(class_of(&m, "base_link", "wall").0, Class::Never);
    // The window: seen, with an example inside it.
    for (a, b, at) in [("arm", "post", 60.0), ("arm", "wall", -45.0)] {
        let (c, ex) = class_of(&m, a, b);
        assert_eq!(c, Class::Sometimes, "{a}–{b}");
        let ex = ex.expect("example");
        assert_eq!(ex.len(), 1);
        assert!((ex[0].1 - at).abs() < 1.0, "{a}–{b}: example at {ex:?}");
    }
    let e = m
        .entries
        .iter()
        .find(|e| e.class == Class::Sometimes)
        .unwrap();
    let f = e.fraction().unwrap();
    assert!(f > 0.0 && f < 2.0 / 180.0, "fraction {f}");
}

/// At the default step (window ≈ 1.4°, under 2 steps) the window may be missed by the
/// estimate, but the proof can never call the pair `Never`; neither can any budget.
#[test]
fn narrow_window_is_never_never() {
    let dir = tempfile::tempdir().unwrap();
    let scene = known_robot(dir.path());
    for (step, boxes) in [(1.0, 20_000), (2.0, 20_000), (5.0, 20_000), (1.0, 3)] {
        let m = run(&scene, None, step, boxes);
        let c = class_of(&m, "arm", "post").0;
        assert_ne!(c, Class::Never, "step {step}, {boxes} boxes");
        assert_ne!(c, Class::Always, "step {step}, {boxes} boxes");
    }
}

#[test]
fn cli_srdf_and_json() {
    let dir = tempfile::tempdir().unwrap();
    known_robot(dir.path());
    let (c, out, err) = confmap(
        dir.path(),
        &[
            "collision-matrix",
            "scene.toml",
            "--step",
            "0.25",
            "-o",
            "bot.srdf",
            "--json",
        ],
    );
    assert_eq!(c, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["robot"], "r");
    assert_eq!(v["urdf_robot"], "matrix_bot");
    assert_eq!(v["output"], "bot.srdf");
    let pair = v["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["link1"] == "post" && p["link2"] == "arm")
        .unwrap();
    assert_eq!(pair["class"], "Sometimes");
    assert!((pair["example_deg"]["j1"].as_f64().unwrap() - 60.0).abs() < 1.0);
    let srdf = std::fs::read_to_string(dir.path().join("bot.srdf")).unwrap();
    assert!(srdf.contains("<robot name=\"matrix_bot\">"), "{srdf}");
    assert!(
        srdf.contains("<disable_collisions link1=\"base_link\" link2=\"hub\" reason=\"Always\"/>")
    );
    assert!(srdf.contains("<disable_collisions link1=\"post\" link2=\"hub\" reason=\"Never\"/>"));
    assert!(srdf
        .contains("<disable_collisions link1=\"base_link\" link2=\"arm\" reason=\"Adjacent\"/>"));
    assert!(!srdf.contains("link2=\"arm\" reason=\"Never\""));
    assert!(!srdf.contains("wall"), "scene bodies are not URDF links");
    // The SRDF the matrix wrote is one the scene loader reads back.
    let doc = roxmltree::Document::parse(&srdf).unwrap();
    assert_eq!(
        doc.descendants()
            .filter(|n| n.has_tag_name("disable_collisions"))
            .count(),
        5
    );
    // Human table: one line per pair plus header and summary.
    let (c, out, err) = confmap(dir.path(), &["collision-matrix", "scene.toml"]);
    assert_eq!(c, 0, "{err}");
    assert!(out.contains("base_link") && out.contains("Always"), "{out}");
}

/// `held` in the JSON reports a mimic joint where the loader puts it: multiplier · its held
/// joint + offset (URDF in SI units, the report in mm), not at 0.
#[test]
fn cli_json_reports_mimic_values_with_their_offsets() {
    let dir = tempfile::tempdir().unwrap();
    let p = known_robot(dir.path());
    let urdf = std::fs::read_to_string(dir.path().join("bot.urdf")).unwrap();
    let slides = r#"  <link name="slide1"/>
  <link name="slide2"/>
  <joint name="s1" type="prismatic"><parent link="base_link"/><child link="slide1"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="s2" type="prismatic"><parent link="base_link"/><child link="slide2"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/><mimic joint="s1" multiplier="2" offset="0.005"/></joint>
</robot>"#;
    std::fs::write(
        dir.path().join("bot.urdf"),
        urdf.replace("</robot>", slides),
    )
    .unwrap();
    let scene = std::fs::read_to_string(&p).unwrap();
    let scene = scene.replace(
        "[[robot.axis]]",
        "[robot.hold]\ns1 = 10.0\n\n[[robot.axis]]",
    );
    std::fs::write(&p, scene).unwrap();
    let (c, out, err) = confmap(
        dir.path(),
        &["collision-matrix", "scene.toml", "--step", "1", "--json"],
    );
    assert_eq!(c, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let held = |j: &str| v["held"][j].as_f64().unwrap_or(f64::NAN);
    assert!((held("s1") - 10.0).abs() < 1e-9, "{}", v["held"]);
    // 2 · 0.010 m + 0.005 m = 25 mm.
    assert!((held("s2") - 25.0).abs() < 1e-9, "{}", v["held"]);
}

#[test]
fn cli_refusals() {
    let dir = tempfile::tempdir().unwrap();
    known_robot(dir.path());
    for (args, needle) in [
        (vec!["--step", "0"], "--step"),
        (vec!["--step", "nan"], "--step"),
        (vec!["--max-boxes", "0"], "--max-boxes"),
        (vec!["--robot", "nope"], "--robot `nope`"),
        (vec!["-o", "bot.urdf"], "same file as the input"),
        (vec!["-o", "scene.toml"], "same file as the input"),
    ] {
        let mut a = vec!["collision-matrix", "scene.toml"];
        a.extend(args.iter().copied());
        let (c, _, err) = confmap(dir.path(), &a);
        assert_eq!(c, 2, "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err}");
    }
    // A scene without a robot.
    std::fs::write(
        dir.path().join("plain.toml"),
        "name = \"p\"\nsafe_distance = 1.0\n[[joint]]\nname = \"a\"\nparent = \"world\"\naxis = [0.0, 1.0, 0.0]\npivot = [0.0, 0.0, 0.0]\nmin = 0.0\nmax = 10.0\nstep = 5.0\n",
    )
    .unwrap();
    let (c, _, err) = confmap(dir.path(), &["collision-matrix", "plain.toml"]);
    assert_eq!(c, 2, "{err}");
    assert!(
        err.contains("plain.toml") && err.contains("[[robot]]"),
        "{err}"
    );
}

/// Every pair the bundled dual-arm cell's matrix proves `Never` stays farther than
/// δ + 2r (the samples' margin) at random continuous configurations of its whole joint
/// ranges, by the engine's exact sphere-tree query on poses composed here in f64.
#[test]
fn dual_arm_never_pairs_hold_at_random_configurations() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/dual_arm_cell/scene.toml");
    let m = run(&scene, Some("left"), 1.0, 13_000);
    let sc = &m.fr.scene;
    let prep = Prepared::new(sc);
    let never: Vec<_> = m
        .entries
        .iter()
        .filter(|e| e.class == Class::Never)
        .collect();
    assert!(!never.is_empty(), "no Never pair proven");
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    let (to, back) = (
        DIso::from_translation(-prep.origin),
        DIso::from_translation(prep.origin),
    );
    let limit = (sc.safe_distance + 2.0 * m.cover) as f32;
    for e in never {
        for _ in 0..cases(300) {
            // Random angles over each joint's whole range (the fine grid's ends).
            let angles: Vec<f64> = sc
                .joints
                .iter()
                .map(|j| rng.random_range(j.axis.min..=j.axis.max()))
                .collect();
            let pose = |b: usize| {
                let mut t = DIso::IDENTITY;
                for j in sc.chain(b) {
                    t *= to * sc.joints[j].rotation_f64(angles[j]) * back;
                }
                t
            };
            let t = to_f32(&(pose(e.b).inverse() * pose(e.a)));
            let slack = query::pose_slack(t.translation, Vec3A::ZERO);
            let mut hint = query::NO_HINT;
            let d = query::min_distance(
                &prep.trees[e.a],
                &prep.trees[e.b],
                &t,
                slack,
                limit + 1.0,
                &mut hint,
            );
            assert!(
                d > limit - query::BAND_MM,
                "{} – {}: Never, yet {d} mm ≤ {limit} at {angles:?}",
                sc.bodies[e.a].name,
                sc.bodies[e.b].name
            );
        }
    }
}

/// A budget no machine holds is refused before any work (exit 2, with the estimate).
#[test]
fn huge_budget_is_refused_before_work() {
    let dir = tempfile::tempdir().unwrap();
    known_robot(dir.path());
    // Beyond the flag's range (the numbers door, issue 25): refused by its parser.
    let (c, _, err) = confmap(
        dir.path(),
        &[
            "collision-matrix",
            "scene.toml",
            "--max-boxes",
            "100000000000000",
        ],
    );
    assert_eq!(c, 2, "{err}");
    assert!(
        err.contains("--max-boxes") && err.contains("is not in 1..="),
        "{err}"
    );
    // In range but beyond memory (≥ 64 B a box, 10⁹ boxes a thread): refused with the estimate.
    let (c, _, err) = confmap(
        dir.path(),
        &[
            "collision-matrix",
            "scene.toml",
            "--max-boxes",
            "1000000000",
        ],
    );
    assert_eq!(c, 2, "{err}");
    assert!(
        err.contains("--max-boxes") && err.contains("memory"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------
// A real public arm (issue 21 item 1's acceptance): the Franka panda of PyPI's
// `example-robot-data`, the corpus tests/urdf_corpus.rs loads, gated the same way.

/// δ [mm] and `point_spacing` d_m [mm] of the panda scene (the matrix runs at its default
/// step and budget), and the engine's check grid [deg] (off the matrix's half-degree grid but
/// every 2°): chosen so that the whole test runs in well under a minute on 2 cores
/// (docs/collision_matrix.md).
const PANDA_DELTA: f64 = 10.0;
const PANDA_SPACING: f64 = 10.0;
const PANDA_GRID: f64 = 0.4;

/// Straight to the process's stderr (the harness captures `eprintln!` of passing tests): the
/// skip and the figures must show in every CI log.
fn loud(s: &str) {
    use std::io::Write;
    std::io::stderr().write_all(s.as_bytes()).ok();
}

/// `CONFMAP_URDF_CORPUS`, or a loud skip (a failure under `CONFMAP_REQUIRE_URDF_CORPUS=1`),
/// exactly as tests/urdf_corpus.rs.
fn corpus_or_skip(test: &str) -> Option<PathBuf> {
    let Some(corpus) = std::env::var_os("CONFMAP_URDF_CORPUS").map(PathBuf::from) else {
        let required = std::env::var("CONFMAP_REQUIRE_URDF_CORPUS").is_ok_and(|v| v == "1");
        loud(&format!(
            "\n\
             ************************************************************************\n\
             SKIP tests/collision_matrix.rs {test}:\n\
             CONFMAP_URDF_CORPUS is not set, so the public arm was not checked.\n\
             .ci/run sets it (PyPI example-robot-data).\n\
             ************************************************************************\n"
        ));
        assert!(
            !required,
            "CONFMAP_REQUIRE_URDF_CORPUS=1 but CONFMAP_URDF_CORPUS is not set"
        );
        return None;
    };
    Some(corpus)
}

/// `package://NAME/…` of the corpus (tests/urdf_corpus.rs's mapping): the corpus folder's
/// parent when it is called NAME, else the folder NAME inside the corpus.
fn package_dir(corpus: &Path, name: &str) -> PathBuf {
    match corpus.parent() {
        Some(p) if p.file_name().is_some_and(|f| f == name) => p.to_path_buf(),
        _ => corpus.join(name),
    }
}

fn toml_str(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The panda scene: the URDF by absolute path, its one package mapped.
fn panda_scene(dir: &Path, corpus: &Path) -> (PathBuf, PathBuf) {
    let urdf = corpus.join("panda_description/urdf/panda.urdf");
    assert!(urdf.is_file(), "{urdf:?}: the corpus has no panda");
    let pkg = package_dir(corpus, "example-robot-data");
    let scene = format!(
        "name = \"panda\"\nsafe_distance = {PANDA_DELTA:?}\npoint_spacing = {PANDA_SPACING:?}\n\n\
         [packages]\nexample-robot-data = {}\n\n[[robot]]\nname = \"panda\"\nurdf = {}\n",
        toml_str(&pkg.to_string_lossy()),
        toml_str(&urdf.to_string_lossy())
    );
    let p = dir.join("panda.toml");
    std::fs::write(&p, scene).unwrap();
    (p, urdf)
}

/// A URDF box (centred, `size` [mm]) as 12 triangles.
fn box_triangles(size: DVec3) -> Vec<[DVec3; 3]> {
    let h = size * 0.5;
    let c = |i: usize| {
        DVec3::new(
            if i & 1 == 0 { -h.x } else { h.x },
            if i & 2 == 0 { -h.y } else { h.y },
            if i & 4 == 0 { -h.z } else { h.z },
        )
    };
    // Each face as two triangles over its four corners (bit k fixed).
    let mut out = Vec::new();
    for k in 0..3 {
        for side in [0, 1 << k] {
            let free: Vec<usize> = (0..3).filter(|&i| i != k).map(|i| 1 << i).collect();
            let q = [0, free[0], free[0] | free[1], free[1]].map(|m| c(side | m));
            out.push([q[0], q[1], q[2]]);
            out.push([q[0], q[2], q[3]]);
        }
    }
    out
}

/// Every link's collision geometry as a true surface in its own link frame (verify's
/// surfaces, f64 distances): meshes as the files hold them, scaled and placed by `<origin>`,
/// boxes as their 12 triangles. `None` for a link without collision geometry.
fn link_surfaces(urdf: &Urdf, corpus: &Path) -> Vec<Option<Surface>> {
    urdf.links
        .iter()
        .map(|l| {
            let mut tris: Vec<[Vec3; 3]> = Vec::new();
            for c in &l.collisions {
                let local: Vec<[DVec3; 3]> = match &c.geometry {
                    Geometry::Mesh { filename, scale_mm } => {
                        let rest = filename
                            .strip_prefix("package://")
                            .expect("panda meshes are package:// paths");
                        let (pkg, tail) = rest.split_once('/').unwrap();
                        let m =
                            confmap::scene::mesh::load_mesh(&package_dir(corpus, pkg).join(tail))
                                .unwrap();
                        m.iter()
                            .map(|t| t.map(|v| v.as_dvec3() * *scale_mm))
                            .collect()
                    }
                    Geometry::Shape(Primitive::Box { size }) => box_triangles(*size),
                    Geometry::Shape(s) => panic!("link {}: {s:?} not triangulated here", l.name),
                };
                tris.extend(
                    local
                        .iter()
                        .map(|t| t.map(|v| c.origin.transform_point3(v).as_vec3())),
                );
            }
            (!tris.is_empty()).then(|| Surface::from_triangles(&tris))
        })
        .collect()
}

/// URDF forward kinematics, written here from the URDF's own `<origin>`, `<axis>` and
/// `<mimic>` (not the scene's §1 reduction): link frames at joint values `q` [deg; mm for
/// prismatic], by joint name; a mimic follows its joint.
fn link_poses(urdf: &Urdf, q: &std::collections::HashMap<String, f64>) -> Vec<DIso> {
    let value = |j: usize| -> f64 {
        let jt = &urdf.joints[j];
        match &jt.mimic {
            Some((m, mult, off)) if urdf.joint(m).is_some() => {
                let mk = urdf.joints[urdf.joint(m).unwrap()].kind;
                let si = |k: JointKind| {
                    if k == JointKind::Prismatic {
                        1e-3
                    } else {
                        1f64.to_radians()
                    }
                };
                (mult * q.get(m).copied().unwrap_or(0.0) * si(mk) + off) / si(jt.kind)
            }
            _ => q.get(&jt.name).copied().unwrap_or(0.0),
        }
    };
    let mut pose = vec![DIso::IDENTITY; urdf.links.len()];
    for j in urdf.topological() {
        let jt = &urdf.joints[j];
        let v = value(j);
        let motion = match jt.kind {
            JointKind::Revolute | JointKind::Continuous => {
                DIso::from_mat3(DMat3::from_axis_angle(jt.axis, v.to_radians()))
            }
            JointKind::Prismatic => DIso::from_translation(jt.axis * v),
            _ => DIso::IDENTITY,
        };
        pose[jt.child] = pose[jt.parent] * jt.origin * motion;
    }
    pose
}

/// Uniform random values over every revolute joint's `<limit>` (a continuous one over a full
/// turn), the held joints at their JSON values.
fn random_q(
    urdf: &Urdf,
    held: &serde_json::Map<String, serde_json::Value>,
    rng: &mut impl Rng,
) -> std::collections::HashMap<String, f64> {
    urdf.joints
        .iter()
        .filter_map(|j| {
            if let Some(v) = held.get(&j.name) {
                return Some((j.name.clone(), v.as_f64().unwrap()));
            }
            let (lo, hi) = match (j.kind, j.limit) {
                (JointKind::Revolute, Some(l)) => l,
                (JointKind::Continuous, _) => (-180.0, 180.0),
                _ => return None,
            };
            Some((j.name.clone(), rng.random_range(lo..=hi)))
        })
        .collect()
}

/// Exact surface distance [mm] of links `a`, `b` at link poses `p` (capped at `limit`).
fn exact(s: &[Option<Surface>], p: &[DIso], a: usize, b: usize, limit: f64) -> f64 {
    let (sa, sb) = (s[a].as_ref().unwrap(), s[b].as_ref().unwrap());
    surface::distance(sa, sb, &(p[b].inverse() * p[a]), limit)
}

/// The panda's matrix through the real binary, then every `Never` and `Always` pair against
/// the true surfaces at random off-grid configurations (plus a local descent toward contact
/// from the closest ones) and against the engine on a finer grid, and every `Sometimes`
/// pair's example against the true surfaces.
#[test]
fn public_arm_panda_matrix_holds_on_true_surfaces() {
    let Some(corpus) = corpus_or_skip("public_arm_panda_matrix_holds_on_true_surfaces") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (scene, urdf_path) = panda_scene(dir.path(), &corpus);
    let t0 = Instant::now();
    let (c, out, err) = confmap(dir.path(), &["collision-matrix", "panda.toml", "--json"]);
    let matrix_s = t0.elapsed().as_secs_f64();
    assert_eq!(c, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (urdf, _) = Urdf::load(&urdf_path).unwrap();
    let held = v["held"].as_object().unwrap().clone();
    let delta = v["safe_distance"].as_f64().unwrap();
    assert_eq!(delta, PANDA_DELTA);
    assert_eq!(v["step_deg"].as_f64(), Some(matrix::DEFAULT_STEP));
    let pairs = v["pairs"].as_array().unwrap();
    let link = |p: &serde_json::Value, k: &str| {
        let n = p[k].as_str().unwrap();
        urdf.link(n)
            .unwrap_or_else(|| panic!("{n}: not a panda link"))
    };
    let of = |class: &str| -> Vec<&serde_json::Value> {
        pairs.iter().filter(|p| p["class"] == class).collect()
    };
    let (never, always, sometimes) = (of("Never"), of("Always"), of("Sometimes"));
    // The pairs left checked (Sometimes, Undecided): MoveIt's sampled rule would disable
    // those no random sample sees within δ.
    let checked: Vec<&serde_json::Value> = pairs
        .iter()
        .filter(|p| p["class"] == "Sometimes" || p["class"] == "Undecided")
        .collect();
    let mut seen = vec![false; checked.len()];
    assert!(!never.is_empty(), "no Never pair on the panda: {out}");
    let surfaces = link_surfaces(&urdf, &corpus);
    let mut rng = rand::rngs::StdRng::seed_from_u64(2021);

    // (a) Random continuous configurations over the whole limits, exact f64 distances.
    let samples = cases(400).max(1);
    let t1 = Instant::now();
    let mut closest: Vec<(f64, std::collections::HashMap<String, f64>)> =
        vec![(f64::INFINITY, Default::default()); never.len()];
    let mut never_min = f64::INFINITY;
    for _ in 0..samples {
        let q = random_q(&urdf, &held, &mut rng);
        let p = link_poses(&urdf, &q);
        for (k, e) in never.iter().enumerate() {
            let (a, b) = (link(e, "link1"), link(e, "link2"));
            let d = exact(&surfaces, &p, a, b, f64::INFINITY);
            assert!(
                d > delta,
                "{} – {}: Never, yet the meshes are {d} mm ≤ δ = {delta} apart at {q:?}",
                e["link1"],
                e["link2"]
            );
            never_min = never_min.min(d);
            if d < closest[k].0 {
                closest[k] = (d, q.clone());
            }
        }
        for (k, e) in checked.iter().enumerate() {
            if !seen[k] {
                let (a, b) = (link(e, "link1"), link(e, "link2"));
                seen[k] = exact(&surfaces, &p, a, b, delta * 2.0) <= delta;
            }
        }
        for e in &always {
            let (a, b) = (link(e, "link1"), link(e, "link2"));
            let d = exact(&surfaces, &p, a, b, f64::INFINITY);
            assert!(
                d <= delta,
                "{} – {}: Always, yet the meshes are {d} mm > δ apart at {q:?}",
                e["link1"],
                e["link2"]
            );
        }
    }
    // Then from each Never pair's closest sample, a pattern search toward contact over the
    // pair's own joints (±s on each joint inside its limits, kept when closer; s halves when
    // no move helps), every configuration it visits checked too.
    let descent = cases(400) * 3 / 4;
    let limits = |name: &str| {
        let j = &urdf.joints[urdf.joint(name).unwrap()];
        j.limit.unwrap_or((-180.0, 180.0))
    };
    let mut report = String::new();
    let mut moving_min = (f64::INFINITY, String::new());
    for (k, e) in never.iter().enumerate() {
        let (a, b) = (link(e, "link1"), link(e, "link2"));
        let rel: Vec<String> = e["relative_joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap().to_string())
            .collect();
        let (mut best, mut q) = closest[k].clone();
        let (mut s, mut evals) = (8.0, 0);
        'search: while s >= 1e-3 && !rel.is_empty() {
            let mut improved = false;
            for n in &rel {
                for sign in [-1.0, 1.0] {
                    if evals == descent {
                        break 'search;
                    }
                    let (lo, hi) = limits(n);
                    let mut t = q.clone();
                    t.insert(n.clone(), (q[n] + sign * s).clamp(lo, hi));
                    let d = exact(&surfaces, &link_poses(&urdf, &t), a, b, f64::INFINITY);
                    evals += 1;
                    assert!(
                        d > delta,
                        "{} – {}: Never, yet the meshes are {d} mm ≤ δ = {delta} apart at {t:?}",
                        e["link1"],
                        e["link2"]
                    );
                    if d < best {
                        (best, q, improved) = (d, t, true);
                    }
                }
            }
            if !improved {
                s /= 2.0;
            }
        }
        let name = format!(
            "{}–{}",
            e["link1"].as_str().unwrap(),
            e["link2"].as_str().unwrap()
        );
        report += &format!(
            "  Never {name:<34} {} relative joints: closest {:.3} mm at random, {best:.3} mm after {evals} search steps\n",
            rel.len(),
            closest[k].0
        );
        if !rel.is_empty() && best < moving_min.0 {
            moving_min = (best, name);
        }
    }
    let exact_s = t1.elapsed().as_secs_f64();

    // Every Sometimes example collides on the true surfaces: the engine called its samples
    // (which lie on them) within δ, so the surfaces are within δ, up to the query's band and
    // the f32 placement of the samples (≤ 1e-3 mm at these coordinates).
    let mut example_max = f64::NEG_INFINITY;
    for e in &sometimes {
        let ex = e["example_deg"].as_object().expect("a Sometimes example");
        let mut q = random_q(&urdf, &held, &mut rng);
        for (n, deg) in ex {
            q.insert(n.clone(), deg.as_f64().unwrap());
        }
        let d = exact(
            &surfaces,
            &link_poses(&urdf, &q),
            link(e, "link1"),
            link(e, "link2"),
            f64::INFINITY,
        );
        assert!(
            d <= delta + confmap::verify::TOL_MM + 1e-3,
            "{} – {}: Sometimes example {ex:?} is {d} mm apart (δ = {delta})",
            e["link1"],
            e["link2"]
        );
        example_max = example_max.max(d);
    }

    // (b) The engine on a fine grid: two of each pair's relative joints (all when fewer) at
    // PANDA_GRID (mostly off the matrix's half-step grid) over their whole ranges,
    // every other joint at one random value; each configuration by the engine's own
    // per-configuration query (not the block bound the proof itself rests on).
    let t2 = Instant::now();
    let fine = PANDA_GRID;
    let fr = matrix::full_range::load(&scene, None, fine).unwrap();
    let mut sc = fr.scene.clone();
    let mut prep = Prepared::new(&sc);
    let body = |name: &str| {
        let full = format!("panda/{name}");
        fr.scene.bodies.iter().position(|b| b.name == full).unwrap()
    };
    let (mut grid_configs, mut grid_colliding) = (0usize, 0usize);
    for (e, want_collide) in never
        .iter()
        .map(|e| (e, false))
        .chain(always.iter().map(|e| (e, true)))
    {
        let (a, b) = (
            body(e["link1"].as_str().unwrap()),
            body(e["link2"].as_str().unwrap()),
        );
        let mut rel: Vec<String> = e["relative_joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| format!("panda/{}", j.as_str().unwrap()))
            .collect();
        while rel.len() > 2 {
            rel.remove(rng.random_range(0..rel.len()));
        }
        for j in sc.joints.iter_mut() {
            let full = fr.scene.joints.iter().find(|x| x.name == j.name).unwrap();
            let (lo, hi) = (full.axis.min, full.axis.max());
            j.axis = if rel.contains(&j.name) {
                full.axis.clone()
            } else {
                let x = rng.random_range(lo..=hi);
                Axis {
                    name: j.name.clone(),
                    min: x,
                    step: 1.0,
                    count: 1,
                    wrap: false,
                }
            };
        }
        let (to, back) = (
            DIso::from_translation(-prep.origin),
            DIso::from_translation(prep.origin),
        );
        prep.tables = sc
            .joints
            .iter()
            .map(|j| j.table_f64().iter().map(|r| to * *r * back).collect())
            .collect();
        let mut joints = sc.chain(a);
        joints.extend(sc.chain(b));
        joints.sort();
        joints.dedup();
        let job = PairJob {
            a,
            b,
            joints,
            thr: delta as f32,
        };
        let table = confmap::engine::cpu::eval_pair_per_config(&sc, &prep, &job, None);
        let hits = table
            .codes
            .iter()
            .filter(|&&c| c & CODE_COLLIDE != 0)
            .count();
        grid_configs += table.codes.len();
        let bad = if want_collide {
            table.codes.len() - hits
        } else {
            hits
        };
        assert_eq!(
            bad,
            0,
            "{} – {}: {} on a {fine}° grid of {rel:?}, yet {bad} of {} configurations disagree",
            e["link1"],
            e["link2"],
            e["class"],
            table.codes.len()
        );
        grid_colliding += hits;
    }
    let grid_s = t2.elapsed().as_secs_f64();
    let counts = &v["counts"];
    let unseen: Vec<String> = checked
        .iter()
        .zip(&seen)
        .filter(|(_, &s)| !s)
        .map(|(e, _)| {
            format!(
                "{}–{} ({})",
                e["link1"].as_str().unwrap(),
                e["link2"].as_str().unwrap(),
                e["class"].as_str().unwrap()
            )
        })
        .collect();
    loud(&format!(
        "public arm: panda collision-matrix --step {} (δ {delta} mm, point_spacing {PANDA_SPACING} mm) through the binary: {matrix_s:.1} s, {} pairs: Adjacent {}, Always {}, Never {}, Sometimes {}, Undecided {}\n\
         exact surfaces: {samples} random configurations, then up to {descent} search steps per moving Never pair ({exact_s:.1} s); closest Never pair {never_min:.3} mm at random, {:.3} mm for a moving one after the search ({}), δ = {delta} mm\n\
         {report}\
         {} Sometimes examples: every one within δ on the true surfaces (farthest {example_max:.3} mm)\n\
         MoveIt's sampled rule at these {samples} samples: {} of the {} Sometimes/Undecided pairs never seen within δ, so it would disable them: {}\n\
         engine on a {fine:.4}° grid (two relative joints, the others random): {grid_configs} configurations, {grid_colliding} colliding (Always pairs only), {grid_s:.1} s\n",
        v["step_deg"],
        pairs.len(),
        counts["Adjacent"],
        counts["Always"],
        counts["Never"],
        counts["Sometimes"],
        counts["Undecided"],
        moving_min.0,
        moving_min.1,
        sometimes.len(),
        unseen.len(),
        checked.len(),
        unseen.join(", "),
    ));
}
