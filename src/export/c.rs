//! `export --format c` (contract §6): a C99 header + source for embedded controllers.
//!
//! The source holds the packed occupancy as `const` words (flash on a microcontroller) and
//! `NAME_collides()`, which snaps each angle exactly as [`Axis::snap`] does and returns the bit.
//! No heap, no global state, no floating point beyond the snapping.
//!
//! # Float vs double
//! The function takes `float` angles (what a controller has). By default the snapping runs in
//! `double`, with the same operations in the same order as [`Axis::snap`] on `f64::from(a)`
//! (`fmod`, the `+ 0.5`, truncation of a non-negative value = `floor`), and with the range limits
//! `min − ANGLE_EPS`, `max + ANGLE_EPS` precomputed here in `f64` and printed in round-trip
//! precision: on an IEEE-754 target with `FLT_EVAL_METHOD == 0` every answer equals
//! [`lookup`]`(file, a as f64)`. Compiling the source with `-DNAME_SNAP_FLOAT` snaps in `float`
//! instead (for single-precision FPUs); then answers can differ from the library for angles
//! within float rounding of a half-step boundary (about 1e-5° near 360°), and agree exactly for
//! angles on a 1/64° lattice (the test checks both).

use std::fmt::Write as _;
use std::path::Path;

use crate::cspace::axis::ANGLE_EPS;
use crate::cspace::{Axis, CSpaceFile};
use crate::error::{Error, Result};
use crate::term::esc;

/// Occupancy word width of the C arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Word {
    W32,
    W64,
}

impl Word {
    /// From the `--word` value.
    pub fn from_bits(bits: u32) -> Result<Self> {
        match bits {
            32 => Ok(Word::W32),
            64 => Ok(Word::W64),
            b => Err(Error::input(format!(
                "--word: {b} is not a supported word width (32 or 64)"
            ))),
        }
    }
    /// Bits per word.
    pub fn bits(self) -> u32 {
        match self {
            Word::W32 => 32,
            Word::W64 => 64,
        }
    }
}

/// The reference answer the C function must give: `Some(true)` collision, `Some(false)` free,
/// `None` for an angle outside a non-wrapping axis (or not finite, or a wrong count).
pub fn lookup(file: &CSpaceFile, angles: &[f64]) -> Option<bool> {
    let grid = file.grid();
    if angles.len() != grid.dims() {
        return None;
    }
    let idx = grid.snap(angles).ok()?;
    Some(file.occupancy.get(grid.index(&idx)))
}

/// Check that `prefix` is a C identifier.
pub fn check_prefix(prefix: &str) -> Result<()> {
    let mut ch = prefix.chars();
    let ident = ch
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && ch.all(|c| c.is_ascii_alphanumeric() || c == '_');
    let why = if !ident {
        Some("is not a C identifier (letters, digits, `_`, not starting with a digit)")
    } else if prefix.starts_with('_') {
        Some("starts with `_`: such identifiers are reserved for the C implementation (C11 7.1.3)")
    } else if prefix.contains("__") || prefix.ends_with('_') {
        Some("would give identifiers with `__`, reserved in C++ (the header is C++-compatible)")
    } else if C_KEYWORDS.contains(&prefix) {
        Some("is a C keyword")
    } else if prefix.len() > MAX_PREFIX {
        Some("is longer than 20 characters (with the `_occupancy` suffix, C99 guarantees only 31 significant characters in external names)")
    } else {
        None
    };
    match why {
        None => Ok(()),
        Some(w) => Err(Error::input(format!("--prefix: `{}` {w}", esc(prefix)))),
    }
}

/// Longest accepted `--prefix` (`NAME_occupancy` must stay within C99's 31 external characters
/// for the usual short names; longer prefixes are refused rather than silently truncated).
const MAX_PREFIX: usize = 20;

/// C99/C11/C23 keywords (a prefix equal to one is refused: clearer than a later compile error).
const C_KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "alignas",
    "alignof",
    "bool",
    "constexpr",
    "false",
    "nullptr",
    "static_assert",
    "thread_local",
    "true",
    "typeof",
    "typeof_unqual",
];

