//! `confmap`: thin binary over the library (ripgrep's habit). Exit codes: 0 ok, 1 runtime
//! failure, 2 bad usage or bad input.

fn main() -> std::process::ExitCode {
    confmap::cli::main()
}
