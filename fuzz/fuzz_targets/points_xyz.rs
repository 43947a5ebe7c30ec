//! The point-cloud loaders (.xyz text, and .ply vertices without faces) on arbitrary bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = confmap::fuzzing::points(std::path::Path::new("fuzz.xyz"), data);
    let _ = confmap::fuzzing::points(std::path::Path::new("fuzz.ply"), data);
});
