//! `confmap drive` end to end (contract §3, §5): every bundled scenario runs collision-free
//! within the limits, CSV/JSON shapes, bad input → exit 2 naming the field, master–slave on a
//! synthetic 4-D `.cspace`, and the regression pinned for the thesis-as-written failure.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "common/four_d.rs"]
mod four_d;
use confmap::cspace::{Axis, Bitmap, CSpaceFile};
use four_d::synthetic_4d;
use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_confmap"))
}

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn drive_json(path: &Path, extra: &[&str]) -> Value {
    let out = bin()
        .arg("drive")
        .arg(path)
        .arg("--json")
        .args(extra)
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn limits_held(v: &Value, vel: f64, acc: f64, jerk: f64, dt: f64, name: &str) {
    for a in 0..2 {
        let w = v["max_abs_velocity"][a].as_f64().unwrap();
        let ac = v["max_abs_acceleration"][a].as_f64().unwrap();
        let j = v["max_abs_jerk"][a].as_f64().unwrap();
        assert!(w <= vel + jerk * dt * dt, "{name}: axis {a} speed {w}");
        assert!(
            ac <= acc * (1.0 + 1e-9),
            "{name}: axis {a} acceleration {ac}"
        );
        assert!(j <= jerk * (1.0 + 1e-6), "{name}: axis {a} jerk {j}");
    }
}

#[test]
fn every_bundled_scenario_is_collision_free() {
    let mut n = 0;
    let mut paths: Vec<PathBuf> = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for p in paths
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
    {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name == "master_slave.toml" {
            continue; // needs the double-turret file; see master_slave_on_synthetic_4d_cspace
        }
        let v = drive_json(p, &[]);
        assert_eq!(v["collided"], false, "{name}: {v}");
        let text = std::fs::read_to_string(p).unwrap();
        let jerk = if text.contains("jerk = [344.0") {
            344.0
        } else {
            2000.0
        };
        limits_held(&v, 57.3, 114.6, jerk, 0.001, &name);
        assert!(v["steps"].as_u64().unwrap() > 0);
        n += 1;
    }
    assert!(n >= 20, "only {n} scenarios");
}

#[test]
fn worst_cases_do_what_the_thesis_says() {
    let dir = scenarios_dir();
    // Eq. 4.7 for 57.3 °/s, 114.6 °/s², 2000 °/s³ and a 5° obstacle: ⌈19.1…/5⌉ = 4 (text: 3)
    let v = drive_json(&dir.join("narrow_left.toml"), &[]);
    assert_eq!(v["n_c"], 4);
    // adjoining obstacles engage the converging logic
    let v = drive_json(&dir.join("adjoining.toml"), &[]);
    assert!(v["avoiding_steps"].as_u64().unwrap() > 0);
    // emergency: a hatch around the turret, zero commands → it rises out and stops above it
    let v = drive_json(&dir.join("emergency_hatch.toml"), &[]);
    assert!(v["emergency_steps"].as_u64().unwrap() > 0);
    let e = v["final_position"][1].as_f64().unwrap();
    assert!(e > 12.0 && e < 12.0 + 1.0 + 0.05, "final elevation {e}");
    let v = drive_json(&dir.join("emergency_upper.toml"), &[]);
    let e = v["final_position"][1].as_f64().unwrap();
    assert!(e < 38.0 && e > 38.0 - 1.0 - 0.05, "final elevation {e}");
    // position control reaches its last target
    let v = drive_json(&dir.join("position_4_targets.toml"), &[]);
    let p = &v["final_position"];
    assert!(
        (p[0].as_f64().unwrap() + 30.0).abs() < 0.05 && (p[1].as_f64().unwrap() + 5.0).abs() < 0.05,
        "{p}"
    );
}

#[test]
fn csv_has_contract_header_and_one_row_per_step() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("run.csv");
    let out = bin()
        .arg("drive")
        .arg(scenarios_dir().join("narrow_right.toml"))
        .arg("-o")
        .arg(&csv)
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,cmd_t,cmd_e,vel_t,vel_e,acc_t,acc_e,pos_t,pos_e")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, v["steps"].as_u64().unwrap());
    for r in &rows {
        let f: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f.len(), 9);
        assert!(f[7] >= -180.0 && f[7] < 180.0 && f[8] > -20.0 && f[8] < 60.0);
    }
    for key in [
        "collided",
        "steps",
        "max_abs_velocity",
        "max_abs_acceleration",
        "max_abs_jerk",
        "n_c",
        "seconds",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
}

const BASE: &str = r#"dt = 0.001
duration = 1.0
start = [0.0, 10.0]
elevation_range = [-10.0, 60.0]
barrier = [1.0, 1.0]

[limits]
velocity = [57.3, 57.3]
acceleration = [114.6, 114.6]
jerk = [2000.0, 2000.0]
"#;

