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
/// The header is padded with spaces to a multiple of 64 bytes and ends in `\n`, as numpy does.
pub fn npy_bytes(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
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
    let mut out = Vec::with_capacity(10 + dict.len() + data.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend_from_slice(data);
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
    let want = shape.iter().product::<usize>() * item;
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

/// The three outputs: (`occupancy.npy`, `clearance.npy` if the file has clearance, `axes.json`).
pub fn npy_exports(file: &CSpaceFile) -> (Vec<u8>, Option<Vec<u8>>, Value) {
    let shape: Vec<usize> = file.header.axes.iter().map(|a| a.count).collect();
    let n = file.configs();
    let mut occ = vec![0u8; n];
    for (w, &word) in file.occupancy.words().iter().enumerate() {
        if word == 0 {
            continue;
        }
        for b in 0..64 {
            let i = w * 64 + b;
            if i < n && (word >> b) & 1 == 1 {
                occ[i] = 1;
            }
        }
    }
    let occ_npy = npy_bytes("|u1", &shape, &occ);
    let clr_npy = file.clearance.as_ref().map(|c| {
        let bytes: Vec<u8> = c.iter().flat_map(|v| v.to_le_bytes()).collect();
        npy_bytes("<f2", &shape, &bytes)
    });
    let h = &file.header;
    let axes = json!({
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
                      "crc32_cspace_section": crc32fast::hash(&file.occupancy.to_le_bytes())},
        "clearance": clr_npy.as_ref().map(|_| json!({"file": "clearance.npy", "dtype": "float16", "unit": "mm",
                      "saturates_at": h.clearance_cap})),
    });
    (occ_npy, clr_npy, axes)
}

#[cfg(test)]
mod tests {
    use super::*;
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
