//! Replays the fuzz seeds and every crashing input the fuzzers found (`fuzz/seeds/<target>/`,
//! `fuzz/regressions/<target>/`) through the same library entry points as the fuzz targets
//! (`confmap::fuzzing`), in a normal `cargo test`: none may panic, and each must finish.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::Path;

#[test]
fn fuzz_seeds_and_regressions_replay_without_panic() {
    // The budget the fuzzers run under: an input the library lets through must fit it.
    std::env::set_var(confmap::resources::LIMIT_ENV, "512M");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut n = 0;
    for kind in ["seeds", "regressions"] {
        for target in std::fs::read_dir(root.join(kind)).unwrap() {
            let target = target.unwrap().path();
            let name = target.file_name().unwrap().to_string_lossy().to_string();
            for f in std::fs::read_dir(&target).unwrap() {
                let f = f.unwrap().path();
                if f.file_name().is_some_and(|x| x == ".gitkeep") {
                    continue;
                }
                let bytes = std::fs::read(&f).unwrap();
                let t0 = std::time::Instant::now();
                let r = if name == "cli_args" {
                    Some(confmap::cli::fuzz_args(&bytes).map(|n| n as u64))
                } else {
                    confmap::fuzzing::replay(&name, &bytes)
                };
                let r =
                    r.unwrap_or_else(|| panic!("{}: unknown fuzz target `{name}`", f.display()));
                if kind == "seeds" && name != "scene_toml" {
                    // Seeds are valid inputs (scene seeds may name meshes the fuzz folder lacks).
                    assert!(r.is_ok(), "{}: {:?}", f.display(), r.err());
                }
                assert!(
                    t0.elapsed().as_secs() < 30,
                    "{} took {:?}",
                    f.display(),
                    t0.elapsed()
                );
                n += 1;
            }
        }
    }
    assert!(n >= 10, "only {n} corpus files");
}
