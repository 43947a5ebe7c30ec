//! `confmap verify` (contract §8): planted wrong bits are found, bundled scenes verify with no
//! violation, a path that cuts a corner between free rows collides, conservative advancement
//! is within 1e-3 mm of a dense sampling, the thesis case-study paths are clear.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::Command;

use confmap::cspace::CSpaceFile;
use confmap::scene::Scene;
use confmap::verify::{path, Model};
use serde_json::Value;

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .args(args)
        .output()
        .expect("run confmap");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn json(out: &str) -> Value {
    serde_json::from_str(out).unwrap_or_else(|e| panic!("not one JSON object ({e}): {out}"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn build(scene: &Path, out: &Path, extra: &[&str]) {
    let mut a = vec![
        "build",
        s(scene),
        "--backend",
        "cpu",
        "--clearance",
        "-o",
        s(out),
    ];
    a.extend_from_slice(extra);
    let (code, _, err) = run(&a);
    assert_eq!(code, 0, "build {scene:?}: {err}");
}

/// The bundled dual-arm SCARA on a 15° grid (8×9×8×9 = 5 184 configurations), so
/// `--samples all` is quick.
fn small_scara(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("meshes/dual_arm_scara/scene.toml")).unwrap();
    let link = root().join("meshes/dual_arm_scara/link.stl");
    let mut out = String::new();
    let mut joint = String::new();
    for line in text.lines() {
        let l = line.trim_start();
        if let Some(n) = l.strip_prefix("name = ") {
            joint = n.trim_matches('"').to_string();
        }
        let repl = match (joint.as_str(), l.split(' ').next().unwrap_or("")) {
            (_, "mesh") => format!("mesh = {:?}", s(&link)),
            (_, "step") => "step = 15.0".into(),
            ("a2", "min") => "min = -145.0".into(),
            ("a4", "min") => "min = 30.0".into(),
            _ => line.to_string(),
        };
        out.push_str(&repl);
        out.push('\n');
    }
    let p = dir.join("scara15.toml");
    std::fs::write(&p, out).unwrap();
    p
}

#[test]
fn planted_wrong_bits_are_found() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scara(dir.path());
    let file = dir.path().join("scara15.cspace");
    build(&scene, &file, &[]);
    let (code, out, err) = run(&["verify", s(&scene), s(&file), "--samples", "all", "--json"]);
    assert_eq!(code, 0, "clean file verifies: {err}");
    let v = json(&out);
    assert_eq!(v["samples"], 5184);
    assert_eq!(v["violations"]["false_collision"], 0);
    assert_eq!(v["violations"]["missed_collision"], 0);

    // Plant: the deepest collision becomes free, the freest configuration colliding.
    let mut f = CSpaceFile::read(&file).unwrap();
    let c: Vec<f32> = (0..f.configs())
        .map(|i| f.clearance_at(i).unwrap())
        .collect();
    let deep = (0..c.len())
        .filter(|&i| f.occupancy.get(i))
        .min_by(|&a, &b| c[a].total_cmp(&c[b]))
        .unwrap();
    let free = (0..c.len())
        .filter(|&i| !f.occupancy.get(i))
        .max_by(|&a, &b| c[a].total_cmp(&c[b]))
        .unwrap();
    assert!(c[deep] < 0.5 && c[free] > 50.0, "{} {}", c[deep], c[free]);
    f.occupancy.set(deep, false);
    f.occupancy.set(free, true);
    f.write(&file).unwrap(); // the library's writer: CRCs (and any header checksum) stay right

    let (code, out, err) = run(&["verify", s(&scene), s(&file), "--samples", "all", "--json"]);
    assert_eq!(code, 1, "violations exit 1: {err}");
    let v = json(&out);
    assert_eq!(v["violations"]["false_collision"], 1, "{v}");
    assert_eq!(v["violations"]["missed_collision"], 1, "{v}");
    let grid = f.grid();
    let worst = v["worst"].as_array().unwrap();
    for (i, verdict) in [(deep, "missed_collision"), (free, "false_collision")] {
        let idx: Vec<u64> = grid.unindex(i).iter().map(|&x| x as u64).collect();
        let w = worst
            .iter()
            .find(|w| w["index"] == serde_json::json!(idx))
            .unwrap_or_else(|| panic!("{i} not in worst: {v}"));
        assert_eq!(w["verdict"], verdict, "{w}");
        assert!(w["pair"].is_array() && w["surface_mm"].is_number(), "{w}");
    }
    assert_eq!(
        worst[0]["verdict"], "false_collision",
        "the freest first: {v}"
    );
}

#[test]
fn refuses_another_scene_and_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scara(dir.path());
    let file = dir.path().join("scara15.cspace");
    build(&scene, &file, &[]);
    let other = dir.path().join("edited.toml");
    let mut t = std::fs::read_to_string(&scene).unwrap();
    t.push_str("\n# edited\n");
    std::fs::write(&other, t).unwrap();
    let (code, out, err) = run(&["verify", s(&other), s(&file), "--json"]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty() && err.contains("scene_sha256"), "{err}");
    for (args, needle) in [
        (vec!["--samples", "0"], "--samples"),
        (vec!["--samples", "x"], "--samples"),
        (vec!["--plot", "/tmp/x.png"], "--plot"),
        (vec!["--path", "/nonexistent.csv"], "not both"),
    ] {
        let mut a = vec!["verify", s(&scene), s(&file)];
        a.extend(args);
        let (code, _, err) = run(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err}");
    }
}

