//! The scene TOML (contract §1) on arbitrary text, meshes resolved against an empty folder.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = confmap::fuzzing::scene(data);
});
