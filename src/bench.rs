//! Benchmarks behind `confmap bench`.