/// Every bundled scene (the 2° double turret through its 5° twin: same parts, same poses on a
/// coarser grid), plain and certified, at a small sample count: no violation.
#[test]
fn bundled_scenes_have_no_violation() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "meshes/double_turret/scene_5deg.toml",
            "dt5.cspace",
            vec!["dt5.cspace"],
        ),
        (
            "meshes/dual_arm_scara/scene.toml",
            "scara.cspace",
            vec!["scara.cspace"],
        ),
        (
            "meshes/triple_turret/scene.toml",
            "triple.cspace",
            vec!["triple-pair12.cspace", "triple-pair23.cspace"],
        ),
    ];
    for (scene, target, files) in cases {
        let scene = root().join(scene);
        for certified in [false, true] {
            let extra: &[&str] = if certified { &["--certified"] } else { &[] };
            build(&scene, &dir.path().join(target), extra);
            for f in &files {
                let f = dir.path().join(f);
                let (code, out, err) =
                    run(&["verify", s(&scene), s(&f), "--samples", "300", "--json"]);
                assert_eq!(code, 0, "{f:?} certified {certified}: {err}\n{out}");
                let v = json(&out);
                assert_eq!(v["samples"], 300);
                assert_eq!(
                    v["agree"].as_u64().unwrap() + v["band"].as_u64().unwrap(),
                    300,
                    "{v}"
                );
                if certified {
                    assert!(v["cell_points"].as_u64().unwrap() > 0, "{v}");
                }
            }
        }
    }
}

