//! The `.cspace` file (contract §2): magic, JSON header, 64-byte aligned sections with CRC-32.
//!
//! The reader never panics on arbitrary bytes: every length and offset is checked before use
//! (see the corruption property test in `tests/cspace_file.rs`).

use std::path::Path;

use half::f16;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::{Axis, Bitmap, Grid};
use crate::error::{write_atomic_with, Error, Result};

/// File magic, bytes 0..8.
pub const MAGIC: &[u8; 8] = b"CSPACE01";
/// Major version this reader understands.
pub const VERSION: u64 = 1;

/// Where one section lies and its checksum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SectionInfo {
    pub offset: u64,
    pub bytes: u64,
    pub dtype: String,
    pub crc32: u32,
}

/// The JSON header. Unknown keys are kept in `extra` and written back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    pub version: Value,
    pub scene: String,
    #[serde(default)]
    pub scene_sha256: String,
    pub safe_distance: f64,
    #[serde(default)]
    pub point_spacing: Option<f64>,
    #[serde(default = "default_cap")]
    pub clearance_cap: f64,
    #[serde(default)]
    pub certified: bool,
    pub axes: Vec<Axis>,
    pub sections: Map<String, Value>,
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

fn default_cap() -> f64 {
    100.0
}

/// A whole C-space in memory: header, occupancy, optional clearance.
#[derive(Clone, Debug)]
pub struct CSpaceFile {
    pub header: Header,
    pub occupancy: Bitmap,
    pub clearance: Option<Vec<f16>>,
}

