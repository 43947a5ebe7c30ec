//! Benchmarks for `confmap bench` (wired by the lead).
