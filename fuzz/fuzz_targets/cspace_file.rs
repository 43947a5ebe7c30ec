//! The `.cspace` reader (contract §2) on arbitrary bytes.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = confmap::fuzzing::cspace(data);
});
