//! `confmap bench` through the real binary: suites report their figures as one JSON object,
//! unknown suites are bad usage.

use std::path::Path;
use std::process::Command;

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

#[test]
fn planner_suite_reports_every_method_beside_the_thesis() {
    let d = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/double_turret/scene_5deg.toml");
    let (code, _, err) = confmap(
        d.path(),
        &[
            "build",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "-o",
            "dt5.cspace",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = confmap(
        d.path(),
        &[
            "bench",
            "--planner",
            "--cspace",
            "dt5.cspace",
            "--queries",
            "20",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    let rows = v["planner"]["results"].as_array().unwrap();
    let methods: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(methods, ["rct fast", "rct medium", "rct optimum", "full"]);
    for r in rows {
        assert!(r["mean_seconds"].as_f64().unwrap() > 0.0, "{r}");
    }
    assert_eq!(rows[2]["thesis_mean_seconds"], 23.5874);
    assert!(err.contains("rct optimum"), "human table on stderr: {err}");
}

#[test]
fn unknown_suite_is_bad_usage() {
    let d = tempfile::tempdir().unwrap();
    let (code, out, err) = confmap(d.path(), &["bench", "--suite", "nope", "--json"]);
    assert_eq!(code, 2);
    assert!(
        out.is_empty() && err.contains("unknown suite `nope`"),
        "{err}"
    );
}
