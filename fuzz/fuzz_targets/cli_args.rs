//! confmap::cli::fuzz_args on arbitrary bytes (issue 25: every input door is fuzzed).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = confmap::cli::fuzz_args(data);
});
