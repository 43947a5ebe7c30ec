//! The .stl mesh loader on arbitrary bytes: errors are fine, panics, hangs and unbounded
//! allocations are not (libFuzzer's -rss_limit_mb and -timeout catch the last two).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = confmap::fuzzing::mesh(std::path::Path::new("fuzz.stl"), data);
});
