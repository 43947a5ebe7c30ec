//! The End Damping scenario TOML (contract §5) on arbitrary text; accepted scenarios are also
//! simulated for a bounded number of steps.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = confmap::fuzzing::scenario(data);
});