/// A wavefront OBJ box.
fn box_obj(lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut o = String::new();
    for k in 0..8 {
        let p = [0, 1, 2].map(|a| if k >> a & 1 == 1 { hi[a] } else { lo[a] });
        o += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    // Two triangles per face, 1-based.
    for f in [
        [1, 2, 4, 3],
        [5, 7, 8, 6],
        [1, 5, 6, 2],
        [3, 4, 8, 7],
        [1, 3, 7, 5],
        [2, 6, 8, 4],
    ] {
        o += &format!(
            "f {} {} {}\nf {} {} {}\n",
            f[0], f[1], f[2], f[0], f[2], f[3]
        );
    }
    o
}

/// One arm turning about y on a 90° grid, a post at 45° in its sweep: the rows (0° and 90°)
/// are free, the motion between them is not.
fn corner_scene(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("arm.obj"),
        box_obj([40.0, -10.0, -10.0], [300.0, 10.0, 10.0]),
    )
    .unwrap();
    let c = 200.0 / 2f64.sqrt();
    std::fs::write(
        dir.join("post.obj"),
        box_obj([c - 10.0, -50.0, -c - 10.0], [c + 10.0, 50.0, -c + 10.0]),
    )
    .unwrap();
    let p = dir.join("corner.toml");
    std::fs::write(
        &p,
        r#"name = "corner"
safe_distance = 5.0
point_spacing = 5.0
[[joint]]
name = "t"
parent = "world"
axis = [0.0, 1.0, 0.0]
pivot = [0.0, 0.0, 0.0]
min = 0.0
max = 270.0
step = 90.0
wrap = true
[[body]]
name = "arm"
joint = "t"
mesh = "arm.obj"
[[body]]
name = "post"
joint = "world"
mesh = "post.obj"
"#,
    )
    .unwrap();
    p
}

