//! Name rules (contract §1): scene and group names become file names (`out/<name>.cspace`,
//! `out/<name>-<group>.cspace`), joint and body names reach C identifiers, CSV headers and
//! terminals. Both patterns start with an alphanumeric, so no name is empty, hidden, `..`,
//! absolute or carries a control character, and nothing derived from a scene leaves `out/`.

/// Longest name accepted (file systems cap a component at 255 bytes; `out/<scene>-<group>`).
pub const MAX_NAME: usize = 100;

/// Which rule a name follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NameKind {
    /// Scene `name` and `[[cspace]]` group names: `[A-Za-z0-9][A-Za-z0-9._-]*`.
    File,
    /// Joint and body names: `[A-Za-z0-9][A-Za-z0-9._/-]*` (`/` only as the §7 robot prefix).
    Part,
}

impl NameKind {
    fn pattern(self) -> &'static str {
        match self {
            NameKind::File => "[A-Za-z0-9][A-Za-z0-9._-]*",
            NameKind::Part => "[A-Za-z0-9][A-Za-z0-9._/-]*",
        }
    }
}

/// `Err` with a message (the name escaped with `{:?}`, so control characters never reach the
/// terminal raw) when `name` breaks the rule for `kind`.
pub fn check_name(name: &str, kind: NameKind) -> Result<(), String> {
    let ok_first = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric());
    let ok_rest = name.chars().all(|c| {
        c.is_ascii_alphanumeric()
            || matches!(c, '.' | '_' | '-')
            || (c == '/' && kind == NameKind::Part)
    });
    // `a//b`, `a/` or `a/../b` would make a robot prefix that is not one.
    let ok_slashes = kind == NameKind::File
        || name.split('/').all(|seg| {
            seg.chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphanumeric())
        });
    if name.len() > MAX_NAME {
        return Err(format!(
            "name {:?}… is {} bytes long, more than {MAX_NAME}",
            name.chars().take(20).collect::<String>(),
            name.len()
        ));
    }
    if ok_first && ok_rest && ok_slashes {
        Ok(())
    } else {
        Err(format!(
            "name {name:?} must match {} (it becomes part of file names and identifiers)",
            kind.pattern()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_stay_inside_out() {
        for ok in ["double-turret", "a", "A.b_c-9", "9lives"] {
            assert!(check_name(ok, NameKind::File).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "../../x/evil",
            "/etc/passwd",
            ".hidden",
            "a/b",
            "a\nb",
            "a\u{1b}[31m",
            "-x",
            "a b",
            "é",
            "..",
            "a\\b",
        ] {
            assert!(check_name(bad, NameKind::File).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn part_names_allow_one_robot_prefix() {
        assert!(check_name("ur5/link_1", NameKind::Part).is_ok());
        for bad in ["ur5//a", "ur5/", "/a", "a/../b", "a/.b", "a*/b"] {
            assert!(check_name(bad, NameKind::Part).is_err(), "{bad:?}");
        }
        assert!(check_name(&"x".repeat(MAX_NAME + 1), NameKind::Part).is_err());
    }
}
