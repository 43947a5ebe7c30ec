//! `scripts/slurm_build.sh` through real Slurm (a job array of shards and a dependent merge
//! job): the merged file's sections equal the unsharded build's. Needs a running cluster
//! (`sinfo` answers; CI starts one with `scripts/slurm_local_cluster.sh`); skips loudly
//! without one unless `CONFMAP_REQUIRE_SLURM=1`.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::PathBuf;
use std::process::Command;

use confmap::cspace::CSpaceFile;

const SCENE: &str = "meshes/double_turret/scene_5deg.toml";

#[test]
fn slurm_array_and_merge_job_match_unsharded_build() {
    let cluster = Command::new("sinfo")
        .arg("-h")
        .output()
        .is_ok_and(|o| o.status.success());
    if !cluster {
        assert!(
            std::env::var_os("CONFMAP_REQUIRE_SLURM").is_none_or(|v| v != "1"),
            "CONFMAP_REQUIRE_SLURM=1 but no Slurm cluster answers `sinfo`"
        );
        eprintln!("==== SKIPPED: no Slurm cluster (`sinfo` fails); set CONFMAP_REQUIRE_SLURM=1 to fail instead ====");
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("w1-5deg.cspace");
    let st = Command::new(root.join("scripts/slurm_build.sh"))
        .current_dir(&root)
        .env("CONFMAP", env!("CARGO_BIN_EXE_confmap"))
        .args(["--wait", SCENE, "3"])
        .arg(&out)
        .args(["--backend", "cpu", "--clearance"])
        .status()
        .unwrap();
    assert!(
        st.success(),
        "slurm_build.sh failed; logs in {}",
        t.path().display()
    );
    let full = t.path().join("full.cspace");
    let st = Command::new(env!("CARGO_BIN_EXE_confmap"))
        .current_dir(&root)
        .args(["build", SCENE, "--backend", "cpu", "--clearance", "-o"])
        .arg(&full)
        .status()
        .unwrap();
    assert!(st.success());
    let (a, b) = (
        CSpaceFile::read(&full).unwrap(),
        CSpaceFile::read(&out).unwrap(),
    );
    assert_eq!(a.header.sections, b.header.sections, "offsets, sizes, CRCs");
    assert!(a.occupancy == b.occupancy);
    assert!(t.path().join("w1-5deg.parts/part-2.cspace").exists());
}
