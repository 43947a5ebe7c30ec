//! `export --format npy` (contract §6): NumPy `.npy` (format version 1.0) of the unpacked
//! occupancy (`|u1`, 1 = collision) and of the clearance (`<f2`), shape = axis counts, C order,
//! plus `axes.json`. Also a small `.npy` header reader, used by the tests and by anyone who
//! wants to check a file without Python.

use serde_json::{json, Value};

use crate::cspace::CSpaceFile;
use crate::error::{Error, Result};

/// `.npy` magic.
pub const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// A complete `.npy` v1.0 file: header for `descr`/`shape` followed by `data`.
pub fn npy_bytes(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let mut out = npy_header(descr, shape);
    out.extend_from_slice(data);
    out
}

/// The `.npy` v1.0 header for `descr`/`shape` (the data follows it). Padded with spaces to a
/// multiple of 64 bytes and ending in `\n`, as numpy does.
pub fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let shape_s = match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_s}, }}");
    let unpadded = MAGIC.len() + 2 + 2 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// What a `.npy` header says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NpyHeader {
    pub descr: String,
    pub fortran_order: bool,
    pub shape: Vec<usize>,
    /// Byte offset of the data.
    pub data_start: usize,
}

/// Parse a `.npy` (v1/v2/v3) header, checking that the data length matches shape × item size
/// for the dtypes written here (`|u1`, `<f2`).
pub fn parse_npy_header(bytes: &[u8]) -> Result<NpyHeader> {
    let bad = |m: &str| Error::input(format!("npy: {m}"));
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err(bad("bad magic"));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            12,
        ),
        v => return Err(bad(&format!("unsupported version {v}"))),
    };
    let end = start
        .checked_add(len)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| bad("truncated header"))?;
    let text = std::str::from_utf8(&bytes[start..end]).map_err(|_| bad("header is not text"))?;
    if !text.ends_with('\n') || end % 64 != 0 {
        return Err(bad("header not newline-terminated / 64-byte aligned"));
    }
    let field = |key: &str| -> Result<&str> {
        let k = format!("'{key}':");
        let at = text.find(&k).ok_or_else(|| bad(&format!("no `{key}`")))?;
        Ok(text[at + k.len()..].trim_start())
    };
    let descr = field("descr")?;
    let descr = descr
        .strip_prefix('\'')
        .and_then(|d| d.split('\'').next())
        .ok_or_else(|| bad("descr"))?;
    let fortran_order = field("fortran_order")?.starts_with("True");
    let shape_s = field("shape")?;
    let inner = shape_s
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad("shape"))?;
    let shape = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| bad("shape entry")))
        .collect::<Result<Vec<_>>>()?;
    let item = match descr {
        "|u1" | "|b1" => 1,
        "<f2" => 2,
        d => return Err(bad(&format!("unsupported descr {d}"))),
    };
    let want = shape
        .iter()
        .try_fold(item, |a: usize, &s| a.checked_mul(s))
        .ok_or_else(|| bad("shape overflows"))?;
    if bytes.len() - end != want {
        return Err(bad(&format!(
            "data is {} bytes, shape needs {want}",
            bytes.len() - end
        )));
    }
    Ok(NpyHeader {
        descr: descr.to_string(),
        fortran_order,
        shape,
        data_start: end,
    })
}

/// Configurations unpacked per piece while streaming `occupancy.npy`.
const PIECE: usize = 1 << 23;

/// Bytes of `occupancy.npy` and (when the file has clearance) `clearance.npy`.
pub fn npy_sizes(file: &CSpaceFile) -> (u64, Option<u64>) {
    let shape: Vec<usize> = file.header.axes.iter().map(|a| a.count).collect();
    let n = file.configs() as u64;
    let occ = npy_header("|u1", &shape).len() as u64 + n;
    let clr = file
        .clearance
        .as_ref()
        .map(|_| npy_header("<f2", &shape).len() as u64 + 2 * n);
    (occ, clr)
}

/// Stream `occupancy.npy` (unpacked `|u1`, 1 = collision) to `w`, [`PIECE`] configurations at
/// a time: memory stays at the bits, whatever the grid (a 0.5° double turret unpacks to
/// 10 GB). `progress` advances by configurations.
pub fn write_occupancy_npy(
    file: &CSpaceFile,
    w: &mut impl std::io::Write,
    progress: &indicatif::ProgressBar,
) -> std::io::Result<()> {
    write_occupancy_pieces(file, w, progress, PIECE)
}