#[test]
fn corner_cut_between_free_rows_collides() {
    let dir = tempfile::tempdir().unwrap();
    let scene = corner_scene(dir.path());
    let file = dir.path().join("corner.cspace");
    build(&scene, &file, &[]);
    let f = CSpaceFile::read(&file).unwrap();
    assert!(!f.occupancy.get(0) && !f.occupancy.get(1), "both rows free");
    let csv = dir.path().join("p.csv");
    let (code, out, err) = run(&[
        "plan",
        s(&file),
        "--start",
        "0",
        "--target",
        "90",
        "-o",
        s(&csv),
        "--json",
        "--verify",
        s(&scene),
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["grid_steps"], 1, "{v}");
    assert_eq!(v["verified_collides"], true, "{v}");
    let png = dir.path().join("profile.png");
    let (code, out, err) = run(&[
        "verify",
        s(&scene),
        "--path",
        s(&csv),
        "--plot",
        s(&png),
        "--json",
    ]);
    assert_eq!(code, 1, "collides: exit 1: {err}");
    let v = json(&out);
    assert_eq!(v["collides"], true);
    assert!(v["min_clearance_mm"].as_f64().unwrap() < 1e-6, "{v}");
    assert_eq!(v["pair"], serde_json::json!(["arm", "post"]));
    let t = v["at_t_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 18.0, "inside the move (90° at 5 °/s): {t}");
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
}

/// Conservative advancement against a dense sampling of the same motion: never above the
/// sampled minimum by more than 1e-3 mm, and not below the true minimum (the dense minimum
/// minus what the motion can change between two samples).
#[test]
fn advancement_is_within_1e3_of_dense_sampling() {
    let scene = Scene::load(&root().join("meshes/dual_arm_scara/scene.toml")).unwrap();
    let model = Model::new(&scene).unwrap();
    let rows = path::Rows {
        t: vec![0.0, 1.0, 2.0, 3.0],
        angles: vec![
            vec![95.0, -70.0, 70.0, 120.0],
            vec![100.0, -75.0, 75.0, 115.0],
            vec![105.0, -90.0, 80.0, 100.0],
            vec![110.0, -120.0, 85.0, 80.0],
        ],
    };
    let r = path::check(&model, &rows, false);
    let per = 2000;
    let mut dense = f64::INFINITY;
    let mut max_bound: f64 = 0.0;
    for k in 0..3 {
        let d: Vec<f64> = (0..4)
            .map(|j| rows.angles[k + 1][j] - rows.angles[k][j])
            .collect();
        let b: f64 = scene
            .pairs
            .iter()
            .map(|&(a, c)| model.displacement_bound(a, &d) + model.displacement_bound(c, &d))
            .fold(0.0, f64::max);
        max_bound = max_bound.max(b);
        for i in 0..=per {
            let s = i as f64 / per as f64;
            let at: Vec<f64> = (0..4).map(|j| rows.angles[k][j] + s * d[j]).collect();
            dense = dense.min(model.min_distance(&model.poses(&at), f64::INFINITY).0);
        }
    }
    eprintln!("advancement {} mm, dense {dense} mm", r.min_clearance_mm);
    assert!(
        r.min_clearance_mm <= dense + 1e-3,
        "{} > {dense}",
        r.min_clearance_mm
    );
    assert!(
        r.min_clearance_mm >= dense - max_bound / per as f64 - 1e-9,
        "{} far below {dense}",
        r.min_clearance_mm
    );
}

/// The thesis case-study paths on the bundled scenes (the queries of
/// `tests/plan_cli.rs::thesis_case_studies_on_bundled_scenes`, `--method full`), planned on
/// the sample-point C-space: `verify --path` and `plan --verify` agree, and the exit code is
/// the verdict. A grid path is only checked at its rows, so a coarse one may cut a corner
/// (the 5° double turret does, between two free rows); the same query planned on the
/// `--certified` file keeps the surfaces beyond δ − √3/2·d_m.
#[test]
fn thesis_case_study_paths_are_verified() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n);
    let cases = [
        (
            "meshes/double_turret/scene.toml",
            "dt2.cspace",
            "40,-10,160,16",
            "264,0,10,-10",
            false,
        ),
        (
            "meshes/double_turret/scene_5deg.toml",
            "dt5.cspace",
            "40,-10,320,50",
            "300,55,50,-5",
            false,
        ),
        (
            "meshes/double_turret/scene_5deg.toml",
            "dt5c.cspace",
            "40,-10,320,50",
            "300,55,50,-5",
            true,
        ),
        (
            "meshes/dual_arm_scara/scene.toml",
            "scara.cspace",
            "95,-70,70,120",
            "110,-120,85,80",
            false,
        ),
        (
            "meshes/triple_turret/scene.toml",
            "triple.cspace",
            "0,0,0,0,0,0",
            "60,40,240,10,240,0",
            false,
        ),
    ];
    for (scene, file, start, target, certified) in cases {
        let scene = root().join(scene);
        build(
            &scene,
            &out(file),
            if certified { &["--certified"] } else { &[] },
        );
        let files = if file == "triple.cspace" {
            format!(
                "{},{}",
                s(&out("triple-pair12.cspace")),
                s(&out("triple-pair23.cspace"))
            )
        } else {
            s(&out(file)).to_string()
        };
        let csv = out(&format!("{file}.csv"));
        let (code, o, err) = run(&[
            "plan",
            &files,
            "--start",
            start,
            "--target",
            target,
            "-o",
            s(&csv),
            "--json",
            "--verify",
            s(&scene),
        ]);
        assert_eq!(code, 0, "{files}: {err}");
        let v = json(&o);
        let (code, o, err) = run(&["verify", s(&scene), "--path", s(&csv), "--json"]);
        let p = json(&o);
        let collides = p["collides"].as_bool().unwrap();
        assert_eq!(code, collides as i32, "{files}: {err}\n{o}");
        eprintln!(
            "{file}: {start} → {target}: {} moves, min surface clearance {:.3} mm at t = {:.2} s ({}), collides {collides}",
            v["grid_steps"], p["min_clearance_mm"].as_f64().unwrap(), p["at_t_s"], p["pair"]
        );
        assert_eq!(v["verified_collides"], p["collides"]);
        let (a, b) = (
            p["min_clearance_mm"].as_f64().unwrap(),
            v["verified_min_clearance_mm"].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 2e-3, "CSV path and plan agree: {a} {b}");
        if certified {
            // Free certified cells keep the sample points beyond δ along the whole move, so
            // the surfaces beyond δ − √3/2·d_m.
            assert!(a > 5.0 - 3f64.sqrt() / 2.0 * 5.0, "certified path: {p}");
        }
    }
}
