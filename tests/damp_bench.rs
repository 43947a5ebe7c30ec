//! Runs `confmap::damp::bench::run()` and prints its JSON (timings are never asserted):
//! `cargo test --release --no-default-features --test damp_bench -- --ignored --nocapture`.

#[test]
#[ignore]
fn print_damp_bench() {
    println!(
        "{}",
        serde_json::to_string_pretty(&confmap::damp::bench::run()).unwrap()
    );
}
