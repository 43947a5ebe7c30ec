//! The real binary: `--backend gpu` on each software backend (same bits as `--backend cpu`,
//! `adapter` in the JSON), a missing adapter (exit 1, what was tried, nothing written), and
//! `--backend auto` (hardware only, else the CPU, saying so).
#![cfg(feature = "gpu")]

mod common;

use std::process::Command;

use confmap::cspace::CSpaceFile;

fn confmap() -> Command {
    common::ensure_runtime_dir();
    Command::new(env!("CARGO_BIN_EXE_confmap"))
}

#[test]
fn gpu_backend_on_each_software_adapter_matches_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::random_scene(dir.path(), 77);
    let cpu_out = dir.path().join("cpu.cspace");
    let st = confmap()
        .args([
            "build",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--clearance",
            "-o",
        ])
        .arg(&cpu_out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let cpu = CSpaceFile::read(&cpu_out).unwrap();
    for &(name, backends) in common::BACKENDS {
        let Some(_ctx) = common::context(name, backends) else {
            continue;
        };
        let out = dir.path().join(format!("{name}.cspace"));
        let run = |clearance: bool| {
            let mut c = confmap();
            c.env("WGPU_BACKEND", name)
                .args([
                    "build",
                    scene.to_str().unwrap(),
                    "--backend",
                    "gpu",
                    "--json",
                    "-o",
                ])
                .arg(&out);
            if clearance {
                c.arg("--clearance");
            }
            c.output().unwrap()
        };
        for clearance in [false, true] {
            let _ = std::fs::remove_file(&out);
            let o = run(clearance);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{name}: {err}");
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
            assert_eq!(v["backend"], "gpu");
            assert!(
                v["adapter"]["name"].as_str().is_some_and(|s| !s.is_empty()),
                "{v}"
            );
            assert_eq!(v["adapter"]["backend"], name);
            // What the context's setup cost, stage by stage (issue 20 item 3), also on stderr.
            for k in ["adapter_s", "device_s", "pipelines_s"] {
                let t = v["adapter"]["setup_s"][k].as_f64();
                assert!(t.is_some_and(|t| (0.0..600.0).contains(&t)), "{k}: {v}");
            }
            assert!(err.contains("setup: adapter "), "{err}");
            let gpu = CSpaceFile::read(&out).unwrap();
            // Random scenes have no configuration in the band (checked in gpu_agreement).
            assert_eq!(v["band"], 0);
            assert_eq!(gpu.occupancy.words(), cpu.occupancy.words(), "{name}");
            if clearance {
                let (g, c) = (
                    gpu.clearance.unwrap(),
                    cpu.clearance.as_ref().unwrap().clone(),
                );
                for (x, y) in g.iter().zip(&c) {
                    let (x, y) = (x.to_f32(), y.to_f32());
                    assert!(
                        (x - y).abs() <= y.abs() * 2f32.powi(-10) + 1e-3,
                        "{name}: {x} vs {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn no_adapter_is_a_clear_runtime_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::random_scene(dir.path(), 78);
    let out = dir.path().join("x.cspace");
    // Metal does not exist on Linux: no adapter at all.
    let o = confmap()
        .env("WGPU_BACKEND", "metal")
        .args(["build", scene.to_str().unwrap(), "--backend", "gpu", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no GPU adapter")
            && err.contains("tried backends metal ")
            && !err.contains("Backends("),
        "{err}"
    );
    assert!(!out.exists());
    for f in std::fs::read_dir(dir.path()).unwrap() {
        let n = f.unwrap().file_name().to_string_lossy().to_string();
        assert!(
            n.ends_with(".xyz") || n.ends_with(".toml"),
            "{n} was written"
        );
    }
}

#[test]
fn auto_uses_cpu_without_a_hardware_adapter() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::random_scene(dir.path(), 79);
    for be in ["metal", "vulkan,gl"] {
        let out = dir.path().join("auto.cspace");
        let o = confmap()
            .env("WGPU_BACKEND", be)
            .args(["build", scene.to_str().unwrap(), "--json", "-o"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(err.contains("backend auto →"), "{err}");
        if v["backend"] == "cpu" {
            assert!(err.contains("auto → cpu"), "{err}");
            assert!(v["adapter"].is_null());
        } else {
            // A hardware adapter exists here: auto must not have picked a software one.
            assert_ne!(v["adapter"]["device_type"], "Cpu", "{v}");
        }
    }
}
