//! `gpu::bench::run` as a command (ignored by default: it is a benchmark, not a test):
//! `WGPU_BACKEND=gl cargo test --release --test gpu_bench -- --ignored --nocapture`.
#![cfg(feature = "gpu")]

mod common;

#[test]
#[ignore]
fn gpu_bench() {
    common::ensure_runtime_dir();
    let v = confmap::gpu::bench::run(None, confmap::gpu::bench::SCENES, false).unwrap();
    println!("{}", serde_json::to_string_pretty(&v).unwrap());
    for s in v["scenes"].as_array().unwrap() {
        assert_eq!(s["bits_differing"], 0, "{s}");
    }
}