impl CSpaceFile {
    /// A new file for `axes`; sections are filled in by [`CSpaceFile::to_bytes`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scene: &str,
        scene_sha256: &str,
        safe_distance: f64,
        point_spacing: Option<f64>,
        clearance_cap: f64,
        axes: Vec<Axis>,
        occupancy: Bitmap,
        clearance: Option<Vec<f16>>,
    ) -> Self {
        CSpaceFile {
            header: Header {
                format: "cspace".into(),
                version: Value::from(VERSION),
                scene: scene.into(),
                scene_sha256: scene_sha256.into(),
                safe_distance,
                point_spacing,
                clearance_cap,
                certified: false,
                axes,
                sections: Map::new(),
                extra: Map::new(),
            },
            occupancy,
            clearance,
        }
    }

    /// The grid of this file's axes.
    pub fn grid(&self) -> Grid {
        Grid::new(self.header.axes.clone())
    }

    /// Number of configurations.
    pub fn configs(&self) -> usize {
        self.occupancy.len()
    }

    /// Clearance of configuration `i` [mm], if the file has a clearance section.
    pub fn clearance_at(&self, i: usize) -> Option<f32> {
        self.clearance.as_ref().map(|c| c[i].to_f32())
    }

    /// Serialize: fills `header.sections` with offsets, sizes and CRCs.
    pub fn to_bytes(&mut self) -> Vec<u8> {
        let occ = self.occupancy.to_le_bytes();
        let mut sections = Map::new();
        sections.insert(
            "occupancy".into(),
            serde_json::to_value(SectionInfo {
                offset: 0,
                bytes: occ.len() as u64,
                dtype: "bits-u64le".into(),
                crc32: crc32fast::hash(&occ),
            })
            .unwrap(),
        );
        let clr: Option<Vec<u8>> = self
            .clearance
            .as_ref()
            .map(|c| bytemuck::cast_slice::<f16, u8>(c).to_vec());
        let clr_off = align64(occ.len() as u64);
        if let Some(c) = &clr {
            sections.insert(
                "clearance".into(),
                serde_json::to_value(SectionInfo {
                    offset: clr_off,
                    bytes: c.len() as u64,
                    dtype: "f16le".into(),
                    crc32: crc32fast::hash(c),
                })
                .unwrap(),
            );
        }
        self.header.sections = sections;
        let json = serde_json::to_vec(&self.header).expect("header serializes");
        let data_start = align64(16 + json.len() as u64) as usize;
        let total = data_start
            + clr
                .as_ref()
                .map_or(occ.len(), |c| clr_off as usize + c.len());
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        out.resize(data_start, 0);
        out.extend_from_slice(&occ);
        if let Some(c) = &clr {
            out.resize(data_start + clr_off as usize, 0);
            out.extend_from_slice(c);
        }
        out
    }

    /// Write atomically (temporary file + rename).
    pub fn write(&mut self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes();
        write_atomic_with(path, |w| {
            use std::io::Write;
            w.write_all(&bytes)
        })
    }

    /// Read and verify a file; errors name the file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
        Self::parse(&bytes).map_err(|e| e.context(path.display()))
    }

    /// Parse and verify bytes: magic, version, header, section bounds, sizes, CRC-32.
    pub fn parse(bytes: &[u8]) -> Result<Self> {
        let bad = |m: String| Error::input(m);
        if bytes.len() < 16 {
            return Err(bad(format!(
                "truncated: {} bytes, a .cspace file has at least 16",
                bytes.len()
            )));
        }
        if &bytes[0..8] != MAGIC {
            return Err(bad(
                "bad magic: not a .cspace file (expected CSPACE01)".into()
            ));
        }
        let n = u64::from_le_bytes(bytes[8..16].try_into().unwrap());
        let json_end = 16u64
            .checked_add(n)
            .filter(|&e| e <= bytes.len() as u64)
            .ok_or_else(|| {
                bad(format!(
                    "truncated: header of {n} bytes does not fit in {} bytes",
                    bytes.len()
                ))
            })?;
        let json = &bytes[16..json_end as usize];
        let raw: Value = serde_json::from_slice(json)
            .map_err(|e| bad(format!("header is not valid JSON: {e}")))?;
        let major = raw
            .get("version")
            .and_then(|v| v.as_f64())
            .ok_or_else(|| bad("header: missing numeric `version`".into()))?;
        if major.floor() as i64 != VERSION as i64 {
            return Err(bad(format!(
                "unknown version {major}: this reader understands version {VERSION}"
            )));
        }
        let header: Header =
            serde_json::from_value(raw).map_err(|e| bad(format!("header: {e}")))?;
        if header.format != "cspace" {
            return Err(bad(format!(
                "header: format is `{}`, expected `cspace`",
                header.format
            )));
        }
        if header.axes.is_empty() {
            return Err(bad("header: no axes".into()));
        }
        let mut count: u64 = 1;
        for a in &header.axes {
            a.check().map_err(|e| bad(format!("header: {e}")))?;
            count = count
                .checked_mul(a.count as u64)
                .filter(|&c| c <= 1u64 << 40)
                .ok_or_else(|| bad("header: grid too large".into()))?;
        }
        let data_start = align64(json_end);
        let section = |name: &str, dtype: &str, want: u64| -> Result<Option<&[u8]>> {
            let Some(v) = header.sections.get(name) else {
                return Ok(None);
            };
            let s: SectionInfo = serde_json::from_value(v.clone())
                .map_err(|e| bad(format!("header: section `{name}`: {e}")))?;
            if s.dtype != dtype {
                return Err(bad(format!(
                    "section `{name}`: dtype `{}`, expected `{dtype}`",
                    s.dtype
                )));
            }
            if s.bytes != want {
                return Err(bad(format!(
                    "section `{name}`: {} bytes, the axes need {want}",
                    s.bytes
                )));
            }
            let start = data_start.checked_add(s.offset);
            let end = start.and_then(|a| a.checked_add(s.bytes));
            match (start, end) {
                (Some(a), Some(b)) if b <= bytes.len() as u64 => {
                    let data = &bytes[a as usize..b as usize];
                    let crc = crc32fast::hash(data);
                    if crc != s.crc32 {
                        return Err(bad(format!(
                            "section `{name}`: CRC-32 mismatch (header {:#010x}, data {crc:#010x}): file is corrupted",
                            s.crc32
                        )));
                    }
                    Ok(Some(data))
                }
                _ => Err(bad(format!(
                    "truncated: section `{name}` needs bytes up to {}, file has {}",
                    end.map_or("overflow".to_string(), |e| e.to_string()),
                    bytes.len()
                ))),
            }
        };
        let occ = section("occupancy", "bits-u64le", 8 * count.div_ceil(64))?
            .ok_or_else(|| bad("header: no `occupancy` section".into()))?;
        let words: Vec<u64> = occ
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let occupancy = Bitmap::from_words(words, count as usize)
            .map_err(|e| bad(format!("section `occupancy`: {e}")))?;
        let clearance = section("clearance", "f16le", 2 * count)?.map(|c| {
            c.chunks_exact(2)
                .map(|b| f16::from_le_bytes([b[0], b[1]]))
                .collect::<Vec<_>>()
        });
        Ok(CSpaceFile {
            header,
            occupancy,
            clearance,
        })
    }
}

/// First multiple of 64 ≥ `x`.
pub fn align64(x: u64) -> u64 {
    x.div_ceil(64) * 64
}
