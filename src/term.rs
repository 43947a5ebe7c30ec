//! Terminal safety: names read from files (scene, axes, bodies, groups) are printed through
//! [`esc`], so no raw newline, escape sequence or bidi override from a file reaches the
//! terminal. JSON output needs nothing: serde_json escapes control characters itself.

use std::borrow::Cow;
use std::path::Path;

/// True for characters that move the cursor, start an escape sequence or reorder text.
fn unsafe_char(c: char) -> bool {
    c.is_control() // C0, DEL, C1 (0x80–0x9f, includes the 8-bit CSI)
        || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
        || matches!(c, '\u{2028}' | '\u{2029}')
}

/// True when `s` has no character that [`esc`] would escape.
pub fn is_clean(s: &str) -> bool {
    !s.chars().any(unsafe_char)
}

/// `s` with every unsafe character written as `\u{..}` (`\n`, `\t`, `\r` as such), and `\` as
/// `\\` once anything was escaped, so the printed text is unambiguous. Borrowed when clean.
pub fn esc(s: &str) -> Cow<'_, str> {
    if !s.chars().any(unsafe_char) {
        return Cow::Borrowed(s);
    }
    let mut o = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\n' => o.push_str("\\n"),
            '\t' => o.push_str("\\t"),
            '\r' => o.push_str("\\r"),
            '\\' => o.push_str("\\\\"),
            c if unsafe_char(c) => o.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => o.push(c),
        }
    }
    Cow::Owned(o)
}

/// A path as printed in messages: [`esc`] of its display form, so a newline or escape
/// sequence in a file name cannot start a fake line on the terminal. The one way paths are
/// shown (`clippy.toml` forbids `Path::display` elsewhere).
pub fn shown<P: AsRef<Path> + ?Sized>(p: &P) -> Shown<'_> {
    Shown(p.as_ref())
}

/// See [`shown`].
pub struct Shown<'a>(&'a Path);

impl std::fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        #[allow(clippy::disallowed_methods)] // the door itself
        let d = self.0.display().to_string();
        f.write_str(&esc(&d))
    }
}

/// Like [`esc`] but keeps `\n`: for whole messages whose own line breaks are meant (errors).
pub fn esc_text(s: &str) -> String {
    s.split('\n').map(|l| esc(l)).collect::<Vec<_>>().join("\n")
}

/// A number from input as messages show it: plain where that is short, exponent form for very
/// large or very small magnitudes (`1e308`, `5e-324` instead of hundreds of digits).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-6..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Longest line of a message the command line prints [characters]; the rest is cut and
/// counted, so a 10 MB key in a TOML error cannot flood the terminal or a log.
pub const MAX_LINE: usize = 1000;

/// An error message as printed: [`esc_text`], each line capped at [`MAX_LINE`] characters.
pub fn message(s: &str) -> String {
    esc_text(s)
        .split('\n')
        .map(|l| {
            let n = l.chars().count();
            if n <= MAX_LINE {
                l.to_string()
            } else {
                let head: String = l.chars().take(MAX_LINE).collect();
                format!("{head}… ({} more characters)", n - MAX_LINE)
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn escapes_controls_only() {
        assert_eq!(esc("t1"), "t1");
        assert_eq!(esc("a\nb"), "a\\nb");
        assert_eq!(esc("\u{1b}[31mred"), "\\u{1b}[31mred");
        assert_eq!(esc("x\u{9b}2J"), "x\\u{9b}2J");
        assert_eq!(esc("ab\u{202e}c"), "ab\\u{202e}c");
        assert_eq!(esc_text("l1\nl2\u{7}"), "l1\nl2\\u{7}");
        assert!(matches!(esc("ünïcode °"), Cow::Borrowed(_)));
        assert_eq!(num(5e-324), "5e-324");
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(0.25), "0.25");
        let m = message(&format!("a\n{}", "k".repeat(10_000_000)));
        assert!(
            m.len() < 1100 && m.ends_with("(9999000 more characters)"),
            "{}",
            m.len()
        );
    }
}