/// [`write_occupancy_npy`] in pieces of `piece` configurations (a multiple of 64; tests use
/// small ones).
fn write_occupancy_pieces(
    file: &CSpaceFile,
    w: &mut impl std::io::Write,
    progress: &indicatif::ProgressBar,
    piece: usize,
) -> std::io::Result<()> {
    debug_assert!(piece.is_multiple_of(64) && piece > 0);
    let shape: Vec<usize> = file.header.axes.iter().map(|a| a.count).collect();
    w.write_all(&npy_header("|u1", &shape))?;
    let n = file.configs();
    let words = file.occupancy.words();
    let mut buf = vec![0u8; piece.min(n.next_multiple_of(64))];
    for (p, ws) in words.chunks(piece / 64).enumerate() {
        let i0 = p * piece;
        let len = piece.min(n - i0);
        for (k, &word) in ws.iter().enumerate() {
            let out = &mut buf[k * 64..(k * 64 + 64).min(len)];
            for (b, o) in out.iter_mut().enumerate() {
                *o = ((word >> b) & 1) as u8;
            }
        }
        w.write_all(&buf[..len])?;
        progress.inc(len as u64);
    }
    Ok(())
}

/// Stream `clearance.npy` (`<f2`, mm) to `w`; nothing when the file has no clearance.
pub fn write_clearance_npy(
    file: &CSpaceFile,
    w: &mut impl std::io::Write,
    progress: &indicatif::ProgressBar,
) -> std::io::Result<()> {
    let Some(c) = &file.clearance else {
        return Ok(());
    };
    let shape: Vec<usize> = file.header.axes.iter().map(|a| a.count).collect();
    w.write_all(&npy_header("<f2", &shape))?;
    for part in c.chunks(PIECE) {
        let bytes: Vec<u8> = part.iter().flat_map(|v| v.to_le_bytes()).collect();
        w.write_all(&bytes)?;
        progress.inc(part.len() as u64);
    }
    Ok(())
}

/// `axes.json`: what the `.npy` files hold and how to index them.
pub fn axes_json(file: &CSpaceFile) -> Value {
    let shape: Vec<usize> = file.header.axes.iter().map(|a| a.count).collect();
    let h = &file.header;
    json!({
        "scene": h.scene,
        "scene_sha256": h.scene_sha256,
        "safe_distance": h.safe_distance,
        "point_spacing": h.point_spacing,
        "clearance_cap": h.clearance_cap,
        "certified": h.certified,
        "shape": shape,
        "order": "C (row-major, last axis fastest), as the .cspace index",
        "axes": h.axes,
        "values": "axis k, index i: min + i*step [deg]",
        "occupancy": {"file": "occupancy.npy", "dtype": "uint8", "meaning": "1 = collision",
                      "crc32_cspace_section": file.occupancy.crc32()},
        "clearance": file.clearance.as_ref().map(|_| json!({"file": "clearance.npy", "dtype": "float16", "unit": "mm",
                      "saturates_at": h.clearance_cap})),
    })
}

/// The three outputs in memory: (`occupancy.npy`, `clearance.npy` if the file has clearance,
/// `axes.json`). Small grids only; `export` streams them ([`write_occupancy_npy`]).
pub fn npy_exports(file: &CSpaceFile) -> (Vec<u8>, Option<Vec<u8>>, Value) {
    let hidden = indicatif::ProgressBar::hidden();
    let mut occ = Vec::new();
    write_occupancy_npy(file, &mut occ, &hidden).expect("in memory");
    let clr = file.clearance.as_ref().map(|_| {
        let mut c = Vec::new();
        write_clearance_npy(file, &mut c, &hidden).expect("in memory");
        c
    });
    (occ, clr, axes_json(file))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_occupancy_matches_bit_by_bit() {
        use crate::cspace::{Axis, Bitmap};
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x6e9);
        for (a, b) in [(1usize, 1usize), (3, 21), (7, 64), (13, 77)] {
            let n = a * b;
            let mut bits = Bitmap::new(n);
            for i in 0..n {
                bits.set(i, rng.random_bool(0.3));
            }
            let ax = |name: &str, count| Axis {
                name: name.into(),
                min: 0.0,
                step: 1.0,
                count,
                wrap: false,
            };
            let f = CSpaceFile::new(
                "t",
                "",
                5.0,
                None,
                100.0,
                vec![ax("a", a), ax("b", b)],
                bits.clone(),
                None,
            );
            for piece in [64usize, 128, 1 << 23] {
                let mut out = Vec::new();
                write_occupancy_pieces(&f, &mut out, &indicatif::ProgressBar::hidden(), piece)
                    .unwrap();
                let h = parse_npy_header(&out).unwrap();
                assert_eq!(h.shape, vec![a, b]);
                let data = &out[h.data_start..];
                assert!(
                    (0..n).all(|i| data[i] == bits.get(i) as u8),
                    "n {n} piece {piece}"
                );
            }
        }
    }
    #[test]
    fn header_round_trip() {
        for shape in [
            vec![7usize],
            vec![3, 4],
            vec![180, 36, 180, 36],
            vec![1, 1, 1, 1, 1, 1, 1],
        ] {
            let n: usize = shape.iter().product();
            let b = npy_bytes("|u1", &shape, &vec![1u8; n.min(1000)][..n.min(1000)]);
            if n <= 1000 {
                let h = parse_npy_header(&b).unwrap();
                assert_eq!(h.shape, shape);
                assert_eq!(h.data_start % 64, 0);
                assert!(!h.fortran_order);
            } else {
                assert!(parse_npy_header(&b).is_err());
            }
        }
    }
}
