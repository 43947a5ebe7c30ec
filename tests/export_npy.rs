//! `export --format npy`: read the arrays back by parsing the `.npy` header in Rust and compare
//! every element with the `.cspace` file; additionally with numpy when python3 has it.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

mod export_common;

use std::process::Command;

use confmap::cspace::CSpaceFile;
use confmap::export::npy::parse_npy_header;
use export_common::*;

fn export(dir: &std::path::Path, f: &mut CSpaceFile) -> (CSpaceFile, std::path::PathBuf) {
    let p = write(dir, "in.cspace", f);
    let f = CSpaceFile::read(&p).unwrap();
    let o = confmap(
        dir,
        &[
            "export",
            "in.cspace",
            "--format",
            "npy",
            "-o",
            "npy",
            "--json",
        ],
    );
    expect_code(&o, 0);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "npy");
    (f, dir.join("npy"))
}

#[test]
fn npy_round_trip_with_and_without_clearance() {
    let cases = vec![
        (double_turret_axes(30.0), true),
        (
            vec![
                axis("t", 0.0, 5.0, 72, true),
                axis("e", -10.0, 5.0, 15, false),
            ],
            false,
        ),
        (vec![axis("a", 0.0, 1.0, 65, false)], true),
    ];
    for (k, (axes, clr)) in cases.into_iter().enumerate() {
        let tmp = tempfile::tempdir().unwrap();
        let (f, out) = export(tmp.path(), &mut random_bits(axes.clone(), k as u64, clr));
        let shape: Vec<usize> = axes.iter().map(|a| a.count).collect();

        let occ = std::fs::read(out.join("occupancy.npy")).unwrap();
        let h = parse_npy_header(&occ).unwrap();
        assert_eq!(
            (h.descr.as_str(), h.fortran_order, &h.shape),
            ("|u1", false, &shape)
        );
        let data = &occ[h.data_start..];
        assert_eq!(data.len(), f.configs());
        for (i, &b) in data.iter().enumerate() {
            assert_eq!(b, f.occupancy.get(i) as u8, "occupancy element {i}");
        }

        let clr_path = out.join("clearance.npy");
        assert_eq!(clr_path.exists(), clr);
        if clr {
            let c = std::fs::read(&clr_path).unwrap();
            let h = parse_npy_header(&c).unwrap();
            assert_eq!((h.descr.as_str(), &h.shape), ("<f2", &shape));
            let want = f.clearance.as_ref().unwrap();
            for (i, ch) in c[h.data_start..].chunks_exact(2).enumerate() {
                assert_eq!(
                    half::f16::from_le_bytes([ch[0], ch[1]]).to_bits(),
                    want[i].to_bits(),
                    "clearance {i}"
                );
            }
        }

        let axes_json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("axes.json")).unwrap()).unwrap();
        let back: Vec<confmap::cspace::Axis> =
            serde_json::from_value(axes_json["axes"].clone()).unwrap();
        assert_eq!(back, axes);
        assert_eq!(axes_json["shape"], serde_json::json!(shape));
        assert_eq!(
            axes_json["occupancy"]["crc32_cspace_section"],
            f.header.sections["occupancy"]["crc32"]
        );
        assert_eq!(axes_json["clearance"].is_null(), !clr);

        numpy_check(&out, &f);
    }
}

/// With numpy (optional): load both arrays and compare them with the packed bits.
fn numpy_check(out: &std::path::Path, f: &CSpaceFile) {
    let has_numpy = Command::new("python3")
        .args(["-c", "import numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_numpy {
        // CI sets CONFMAP_REQUIRE_NUMPY=1 (and installs numpy): the skip is impossible there.
        assert!(
            std::env::var_os("CONFMAP_REQUIRE_NUMPY").is_none_or(|v| v == "0"),
            "CONFMAP_REQUIRE_NUMPY is set but python3 cannot import numpy"
        );
        // Straight to stderr, not through the test harness' capture, so it shows on success.
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "!!! export_npy: python3 with numpy not available: SKIPPING the numpy cross-check \
             (the Rust .npy parse still ran); `pip install numpy` enables it !!!"
        );
        return;
    }
    let script = r#"
import sys, json, numpy as np
d = sys.argv[1]
occ = np.load(d + "/occupancy.npy")
ax = json.load(open(d + "/axes.json"))
assert occ.dtype == np.uint8 and list(occ.shape) == ax["shape"], (occ.dtype, occ.shape)
packed = np.frombuffer(open(d + "/packed.bin", "rb").read(), dtype=np.uint8)
bits = np.unpackbits(packed, bitorder="little")[: occ.size].reshape(occ.shape)
assert (bits == occ).all()
import os
if os.path.exists(d + "/clearance.npy"):
    c = np.load(d + "/clearance.npy")
    assert c.dtype == np.float16 and c.shape == occ.shape
    print(float(c.astype(np.float64).sum()))
else:
    print("none")
"#;
    std::fs::write(out.join("packed.bin"), f.occupancy.to_le_bytes()).unwrap();
    let o = Command::new("python3")
        .args(["-c", script])
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "numpy check failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = String::from_utf8_lossy(&o.stdout).trim().to_string();
    match &f.clearance {
        None => assert_eq!(s, "none"),
        Some(c) => {
            let want: f64 = c.iter().map(|v| v.to_f64()).sum();
            let got: f64 = s.parse().unwrap();
            assert!(
                (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }
}

#[test]
fn npy_refuses_foreign_flags() {
    let tmp = tempfile::tempdir().unwrap();
    write(
        tmp.path(),
        "in.cspace",
        &mut random_bits(vec![axis("t", 0.0, 30.0, 12, true)], 1, false),
    );
    for flag in [
        vec!["--prefix", "x"],
        vec!["--word", "64"],
        vec!["--circular"],
        vec!["--at", "t=0"],
    ] {
        let mut a = vec!["export", "in.cspace", "--format", "npy", "-o", "out"];
        a.extend(flag.iter());
        let err = expect_code(&confmap(tmp.path(), &a), 2);
        assert!(err.contains(flag[0]), "{err}");
        assert!(!tmp.path().join("out").exists());
    }
}
