//! `confmap collision-matrix` (issue 21 item 1): a robot whose answer is known by
//! construction (a pair colliding only in a ~1.4° window of one joint, an always-overlapping
//! pair, far-apart pairs, parent–child pairs, a scene body), the SRDF and JSON through the
//! real binary, and on the bundled dual-arm cell every proven `Never` pair checked at random
//! continuous configurations with the engine's exact per-configuration query.

use std::path::{Path, PathBuf};
use std::process::Command;

use confmap::engine::cpu::{to_f32, Prepared};
use confmap::engine::query;
use confmap::math::{DIso, Vec3A};
use confmap::matrix::{self, Class, Matrix, Options};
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
            let mut hint = [0u32; 2];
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
