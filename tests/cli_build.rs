//! The real binary on scenes in fresh temp dirs: the happy path, every bad input the contract
//! lists (clear message, exit 2, nothing written), corrupted files for inspect/query, and
//! `confmap bench`.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

#[path = "common/arm.rs"]
mod arm;
mod common;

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

const BOX_STL: &str = arm::PLATE_STL;

/// A two-joint arm over a fixed plate; `patch` edits the TOML text.
fn scene(dir: &Path, patch: impl Fn(String) -> String) -> std::path::PathBuf {
    std::fs::write(dir.join("plate.stl"), BOX_STL).unwrap();
    let text = arm::ARM_SCENE.to_string();
    let p = dir.join("scene.toml");
    std::fs::write(&p, patch(text)).unwrap();
    p
}

#[test]
fn build_inspect_query_happy_path() {
    let d = tempfile::tempdir().unwrap();
    scene(d.path(), |s| s);
    let (code, out, err) = confmap(
        d.path(),
        &[
            "build",
            "scene.toml",
            "--backend",
            "cpu",
            "--clearance",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "configs",
        "colliding",
        "seconds",
        "backend",
        "adapter",
        "output",
        "band",
    ] {
        assert!(v.get(k).is_some(), "build --json lacks `{k}`");
    }
    assert_eq!(v["configs"], 60);
    assert_eq!(v["backend"], "cpu");
    assert!(v["adapter"].is_null());
    assert!(d.path().join("out/arm.cspace").exists());
    let (code, out, _) = confmap(d.path(), &["inspect", "out/arm.cspace", "--json"]);
    assert_eq!(code, 0);
    let h: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "format",
        "version",
        "scene",
        "scene_sha256",
        "safe_distance",
        "axes",
        "sections",
        "colliding",
        "free_fraction",
    ] {
        assert!(h.get(k).is_some(), "inspect --json lacks `{k}`");
    }
    assert_eq!(h["colliding"], v["colliding"]);
    let (code, out, _) = confmap(
        d.path(),
        &["query", "out/arm.cspace", "--at", "-31,14", "--json"],
    );
    assert_eq!(code, 0);
    let q: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(q["index"], serde_json::json!([11, 3]));
    assert_eq!(q["angles"], serde_json::json!([330.0, 15.0]));
    assert!(q["collision"].is_boolean() && q["clearance_mm"].is_number());
    // Bad queries: exit 2.
    for (at, msg) in [
        ("1,2,3", "3 angles given"),
        ("0,45", "outside"),
        ("0,x", "not a number"),
    ] {
        let (code, _, err) = confmap(d.path(), &["query", "out/arm.cspace", "--at", at]);
        assert_eq!(code, 2, "{at}");
        assert!(err.contains(msg), "{at}: {err}");
    }
    // Reference gives the same bits on this small grid.
    let (code, out2, err) = confmap(
        d.path(),
        &[
            "build",
            "scene.toml",
            "--backend",
            "reference",
            "-o",
            "ref.cspace",
            "--json",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out2).unwrap();
    assert_eq!(r["colliding"], v["colliding"]);
}

#[test]
fn bad_scenes_exit_2_and_write_nothing() {
    type Patch = Box<dyn Fn(String) -> String>;
    let cases: Vec<(&str, Patch, &str)> = vec![
        (
            "unknown field",
            Box::new(|s| s.replace("translate = [5.0", "colour = 1\ntranslate = [5.0")),
            "unknown field",
        ),
        (
            "unknown parent",
            Box::new(|s| s.replace("parent = \"j1\"", "parent = \"nope\"")),
            "unknown parent `nope`",
        ),
        (
            "cycle",
            Box::new(|s| s.replace("parent = \"world\"", "parent = \"j2\"")),
            "cycle",
        ),
        (
            "zero axis",
            Box::new(|s| s.replace("axis = [1.0, 0.0, 0.0]", "axis = [0.0, 0.0, 0.0]")),
            "zero vector",
        ),
        (
            "non-integral grid",
            Box::new(|s| s.replace("step = 15.0", "step = 7.0")),
            "not a whole number",
        ),
        (
            "wrap without full turn",
            Box::new(|s| s.replace("max = 330.0", "max = 300.0")),
            "wrap",
        ),
        (
            "unknown joint",
            Box::new(|s| s.replace("joint = \"j2\"", "joint = \"j9\"")),
            "unknown joint `j9`",
        ),
        (
            "missing mesh",
            Box::new(|s| s.replacen("mesh = \"plate.stl\"", "mesh = \"gone.stl\"", 1)),
            "gone.stl: cannot read",
        ),
        (
            "unreadable mesh",
            Box::new(|s| s.replacen("mesh = \"plate.stl\"", "mesh = \"junk.obj\"", 1)),
            "junk.obj",
        ),
        (
            "empty mesh",
            Box::new(|s| s.replacen("mesh = \"plate.stl\"", "mesh = \"empty.stl\"", 1)),
            "no triangles",
        ),
        (
            "NaN coordinates",
            Box::new(|s| s.replacen("mesh = \"plate.stl\"", "points = \"nan.xyz\"", 1)),
            "NaN",
        ),
        (
            "NaN translate",
            Box::new(|s| {
                s.replace(
                    "translate = [5.0, 0.0, 10.0]",
                    "translate = [nan, 0.0, 10.0]",
                )
            }),
            "NaN",
        ),
        (
            "grid too large",
            Box::new(|s| {
                s.replace("step = 30.0", "step = 0.0001")
                    .replace("max = 330.0", "max = 359.9999")
                    .replace("step = 15.0", "step = 0.00001")
                    .replace("max = 30.0", "max = 29.99999")
            }),
            "configurations",
        ),
        (
            "δ below Eq. 2.17",
            Box::new(|s| s.replace("safe_distance = 2.0", "safe_distance = 1.5")),
            "Eq. 2.17",
        ),
        (
            "no point spacing",
            Box::new(|s| s.replace("point_spacing = 2.0\n", "")),
            "point_spacing",
        ),
        (
            "not TOML",
            Box::new(|s| s.replace("name = \"arm\"", "name = ")),
            "scene.toml",
        ),
    ];
    for (what, patch, msg) in cases {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("junk.obj"), "v 1 2\nf 1 2 x\n").unwrap();
        std::fs::write(d.path().join("empty.stl"), "solid e\nendsolid e\n").unwrap();
        std::fs::write(d.path().join("nan.xyz"), "0 0 0\nnan 1 2\n").unwrap();
        scene(d.path(), patch);
        let (code, _, err) = confmap(d.path(), &["build", "scene.toml", "--backend", "cpu"]);
        assert_eq!(code, 2, "{what}: exit {code}, stderr {err}");
        assert!(err.contains(msg), "{what}: message lacks `{msg}`: {err}");
        assert!(
            err.contains("scene.toml")
                || err.contains(".stl")
                || err.contains(".obj")
                || err.contains(".xyz"),
            "{what}: no file named: {err}"
        );
        assert!(!d.path().join("out").exists(), "{what}: wrote output");
    }
}

