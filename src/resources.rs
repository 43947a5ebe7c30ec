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
/// [`limit_from_env`]), else the tightest of the limits in [`budget`]; `None` when none is
/// known (nothing is refused for memory).
pub fn available_bytes() -> Option<u64> {
    budget().map(|b| b.bytes)
}

/// The memory budget and the limit that sets it, for messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Budget {
    /// Bytes this process may still allocate.
    pub bytes: u64,
    /// Which limit: "MemAvailable", "ulimit -v (RLIMIT_AS)", "the cgroup's memory.max", …
    pub what: String,
}

/// The one memory budget (issue 25): `CONFMAP_MEMORY_LIMIT` when set; else the least of
/// - the machine's `MemAvailable` (`/proc/meminfo`),
/// - the process's address-space limit `RLIMIT_AS` (`ulimit -v`) less its current `VmSize`,
/// - its data limit `RLIMIT_DATA` (`ulimit -d`) less its current `VmData`,
/// - for its cgroup and every parent cgroup (v2), `memory.max` less `memory.current`.
///
/// A process over a limit it did not see aborts (SIGABRT on a failed allocation) or is killed
/// by the OOM killer, so every limit that can end it counts.
pub fn budget() -> Option<Budget> {
    if let Ok(Some(b)) = limit_from_env() {
        return Some(Budget {
            bytes: b,
            what: LIMIT_ENV.into(),
        });
    }
    let mut best: Option<Budget> = None;
    let mut offer = |bytes: u64, what: &str| {
        if best.as_ref().is_none_or(|b| bytes < b.bytes) {
            best = Some(Budget {
                bytes,
                what: what.into(),
            });
        }
    };
    if let Some(m) =
        crate::input::read_system("/proc/meminfo").and_then(|s| kib(&s, "MemAvailable:"))
    {
        offer(m, "the machine's MemAvailable");
    }
    let status = crate::input::read_system("/proc/self/status").unwrap_or_default();
    for (res, key, what) in [
        (
            libc::RLIMIT_AS,
            "VmSize:",
            "the process's address-space limit, ulimit -v",
        ),
        (
            libc::RLIMIT_DATA,
            "VmData:",
            "the process's data limit, ulimit -d",
        ),
    ] {
        if let Some(lim) = rlimit(res) {
            offer(lim.saturating_sub(kib(&status, key).unwrap_or(0)), what);
        }
    }
    if let Some(c) = cgroup_room() {
        offer(c, "the cgroup's memory.max");
    }
    best
}

/// The soft limit of resource `res`, `None` when unlimited.
fn rlimit(res: libc::__rlimit_resource_t) -> Option<u64> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one `rlimit` through the valid pointer it is given.
    if unsafe { libc::getrlimit(res, &mut r) } != 0 || r.rlim_cur == libc::RLIM_INFINITY {
        return None;
    }
    Some(r.rlim_cur)
}

/// Room left under `memory.max` of this process's cgroup (v2) and of its parents: the least of
/// `memory.max − memory.current` on the way up; `None` when no level sets a limit.
fn cgroup_room() -> Option<u64> {
    let own = crate::input::read_system("/proc/self/cgroup")?;
    let rel = own.lines().find_map(|l| l.strip_prefix("0::"))?.trim();
    let mut dir = std::path::PathBuf::from("/sys/fs/cgroup").join(rel.trim_start_matches('/'));
    let mut room: Option<u64> = None;
    loop {
        let read = |f: &str| crate::input::read_system(dir.join(f).to_str()?);
        if let Some(max) = read("memory.max").and_then(|s| s.trim().parse::<u64>().ok()) {
            let cur = read("memory.current")
                .and_then(|s| s.trim().parse::<u64>().ok())
                .unwrap_or(0);
            let r = max.saturating_sub(cur);
            room = Some(room.map_or(r, |x| x.min(r)));
        }
        if dir == std::path::Path::new("/sys/fs/cgroup") || !dir.pop() {
            return room;
        }
    }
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

/// This process's peak resident set size [bytes] (`VmHWM` of `/proc/self/status`), `None` where
/// the kernel does not say. What [`crate::engine::memory_needed`] is calibrated against.
pub fn peak_rss_bytes() -> Option<u64> {
    let s = crate::input::read_system("/proc/self/status")?;
    kib(&s, "VmHWM:")
}

/// The `KEY: N kB` line of a `/proc` file, in bytes.
fn kib(text: &str, key: &str) -> Option<u64> {
    let l = text.lines().find(|l| l.starts_with(key))?;
    Some(
        l.split_whitespace()
            .nth(1)?
            .parse::<u64>()
            .ok()?
            .saturating_mul(1024),
    )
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
    check_memory_or(what, estimate, |_| String::new())
}

/// [`check_memory`], the refusal followed by `hint(budget)` (how to need less: "; to lower
/// it: …"), computed only on a refusal.
pub fn check_memory_or(what: &str, estimate: u64, hint: impl FnOnce(u64) -> String) -> Result<()> {
    limit_from_env()?;
    match budget() {
        Some(b) if estimate > b.bytes => {
            // A saturated estimate (its count stopped past the budget) has no size to show.
            let need = if estimate == u64::MAX {
                format!("more than the {} of memory available", human(b.bytes))
            } else {
                format!(
                    "about {} of memory, {} are available",
                    human(estimate),
                    human(b.bytes)
                )
            };
            Err(Error::input(format!(
                "{what} needs {need} ({}; refused before allocating; set {LIMIT_ENV} to change \
                 the budget){}",
                b.what,
                hint(b.bytes)
            )))
        }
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