fn expect_input_error(dir: &Path, name: &str, text: &str, needle: &str) {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    let csv = dir.join(format!("{name}.csv"));
    let out = bin()
        .arg("drive")
        .arg(&p)
        .arg("-o")
        .arg(&csv)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(
        err.contains(needle),
        "{name}: `{err}` does not name `{needle}`"
    );
    assert!(!csv.exists(), "{name}: wrote output on bad input");
}

#[test]
fn bad_input_names_the_field_and_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let steps = "\n[command]\nkind = \"steps\"\nsteps = [[0.0, 10.0, 0.0]]\n";
    let ok = format!("{BASE}{steps}");
    expect_input_error(
        d,
        "zero_limit",
        &ok.replace("velocity = [57.3, 57.3]", "velocity = [57.3, 0.0]"),
        "limits.velocity[1]",
    );
    expect_input_error(
        d,
        "neg_jerk",
        &ok.replace("jerk = [2000.0, 2000.0]", "jerk = [-1.0, 2000.0]"),
        "limits.jerk[0]",
    );
    expect_input_error(
        d,
        "neg_acc",
        &ok.replace(
            "acceleration = [114.6, 114.6]",
            "acceleration = [114.6, -3.0]",
        ),
        "limits.acceleration[1]",
    );
    let obs = |t: &str, e: &str| {
        format!("{BASE}\n[[obstacle]]\ntraverse = {t}\nelevation = {e}\n{steps}")
    };
    expect_input_error(
        d,
        "inverted_t",
        &obs("[25.0, 20.0]", "[-10.0, 30.0]"),
        "obstacle[0].traverse",
    );
    expect_input_error(
        d,
        "inverted_e",
        &obs("[20.0, 25.0]", "[30.0, -10.0]"),
        "obstacle[0].elevation",
    );
    expect_input_error(
        d,
        "outside_e",
        &obs("[20.0, 25.0]", "[-15.0, 30.0]"),
        "obstacle[0].elevation",
    );
    expect_input_error(
        d,
        "outside_t",
        &obs("[170.0, 190.0]", "[-10.0, 30.0]"),
        "obstacle[0].traverse",
    );
    expect_input_error(
        d,
        "floating",
        &obs("[20.0, 25.0]", "[0.0, 30.0]"),
        "lower- or upper-hang",
    );
    expect_input_error(
        d,
        "kind",
        &format!("{BASE}\n[command]\nkind = \"jog\"\nsteps = [[0.0, 1.0, 0.0]]\n"),
        "command.kind",
    );
    expect_input_error(
        d,
        "unknown_field",
        &format!("{BASE}speed = 3\n{steps}"),
        "unknown field",
    );
    expect_input_error(
        d,
        "unknown_cmd_field",
        &format!("{BASE}\n[command]\nkind = \"steps\"\nsteps = [[0.0, 1.0, 0.0]]\nspeeds = 1\n"),
        "speeds",
    );
    expect_input_error(
        d,
        "start_beyond",
        &ok.replace("start = [0.0, 10.0]", "start = [0.0, 70.0]"),
        "start[1]",
    );
    expect_input_error(d, "dt", &ok.replace("dt = 0.001", "dt = 0.0"), "dt");
    // master–slave: not 4-D, axes not in the file
    let two_d = d.join("two.cspace");
    let axes = vec![
        Axis {
            name: "t2".into(),
            min: 0.0,
            step: 2.0,
            count: 180,
            wrap: true,
        },
        Axis {
            name: "e2".into(),
            min: -10.0,
            step: 2.0,
            count: 36,
            wrap: false,
        },
    ];
    CSpaceFile::new(
        "two",
        "",
        5.0,
        None,
        100.0,
        axes,
        Bitmap::new(180 * 36),
        None,
    )
    .write(&two_d)
    .unwrap();
    let master = |file: &str, axes: &str| {
        format!("{BASE}\n[master]\ncspace = \"{file}\"\naxes = {axes}\nslave_at = [120.0, 16.0]\n{steps}")
    };
    expect_input_error(d, "not4d", &master("two.cspace", "[\"t2\", \"e2\"]"), "4-D");
    let four = d.join("four.cspace");
    synthetic_4d(&four);
    expect_input_error(
        d,
        "no_axis",
        &master("four.cspace", "[\"t9\", \"e2\"]"),
        "master.axes[0]",
    );
    expect_input_error(
        d,
        "missing_file",
        &master("nope.cspace", "[\"t2\", \"e2\"]"),
        "nope.cspace",
    );
}