#[test]
fn bad_usage_and_corrupted_files_exit_2() {
    let d = tempfile::tempdir().unwrap();
    scene(d.path(), |s| s);
    assert_eq!(
        confmap(d.path(), &["build", "scene.toml", "--backend", "fast"]).0,
        2
    );
    assert_eq!(confmap(d.path(), &["nonsense"]).0, 2);
    assert_eq!(
        confmap(d.path(), &["build", "scene.toml", "--backend", "cpu"]).0,
        0
    );
    let good = std::fs::read(d.path().join("out/arm.cspace")).unwrap();
    let mut bad = good.clone();
    let n = bad.len();
    bad[n - 1] ^= 1;
    std::fs::write(d.path().join("crc.cspace"), &bad).unwrap();
    std::fs::write(d.path().join("short.cspace"), &good[..good.len() / 2]).unwrap();
    std::fs::write(d.path().join("magic.cspace"), b"NOTACSPACEFILE__").unwrap();
    for (f, msg) in [
        ("crc.cspace", "CRC-32"),
        ("short.cspace", "truncated"),
        ("magic.cspace", "bad magic"),
        ("none.cspace", "cannot read"),
    ] {
        for cmd in [vec!["inspect", f], vec!["query", f, "--at", "0,0"]] {
            let (code, _, err) = confmap(d.path(), &cmd);
            assert_eq!(code, 2, "{cmd:?}");
            assert!(err.contains(msg) && err.contains(f), "{cmd:?}: {err}");
        }
    }
}

#[test]
fn no_arguments_builds_the_default_scene() {
    // `cargo run --release` alone: build on meshes/double_turret/scene.toml → out/double-turret.cspace.
    let d = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for sub in ["meshes/double_turret", "meshes/parts"] {
        std::fs::create_dir_all(d.path().join(sub)).unwrap();
        for e in std::fs::read_dir(root.join(sub)).unwrap() {
            let e = e.unwrap();
            if e.path().is_file() {
                // (meshes/double_turret/urdf/ is not needed by the default scene)
                std::fs::copy(e.path(), d.path().join(sub).join(e.file_name())).unwrap();
            }
        }
    }
    let (code, _, err) = confmap(d.path(), &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("auto"),
        "auto must say which backend it used: {err}"
    );
    let f = confmap::cspace::CSpaceFile::read(&d.path().join("out/double-turret.cspace")).unwrap();
    assert_eq!(f.configs(), 41_990_400);
}

