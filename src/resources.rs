//! The resource budget (contract §1 *Resources*): every command estimates its peak memory (and,
//! where work is otherwise unbounded, its work) **before** allocating, and refuses with exit 2
//! and the estimate when it does not fit. One mechanism for every command, so a refusal reads
//! the same everywhere and a test can lower the budget with `CONFMAP_MEMORY_LIMIT`.

use crate::error::{Error, Result};

/// Environment override of the memory budget [bytes] (tests, shared machines). Accepts a plain
/// byte count or a suffix `K`, `M`, `G` (binary units).
pub const LIMIT_ENV: &str = "CONFMAP_MEMORY_LIMIT";

/// Available memory [bytes]: `CONFMAP_MEMORY_LIMIT` when set, else `MemAvailable` of
/// `/proc/meminfo`, else `None` (unknown: nothing is refused for memory).
pub fn available_bytes() -> Option<u64> {
    if let Ok(v) = std::env::var(LIMIT_ENV) {
        if let Some(b) = parse_size(&v) {
            return Some(b);
        }
    }
    let s = std::fs::read_to_string("/proc/meminfo").ok()?;
    let l = s.lines().find(|l| l.starts_with("MemAvailable:"))?;
    Some(
        l.split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()?
            .saturating_mul(1024),
    )
}

fn parse_size(v: &str) -> Option<u64> {
    let v = v.trim();
    let (num, mul) = match v.chars().last()? {
        'K' | 'k' => (&v[..v.len() - 1], 1u64 << 10),
        'M' | 'm' => (&v[..v.len() - 1], 1u64 << 20),
        'G' | 'g' => (&v[..v.len() - 1], 1u64 << 30),
        _ => (v, 1),
    };
    num.trim().parse::<u64>().ok()?.checked_mul(mul)
}

/// Human size: `1.5 GiB`, `12.0 MiB`, `512 B`.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else if b >= (1u64 << 20) as f64 {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    } else if b >= 1024.0 {
        format!("{:.1} KiB", b / 1024.0)
    } else {
        format!("{bytes} B")
    }
}

/// Refuse (exit 2) when `estimate` bytes for `what` exceed the available memory.
/// `what` names the input and the work: "scene.toml: a grid of 4.0e9 configurations".
pub fn check_memory(what: &str, estimate: u64) -> Result<()> {
    match available_bytes() {
        Some(avail) if estimate > avail => Err(Error::input(format!(
            "{what} needs about {} of memory, {} are available (refused before allocating; \
             set {LIMIT_ENV} to change the budget)",
            human(estimate),
            human(avail)
        ))),
        _ => Ok(()),
    }
}

/// Saturating estimate `count × per_item + fixed` in bytes, for sizes computed from untrusted
/// counts (never overflows, so a huge input is refused instead of wrapping to a small number).
pub fn estimate(count: u64, per_item: f64, fixed: u64) -> u64 {
    let e = count as f64 * per_item + fixed as f64;
    if e.is_finite() && e < u64::MAX as f64 {
        e as u64
    } else {
        u64::MAX
    }
}

/// Refuse (exit 2) work counts beyond `max` (loops that memory does not bound, e.g. `--runs`).
pub fn check_work(what: &str, count: u64, max: u64) -> Result<()> {
    if count > max {
        return Err(Error::input(format!(
            "{what}: {count} is more than the {max} this command accepts"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_saturate() {
        assert_eq!(parse_size("512"), Some(512));
        assert_eq!(parse_size("2K"), Some(2048));
        assert_eq!(parse_size("3G"), Some(3 << 30));
        assert_eq!(parse_size("x"), None);
        assert_eq!(estimate(u64::MAX, 125.0, 0), u64::MAX);
        assert_eq!(estimate(10, 2.5, 1), 26);
        assert!(check_work("--runs", 10, 5).is_err());
        assert!(check_work("--runs", 5, 5).is_ok());
    }
}
