//! The one door for environment variables (issue 25): each variable the program relies on is
//! parsed here, strictly and within a range; a bad value is refused with exit 2 naming the
//! variable before any work ([`check`], called first by the command line), never ignored and
//! never a panic later. The readers elsewhere go through these functions.

use std::time::Duration;

use crate::error::{Error, Result};

/// rayon's thread count, which we parse (and hand to rayon) ourselves: rayon would spawn
/// whatever number it is given, or ignore a typo silently.
pub const THREADS_ENV: &str = "RAYON_NUM_THREADS";
/// Most worker threads accepted.
pub const MAX_THREADS: u64 = 1024;

/// `name`'s value: `None` when unset, an error when not UTF-8.
pub fn var(name: &str) -> Result<Option<String>> {
    match std::env::var(name) {
        Ok(v) => Ok(Some(v)),
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(_)) => {
            Err(Error::input(format!("{name}: not valid UTF-8")))
        }
    }
}

/// The error for `name = value`, the value capped and escaped, saying what was expected.
pub fn bad(name: &str, value: &str, expected: &str) -> Error {
    let v: String = value.chars().take(64).collect();
    Error::input(format!(
        "{name} = `{}`: not {expected}",
        crate::term::esc(&v)
    ))
}

/// A whole number in `lo..=hi` from `name`, `None` when unset.
pub fn whole(name: &str, lo: u64, hi: u64) -> Result<Option<u64>> {
    let Some(v) = var(name)? else { return Ok(None) };
    match v.trim().parse::<u64>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(Some(n)),
        _ => Err(bad(name, &v, &format!("a whole number from {lo} to {hi}"))),
    }
}

/// Seconds in `lo..=hi` from `name` (a decimal number), `None` when unset.
pub fn seconds(name: &str, lo: f64, hi: f64) -> Result<Option<Duration>> {
    let Some(v) = var(name)? else { return Ok(None) };
    match v.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && (lo..=hi).contains(&s) => Ok(Some(Duration::from_secs_f64(s))),
        _ => Err(bad(
            name,
            &v,
            &format!("a number of seconds from {lo} to {hi}"),
        )),
    }
}

/// Worker threads from [`THREADS_ENV`] (0 or unset: one per core).
pub fn threads() -> Result<Option<usize>> {
    Ok(whole(THREADS_ENV, 0, MAX_THREADS)?
        .filter(|&n| n > 0)
        .map(|n| n as usize))
}

/// Check every variable the program reads; the first bad one is the error. Then size rayon's
/// pool from [`threads`] (rayon never reads the variable itself after this).
pub fn check() -> Result<()> {
    crate::resources::limit_from_env()?;
    crate::progress::interval_from_env()?;
    crate::engine::slab::SlabMode::from_option(None)?;
    crate::output::slow_write_from_env()?;
    let n = threads()?;
    if let Some(n) = n {
        // An error here means a pool exists already (a library caller made one): keep it.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn bad_values_name_the_variable() {
        let e = bad("X", &"y".repeat(10_000), "a number").to_string();
        assert!(e.len() < 120 && e.starts_with("X = `yyy"), "{e}");
    }
}