#[test]
fn master_slave_on_synthetic_4d_cspace() {
    let tmp = tempfile::tempdir().unwrap();
    let four = tmp.path().join("four.cspace");
    synthetic_4d(&four);
    let text = std::fs::read_to_string(scenarios_dir().join("master_slave.toml")).unwrap();
    let text = text.replace("../out/double-turret.cspace", "four.cspace");
    assert!(text.contains("cspace = \"four.cspace\""));
    let p = tmp.path().join("master_slave.toml");
    std::fs::write(&p, &text).unwrap();
    let v = drive_json(&p, &[]);
    assert_eq!(v["collided"], false, "{v}");
    assert!(v["regroups"].as_u64().unwrap() >= 1);
    assert!(v["obstacles"].as_u64().unwrap() >= 2, "{v}");
    limits_held(&v, 57.3, 114.6, 2000.0, 0.001, "master_slave");
    // instant multi-driving (§4.4.2): the slave moves; the master's obstacles are regrouped
    let moving = text.replace(
        "max_obstacles = 6",
        "max_obstacles = 6\nslave_steps = [[0.0, 20.0, 1.0], [9.0, -20.0, -1.0]]",
    );
    let p = tmp.path().join("multi.toml");
    std::fs::write(&p, moving).unwrap();
    let v = drive_json(&p, &[]);
    assert_eq!(v["collided"], false, "{v}");
    assert!(v["regroups"].as_u64().unwrap() > 10, "{v}");
}

/// Regression (docs/damping.md, "Thesis as written"): a lower-hang obstacle reaching to
/// within 0.5° of the upper limit. Alg. 4.1 lines 33–36 command the avoiding speed ω_a while
/// the traverse look-ahead touches the obstacle, whatever the elevation look-ahead sees, and
/// ω_a needs δ_e = 1° to stop: the turret rises through the upper limit. The braking guard
/// stops it instead.
#[test]
fn regression_avoiding_rise_through_the_upper_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("tall.toml");
    let text = format!(
        "{}\n[[obstacle]]\ntraverse = [40.0, 45.0]\nelevation = [-10.0, 59.5]\n\n[command]\nkind = \"steps\"\nsteps = [[0.0, 57.3, 0.0]]\n",
        BASE.replace("start = [0.0, 10.0]", "start = [0.0, 50.0]").replace("duration = 1.0", "duration = 4.0")
    );
    std::fs::write(&p, text).unwrap();
    let as_written = drive_json(&p, &["--thesis-only"]);
    assert_eq!(as_written["collided"], true, "{as_written}");
    let fixed = drive_json(&p, &[]);
    assert_eq!(fixed["collided"], false, "{fixed}");
    assert!(fixed["guarded_steps"].as_u64().unwrap() > 0);
}

/// `--plot` writes a PNG of the run: the C-space panel shows the obstacle colour at an
/// obstacle's centre and the trajectory colour along the path.
#[test]
fn plot_draws_obstacles_and_trajectory() {
    let tmp = tempfile::tempdir().unwrap();
    let png_path = tmp.path().join("run.png");
    let out = bin()
        .arg("drive")
        .arg(scenarios_dir().join("narrow_left.toml"))
        .arg("--plot")
        .arg(&png_path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["plot"], png_path.display().to_string());
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let count = |c: [u8; 3]| {
        buf[..info.buffer_size()]
            .chunks(3)
            .filter(|p| *p == c)
            .count()
    };
    assert!(
        count(confmap::render::colormap::OCCUPIED) > 100,
        "no obstacle drawn"
    );
    assert!(
        count(confmap::render::colormap::PATH) > 100,
        "no trajectory drawn"
    );
}

/// The bundled master–slave scenario on the real double-turret C-space (thesis §4.4.1, slave
/// at 120°/16°, master from 200°/21°), built here by the real binary; then with the slave
/// moving (§4.4.2).
#[test]
fn master_slave_on_the_bundled_double_turret() {
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = tmp.path().join("double-turret.cspace");
    let out = bin()
        .args([
            "build",
            root.join("meshes/double_turret/scene.toml")
                .to_str()
                .unwrap(),
            "--backend",
            "cpu",
            "-o",
        ])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(scenarios_dir().join("master_slave.toml")).unwrap();
    let text = text.replace("../out/double-turret.cspace", file.to_str().unwrap());
    let p = tmp.path().join("master_slave.toml");
    std::fs::write(&p, &text).unwrap();
    let v = drive_json(&p, &[]);
    assert_eq!(v["collided"], false, "{v}");
    assert!(v["obstacles"].as_u64().unwrap() >= 1, "{v}");
    limits_held(&v, 57.3, 114.6, 2000.0, 0.001, "master_slave (bundled)");
    let moving = text.replace(
        "max_obstacles = 6",
        "max_obstacles = 6\nslave_steps = [[0.0, 20.0, 1.0], [9.0, -20.0, -1.0]]",
    );
    let p = tmp.path().join("multi.toml");
    std::fs::write(&p, moving).unwrap();
    let v = drive_json(&p, &[]);
    assert_eq!(v["collided"], false, "{v}");
    assert!(v["regroups"].as_u64().unwrap() > 10, "{v}");
}