#[test]
fn grid_too_large_for_memory_exits_2() {
    let d = tempfile::tempdir().unwrap();
    // 3 600 000 × 960 = 3.46e9 configurations: under the loader's 2³² limit, but with clearance
    // about 32 GiB — more than this machine (24 GiB) has.
    scene(d.path(), |s| {
        s.replace("step = 30.0", "step = 0.0001")
            .replace("max = 330.0", "max = 359.9999")
            .replace("max = 30.0", "max = 29.9375")
            .replace("step = 15.0", "step = 0.0625")
    });
    let sc = confmap::scene::Scene::load(&d.path().join("scene.toml")).unwrap();
    let opts = confmap::engine::BuildOptions {
        clearance: true,
        ..Default::default()
    };
    let need = confmap::engine::memory_needed(&sc, &opts);
    let avail = confmap::engine::memory_available().expect("/proc/meminfo");
    assert!(
        need > avail,
        "this test expects less than {need} bytes of memory, found {avail}"
    );
    let (code, _, err) = confmap(
        d.path(),
        &["build", "scene.toml", "--backend", "cpu", "--clearance"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("GiB") && err.contains("scene.toml"), "{err}");
    assert!(!d.path().join("out").exists());
}

// `confmap bench`: suites report their figures as one JSON object; unknown suites are bad usage.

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

/// One build through the real binary with `--json`: (its estimate, its peak RSS [bytes], the
/// report). The peak is the child's own `VmHWM` (`memory.peak_rss_bytes`, read after the file
/// is written): `wait4`'s `ru_maxrss` would not do, as Linux carries the forking test
/// process's resident size (about 80 MiB) into the child's figure across `exec`.
fn build_peak(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> (u64, u64, serde_json::Value) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_confmap"));
    cmd.arg("build")
        .args(args)
        .args(["--json", "-o"])
        .arg(dir.join("x.cspace"))
        .current_dir(dir)
        // A budget the build cannot miss when other tests run beside it (this test checks
        // the estimate, not the refusal).
        .env("CONFMAP_MEMORY_LIMIT", "64GiB");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "build {args:?} failed: {stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let est = v["memory"]["estimate_bytes"]
        .as_u64()
        .expect("memory.estimate_bytes");
    let peak = v["memory"]["peak_rss_bytes"]
        .as_u64()
        .expect("memory.peak_rss_bytes (Linux /proc/self/status)");
    (est, peak, v)
}

/// How far above twice the peak an estimate may lie: the fixed 64 MiB it counts, and room for
/// pair tables the block stage leaves mostly unwritten. A table starts zeroed (free), so the
/// pages of blocks settled free are never touched and never resident: W1's 42 MB gun–gun table
/// counts whole in the estimate (it bounds every scene), while W1's peak RSS is 29.5–31 MiB
/// from run to run, just below the 29.7 MiB that 64 MiB would need.
const TIGHT_SLACK: u64 = 96 << 20;

/// Issue 21 item 4: the memory estimate a build is checked against is an upper bound of its
/// peak RSS and within 2× of it, `peak ≤ estimate ≤ 2·peak + 96 MiB` ([`TIGHT_SLACK`]), on
/// every bundled scene (the 0.5° W6 grid is in `memory_estimates_hold_on_w6`, ignored: 95 s),
/// with clearance, slab and shard variants, on the cpu backend, `auto` (its adapter probe) and
/// on both software GPU adapters.
#[test]
fn memory_estimates_hold_on_bundled_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = confmap(dir.path(), &["scenes", "--extract", "."]);
    assert_eq!(code, 0, "{err}");
    let m = |s: &str| format!("meshes/{s}");
    let w1 = m("double_turret/scene.toml");
    // (arguments, environment)
    type Case<'a> = (Vec<String>, Vec<(&'a str, &'a str)>);
    let mut cases: Vec<Case> = Vec::new();
    let cpu = |s: &str, extra: &[&str]| -> Vec<String> {
        let mut a = vec![s.to_string(), "--backend".into(), "cpu".into()];
        a.extend(extra.iter().map(|x| x.to_string()));
        a
    };
    // Every bundled scene; with clearance all but the URDF twins of the double turret (the
    // same geometry as their TOML scenes) and the SCARA cell (the same shape of tables as the
    // dual-arm cell), to keep CI's time.
    for (s, clearance) in [
        ("double_turret/scene.toml", true),
        ("double_turret/scene_5deg.toml", true),
        ("double_turret/scene_urdf.toml", false),
        ("double_turret/scene_urdf_5deg.toml", false),
        ("dual_arm_cell/scene.toml", true),
        ("dual_arm_scara/scene.toml", false),
        ("triple_turret/scene.toml", true),
        ("triple_turret/scene_6d.toml", true),
    ] {
        cases.push((cpu(&m(s), &[]), vec![]));
        if clearance {
            cases.push((cpu(&m(s), &["--clearance"]), vec![]));
        }
    }
    for extra in [
        &["--slab", "45"][..],
        &["--slab", "45", "--clearance"],
        &["--shard", "1/4"],
        &["--shard", "2/4", "--clearance"],
    ] {
        cases.push((cpu(&w1, extra), vec![]));
    }
    // `auto`: without a hardware GPU it probes the adapters (loading the drivers) and runs the
    // cpu backend; its estimate counts the probe.
    for (s, extra) in [
        ("double_turret/scene_5deg.toml", &[][..]),
        ("dual_arm_cell/scene.toml", &[]),
        ("double_turret/scene.toml", &["--slab", "45"]),
    ] {
        let mut a = vec![m(s), "--backend".into(), "auto".into()];
        a.extend(extra.iter().map(|x| x.to_string()));
        cases.push((a, vec![]));
    }
    common::ensure_runtime_dir();
    for (name, backends) in common::BACKENDS {
        if common::context(name, *backends).is_none() {
            continue; // said loudly by common::context; a failure under CONFMAP_REQUIRE_GPU=1
        }
        let gpu = |s: &str, extra: &[&str]| -> Vec<String> {
            let mut a = vec![s.to_string(), "--backend".into(), "gpu".into()];
            a.extend(extra.iter().map(|x| x.to_string()));
            a
        };
        // Shaders compiled cold (Mesa's disk cache off): the estimate's fixed part covers the
        // driver's compiler, which a warm cache skips (the dual-arm cell under /usr/bin/time:
        // 142 MiB peak cold, 108 MiB warm, 2026-12-23), so a warm run would measure the
        // tightness against less than the estimate is for.
        let env = vec![
            ("WGPU_BACKEND", *name),
            ("MESA_SHADER_CACHE_DISABLE", "true"),
        ];
        cases.push((gpu(&w1, &[]), env.clone()));
        cases.push((gpu(&w1, &["--slab", "90"]), env.clone()));
        cases.push((
            gpu(&m("double_turret/scene_5deg.toml"), &["--clearance"]),
            env.clone(),
        ));
        cases.push((gpu(&m("dual_arm_cell/scene.toml"), &[]), env.clone()));
        cases.push((gpu(&m("triple_turret/scene_6d.toml"), &[]), env));
    }
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    let mut bad = Vec::new();
    // One at a time: the peaks are the builds' own, and the 6-D clearance build holds 2.6 GB.
    for (args, env) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (est, peak, v) = build_peak(dir.path(), &a, env);
        let ok = peak <= est && est <= 2 * peak + TIGHT_SLACK;
        eprintln!(
            "memory: {:<60} {} estimate {:>7.1} MiB, peak {:>7.1} MiB (ratio {:.2}){}",
            format!("{} {}", a.join(" "), env.first().map_or("", |e| e.1)),
            v["backend"],
            mib(est),
            mib(peak),
            est as f64 / peak as f64,
            if ok {
                ""
            } else {
                "  <-- outside peak ≤ estimate ≤ 2·peak + 96 MiB"
            }
        );
        if !ok {
            bad.push(a.join(" "));
        }
    }
    assert!(bad.is_empty(), "estimates outside their bounds: {bad:?}");
}

/// W6 (0.5°, 10.3 G configurations) in its automatic slabs: the estimate holds too
/// (`cargo test -- --ignored memory_estimates_hold_on_w6`; about 100 s quiet).
#[test]
#[ignore]
fn memory_estimates_hold_on_w6() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = confmap(dir.path(), &["scenes", "--extract", "."]);
    assert_eq!(code, 0, "{err}");
    let (est, peak, _) = build_peak(
        dir.path(),
        &["meshes/double_turret/scene_0p5deg.toml", "--backend", "cpu"],
        &[],
    );
    eprintln!("memory: W6 estimate {est} B, peak {peak} B");
    assert!(
        peak <= est && est <= 2 * peak + TIGHT_SLACK,
        "{est} vs {peak}"
    );
}
