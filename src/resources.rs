//! The resource budget (contract §1 *Resources*): every command estimates its peak memory (and,
//! where work is otherwise unbounded, its work) **before** allocating, and refuses with exit 2
//! and the estimate when it does not fit. One mechanism for every command, so a refusal reads
//! the same everywhere and a test can lower the budget with `CONFMAP_MEMORY_LIMIT`.

use crate::error::{Error, Result};

/// Environment override of the memory budget [bytes] (tests, shared machines): a plain byte
/// count, or a whole number with `K`/`M`/`G`, `KiB`/`MiB`/`GiB` (binary units) or `B`.
/// Anything else is refused (exit 2), never silently replaced by the machine's figure.
pub const LIMIT_ENV: &str = "CONFMAP_MEMORY_LIMIT";

/// The budget [`LIMIT_ENV`] sets: `Ok(None)` when unset, an error naming the value when it is
/// not a size.
pub fn limit_from_env() -> Result<Option<u64>> {
    match std::env::var(LIMIT_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(_)) => Err(Error::input(format!(
            "{LIMIT_ENV}: not valid UTF-8 (a size like 8G, 512MiB or 1073741824)"
        ))),
        Ok(v) => parse_size(&v).map(Some).ok_or_else(|| {
            Error::input(format!(
                "{LIMIT_ENV} = `{}`: not a size (a whole number of bytes, or with K, M, G, KiB, MiB, GiB)",
                crate::term::esc(&v.chars().take(64).collect::<String>())
            ))
        }),
    }
}

/// Available memory [bytes]: `CONFMAP_MEMORY_LIMIT` when set (and valid: see
/// [`limit_from_env`]), else `MemAvailable` of `/proc/meminfo`, else `None` (unknown: nothing
/// is refused for memory).
pub fn available_bytes() -> Option<u64> {
    if let Ok(Some(b)) = limit_from_env() {
        return Some(b);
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

/// A size: digits, optionally followed by `B`, `K`, `M`, `G`, `KiB`, `MiB` or `GiB`
/// (case-insensitive, binary units), spaces allowed around the unit.
pub fn parse_size(v: &str) -> Option<u64> {
    let v = v.trim();
    let split = v.find(|c: char| !c.is_ascii_digit()).unwrap_or(v.len());
    let (num, unit) = (&v[..split], v[split..].trim());
    if num.is_empty() {
        return None;
    }
    let mul = match unit.to_ascii_lowercase().as_str() {
        "" | "b" => 1u64,
        "k" | "kib" => 1 << 10,
        "m" | "mib" => 1 << 20,
        "g" | "gib" => 1 << 30,
        _ => return None,
    };
    num.parse::<u64>().ok()?.checked_mul(mul)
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
    limit_from_env()?;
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

    #[test]
    fn sizes_people_write_are_understood_and_nothing_else() {
        for (s, want) in [
            ("1073741824", 1u64 << 30),
            ("8G", 8 << 30),
            ("8GiB", 8 << 30),
            ("8 gib", 8 << 30),
            ("512M", 512 << 20),
            ("512MiB", 512 << 20),
            ("64k", 64 << 10),
            ("64KiB", 64 << 10),
            ("100B", 100),
        ] {
            assert_eq!(parse_size(s), Some(want), "{s}");
        }
        for s in [
            "",
            "G",
            "8GB",
            "8TiB",
            "-1",
            "1.5G",
            "8 G G",
            "0x10",
            "99999999999999999999G",
        ] {
            assert_eq!(parse_size(s), None, "{s}");
        }
    }
}