/// Most configurations the C export takes: its generated lookup indexes the bit table with a
/// `uint32_t`, and a C array initialiser of 2³² bits is already 1.5 GB of source text.
pub const MAX_C_CONFIGS: u64 = u32::MAX as u64;

/// Refuse (exit 2) a grid of `configs` configurations above [`MAX_C_CONFIGS`], naming `file`
/// and the limit, before any text is generated.
pub fn check_size(file: &Path, configs: usize) -> Result<()> {
    if configs as u64 > MAX_C_CONFIGS {
        return Err(Error::input(format!(
            "{}: {configs} configurations do not fit the 32-bit index of the C export (at most {MAX_C_CONFIGS} = 2^32 - 1); \
             use --format npy, which takes any grid",
            crate::term::shown(&file)
        )));
    }
    Ok(())
}

/// Header and source text for `file`: (`NAME.h`, `NAME.c`).
pub fn c_sources(file: &CSpaceFile, prefix: &str, word: Word) -> Result<(String, String)> {
    check_prefix(prefix)?;
    let axes = &file.header.axes;
    let configs = file.configs();
    check_size(Path::new("the C-space"), configs)?;
    let n = prefix;
    let up = prefix.to_ascii_uppercase();
    let crc = file.occupancy.crc32();
    let bits = word.bits();
    let words = (configs as u64).div_ceil(bits as u64);
    let wty = if bits == 32 { "uint32_t" } else { "uint64_t" };
    let grid = file.grid();

    let mut h = String::new();
    let _ = writeln!(
        h,
        "/* Generated by confmap {} (`confmap export --format c`). Do not edit. */",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        h,
        "/* C-space of scene `{}`: {} axes, {configs} configurations, safe distance {} mm. */",
        c_comment(&file.header.scene),
        axes.len(),
        file.header.safe_distance
    );
    let _ = writeln!(
        h,
        "/* Configuration index: row-major over the axes, last axis fastest; bit i of the"
    );
    let _ = writeln!(
        h,
        "   occupancy is bit (i % {n}_WORD_BITS) of word i / {n}_WORD_BITS; 1 = collision. */"
    );
    let _ = writeln!(h, "#ifndef {up}_H\n#define {up}_H\n\n#include <stdint.h>\n");
    let _ = writeln!(h, "#define {n}_AXES {}", axes.len());
    let _ = writeln!(h, "#define {n}_CONFIGS {configs}u");
    let _ = writeln!(h, "#define {n}_WORD_BITS {bits}");
    let _ = writeln!(h, "#define {n}_WORDS {words}u");
    let _ = writeln!(
        h,
        "/* IEEE CRC-32 (zlib crc32) of the .cspace occupancy section: the packed bits as"
    );
    let _ = writeln!(
        h,
        "   little-endian 64-bit words, as in the file's header. */"
    );
    let _ = writeln!(h, "#define {n}_CRC32 0x{crc:08x}u");
    let _ = writeln!(h, "#define {n}_CERTIFIED {}", file.header.certified as u8);
    h.push_str("\n/* The axes [deg]: grid value i is MIN + i*STEP, i = 0 .. COUNT-1; WRAP = full turn. */\n");
    let names = c_axis_names(axes);
    for (k, a) in axes.iter().enumerate() {
        let _ = writeln!(h, "/* axis {k}: `{}` */", c_comment(&a.name));
        let _ = writeln!(h, "#define {n}_AXIS{k}_MIN {}", c_double(a.min));
        let _ = writeln!(h, "#define {n}_AXIS{k}_STEP {}", c_double(a.step));
        let _ = writeln!(h, "#define {n}_AXIS{k}_COUNT {}u", a.count);
        let _ = writeln!(h, "#define {n}_AXIS{k}_WRAP {}", a.wrap as u8);
        if let Some(names) = &names {
            let _ = writeln!(h, "#define {n}_AXIS_{} {k}", names[k]);
        }
    }
    if n != up {
        h.push_str("\n/* Upper-case aliases. */\n");
        for m in ["AXES", "CONFIGS", "WORD_BITS", "WORDS", "CRC32"] {
            let _ = writeln!(h, "#define {up}_{m} {n}_{m}");
        }
    }
    h.push_str("\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n");
    let _ = writeln!(
        h,
        "/* Packed occupancy, {words} words ({n}.c; const, so it links into flash). */"
    );
    let _ = writeln!(h, "extern const {wty} {n}_occupancy[{n}_WORDS];\n");
    let _ = writeln!(
        h,
        "/* 1 if the configuration collides, 0 if it is free, -1 if an angle lies outside a"
    );
    let _ = writeln!(
        h,
        "   non-wrapping axis's range [MIN, MIN + (COUNT-1)*STEP] (1e-6 deg tolerance) or is"
    );
    let _ = writeln!(h, "   not finite. Angles [deg] snap to the nearest grid value, index floor((a-MIN)/STEP+0.5);");
    let _ = writeln!(
        h,
        "   on a wrapping axis a - MIN is first reduced modulo 360. Same answer as"
    );
    let _ = writeln!(
        h,
        "   `confmap query`. Snaps in double; define {n}_SNAP_FLOAT when compiling {n}.c"
    );
    let _ = writeln!(
        h,
        "   to snap in float (see docs/exports.md for the difference). */"
    );
    let _ = writeln!(h, "int {n}_collides(const float angles_deg[{n}_AXES]);\n");
    h.push_str("#ifdef __cplusplus\n}\n#endif\n\n");
    let _ = writeln!(h, "#endif /* {up}_H */");

    let mut c = String::with_capacity(words as usize * if bits == 32 { 12 } else { 20 } + 4096);
    let _ = writeln!(
        c,
        "/* Generated by confmap {} (`confmap export --format c`). Do not edit. */",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(c, "#include \"{n}.h\"\n#include <math.h>\n");
    let _ = writeln!(c, "#ifdef {n}_SNAP_FLOAT\ntypedef float {n}_real;\n#define {n}_FMOD fmodf\n#else\ntypedef double {n}_real;\n#define {n}_FMOD fmod\n#endif\n");
    let list = |vals: Vec<String>| vals.join(", ");
    let _ = writeln!(
        c,
        "/* Range limits of non-wrapping axes, MIN - 1e-6 and MAX + 1e-6, computed in double. */"
    );
    let _ = writeln!(
        c,
        "static const {n}_real {n}_lo[{n}_AXES] = {{ {} }};",
        list(axes.iter().map(|a| c_double(a.min - ANGLE_EPS)).collect())
    );
    let _ = writeln!(
        c,
        "static const {n}_real {n}_hi[{n}_AXES] = {{ {} }};",
        list(axes.iter().map(|a| c_double(a.max() + ANGLE_EPS)).collect())
    );
    let _ = writeln!(
        c,
        "static const {n}_real {n}_min[{n}_AXES] = {{ {} }};",
        list(axes.iter().map(|a| c_double(a.min)).collect())
    );
    let _ = writeln!(
        c,
        "static const {n}_real {n}_step[{n}_AXES] = {{ {} }};",
        list(axes.iter().map(|a| c_double(a.step)).collect())
    );
    let _ = writeln!(
        c,
        "static const uint32_t {n}_count[{n}_AXES] = {{ {} }};",
        list(axes.iter().map(|a| format!("{}u", a.count)).collect())
    );
    let _ = writeln!(
        c,
        "static const uint32_t {n}_stride[{n}_AXES] = {{ {} }};",
        list(
            (0..axes.len())
                .map(|k| format!("{}u", grid.stride(k)))
                .collect()
        )
    );
    let _ = writeln!(
        c,
        "static const unsigned char {n}_wrap[{n}_AXES] = {{ {} }};\n",
        list(axes.iter().map(|a| (a.wrap as u8).to_string()).collect())
    );
    c.push_str(&format!(
        r#"int {n}_collides(const float angles_deg[{n}_AXES])
{{
    uint32_t index = 0;
    int k;
    for (k = 0; k < {n}_AXES; ++k) {{
        {n}_real a = ({n}_real)angles_deg[k];
        uint32_t i;
        if (!(a - a == 0)) /* NaN or infinity */
            return -1;
        if ({n}_wrap[k]) {{
            /* Axis::snap: (a - min).rem_euclid(360), then floor(r/step + 0.5) mod count. */
            {n}_real r = {n}_FMOD(a - {n}_min[k], ({n}_real)360);
            if (r < 0)
                r += ({n}_real)360;
            i = (uint32_t)(r / {n}_step[k] + ({n}_real)0.5) % {n}_count[k];
        }} else {{
            {n}_real q;
            if (a < {n}_lo[k] || a > {n}_hi[k])
                return -1;
            q = (a - {n}_min[k]) / {n}_step[k] + ({n}_real)0.5;
            i = q > 0 ? (uint32_t)q : 0u; /* q >= 0: truncation is floor */
            if (i > {n}_count[k] - 1u)
                i = {n}_count[k] - 1u;
        }}
        index += i * {n}_stride[k];
    }}
    return (int)(({n}_occupancy[index / {n}_WORD_BITS] >> (index % {n}_WORD_BITS)) & 1u);
}}

"#
    ));
    let _ = writeln!(c, "const {wty} {n}_occupancy[{n}_WORDS] = {{");
    let per_line = if bits == 32 { 8 } else { 4 };
    let mut line = 0;
    let mut emit = |c: &mut String, s: String| {
        c.push_str(if line % per_line == 0 { "    " } else { " " });
        c.push_str(&s);
        c.push(',');
        line += 1;
        if line % per_line == 0 {
            c.push('\n');
        }
    };
    for (k, &w) in file.occupancy.words().iter().enumerate() {
        if bits == 64 {
            emit(&mut c, format!("UINT64_C(0x{w:016x})"));
        } else {
            emit(&mut c, format!("0x{:08x}u", w as u32));
            if ((2 * k + 1) as u64) < words {
                emit(&mut c, format!("0x{:08x}u", (w >> 32) as u32));
            }
        }
    }
    if line % per_line != 0 {
        c.push('\n');
    }
    c.push_str("};\n");
    Ok((h, c))
}

/// A double literal that C parses back to exactly `v` (Rust's shortest round-trip form).
pub(crate) fn c_double(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// Text safe inside a C comment.
/// `s` made safe inside a `/* … */` comment compiled with `-Wall -Wextra -Werror -pedantic`:
/// no `*/` (ends the comment), no `/*` (`-Wcomment`), no `??` (trigraphs, `-Wtrigraphs`), no
/// backslash or control character, ASCII only (no encoding surprises).
pub(crate) fn c_comment(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        let prev = o.chars().last();
        match c {
            '*' if prev == Some('/') => o.push_str(" *"),
            '/' if prev == Some('*') => o.push_str(" /"),
            '?' if prev == Some('?') => o.push_str(" ?"),
            '\\' => o.push('|'),
            c if c.is_ascii_graphic() || c == ' ' => o.push(c),
            _ => o.push('_'),
        }
    }
    o
}

/// Upper-case identifier forms of the axis names, when all are distinct identifiers.
fn c_axis_names(axes: &[Axis]) -> Option<Vec<String>> {
    let names: Vec<String> = axes
        .iter()
        .map(|a| {
            a.name
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() {
                        c.to_ascii_uppercase()
                    } else {
                        '_'
                    }
                })
                .collect()
        })
        .collect();
    let mut seen = std::collections::HashSet::new();
    (names
        .iter()
        .all(|n: &String| !n.is_empty() && seen.insert(n.clone())))
    .then_some(names)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn literals_round_trip() {
        for v in [
            0.0,
            -10.0,
            2.0,
            360.0 / 7.0,
            1e-6,
            -1.000001,
            358.000001,
            1e300,
        ] {
            let s = c_double(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
            assert!(s.contains(['.', 'e']), "{s}");
        }
    }
    #[test]
    fn prefixes() {
        assert!(check_prefix("confmap").is_ok() && check_prefix("x_9").is_ok());
        for bad in [
            "", "9a", "a-b", "a b", "ä", "_", "_x9", "_X", "a__b", "a_", "int", "while",
        ] {
            assert!(check_prefix(bad).is_err(), "{bad}");
        }
        assert_eq!(c_comment("a/*b*/c??/d\\e\u{1b}"), "a/ *b* /c? ?/d|e_");
        assert_eq!(c_comment("//*"), "// *");
    }
}
