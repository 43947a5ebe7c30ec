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
use crate::resources::{check_memory, estimate};
use crate::term::esc;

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

    /// Serialize: fills `header.sections` with offsets, sizes and CRCs, and ends the header
    /// with `"header_crc32":"XXXXXXXX"` (contract §2).
    pub fn to_bytes(&mut self) -> Vec<u8> {
        let lay = self.layout();
        let mut out = Vec::with_capacity(self.file_len(&lay) as usize);
        self.write_laid_out(&mut out, &indicatif::ProgressBar::hidden(), lay)
            .expect("writing to memory");
        out
    }

    /// Bytes of the serialized file with header and offsets `lay` (from [`Self::layout`]).
    fn file_len(&self, lay: &(Vec<u8>, u64, u64)) -> u64 {
        let (json, occ_bytes, clr_off) = lay;
        let data_start = align64(16 + json.len() as u64);
        data_start
            + match &self.clearance {
                Some(c) => clr_off + 2 * c.len() as u64,
                None => *occ_bytes,
            }
    }

    /// Fill `header.sections` (CRCs computed over the sections in place, no copy) and return
    /// the header JSON, the occupancy bytes and the clearance offset.
    fn layout(&mut self) -> (Vec<u8>, u64, u64) {
        let clr = self
            .clearance
            .as_ref()
            .map(|c| (c.len() as u64, crc32_f16(c)));
        self.layout_with(clr)
    }

    /// [`Self::layout`] with the clearance section's length (values) and CRC-32 given: for a
    /// clearance streamed from elsewhere ([`Self::write_streaming_clearance`]).
    fn layout_with(&mut self, clr: Option<(u64, u32)>) -> (Vec<u8>, u64, u64) {
        let occ_bytes = 8 * self.occupancy.words().len() as u64;
        let mut sections = Map::new();
        sections.insert(
            "occupancy".into(),
            serde_json::to_value(SectionInfo {
                offset: 0,
                bytes: occ_bytes,
                dtype: "bits-u64le".into(),
                crc32: self.occupancy.crc32(),
            })
            .unwrap(),
        );
        let clr_off = align64(occ_bytes);
        if let Some((len, crc32)) = clr {
            sections.insert(
                "clearance".into(),
                serde_json::to_value(SectionInfo {
                    offset: clr_off,
                    bytes: 2 * len,
                    dtype: "f16le".into(),
                    crc32,
                })
                .unwrap(),
            );
        }
        self.header.sections = sections;
        self.header.extra.remove(HEADER_CRC_KEY);
        (header_json_with_crc(&self.header), occ_bytes, clr_off)
    }

    /// Stream the file to `w`: the sections go out in pieces straight from the bitmap and the
    /// clearance, so writing a 1.3 GB grid holds no second copy of it. `progress` advances by
    /// bytes.
    pub fn write_to(
        &mut self,
        w: &mut impl std::io::Write,
        progress: &indicatif::ProgressBar,
    ) -> std::io::Result<()> {
        let lay = self.layout();
        self.write_laid_out(w, progress, lay)
    }

    /// [`Self::write_to`] with the header already laid out (the CRCs are computed once).
    fn write_laid_out(
        &self,
        w: &mut impl std::io::Write,
        progress: &indicatif::ProgressBar,
        (json, occ_bytes, clr_off): (Vec<u8>, u64, u64),
    ) -> std::io::Result<()> {
        let data_start = align64(16 + json.len() as u64);
        w.write_all(MAGIC)?;
        w.write_all(&(json.len() as u64).to_le_bytes())?;
        w.write_all(&json)?;
        w.write_all(&vec![0u8; (data_start - 16 - json.len() as u64) as usize])?;
        for_le_chunks(self.occupancy.words(), |b| {
            progress.inc(b.len() as u64);
            w.write_all(b)
        })?;
        if let Some(c) = &self.clearance {
            w.write_all(&vec![0u8; (clr_off - occ_bytes) as usize])?;
            for_le_f16_chunks(c, |b| {
                progress.inc(b.len() as u64);
                w.write_all(b)
            })?;
        }
        Ok(())
    }

    /// Write atomically (temporary file + rename), streaming (see [`CSpaceFile::write_to`]);
    /// files from [`WRITE_BAR_MIN`] bytes show a `write` progress bar.
    pub fn write(&mut self, path: &Path) -> Result<()> {
        let lay = self.layout();
        let len = self.file_len(&lay);
        let pb = if len >= WRITE_BAR_MIN {
            crate::progress::bar(len, "write")
        } else {
            indicatif::ProgressBar::hidden()
        };
        let r = write_atomic_with(path, |w| self.write_laid_out(w, &pb, lay));
        pb.finish_and_clear();
        r
    }

    /// Write atomically a file whose clearance section is not held (`self.clearance` is
    /// `None`): header and occupancy from `self`, then `fill` writes exactly `count` clearance
    /// values whose little-endian bytes have CRC-32 `crc` (known beforehand: the header comes
    /// first). `merge` streams the shards' clearances this way. An error from `fill` (or
    /// fewer or more bytes than `count` values) leaves nothing under `path`.
    pub fn write_streaming_clearance(
        &mut self,
        path: &Path,
        count: u64,
        crc: u32,
        progress: &indicatif::ProgressBar,
        fill: impl FnOnce(&mut dyn std::io::Write) -> Result<()>,
    ) -> Result<()> {
        use std::io::Write;
        assert!(self.clearance.is_none(), "the clearance is streamed");
        let (json, occ_bytes, clr_off) = self.layout_with(Some((count, crc)));
        let mut failed: Option<Error> = None;
        let r = write_atomic_with(path, |w| {
            self.write_laid_out(w, progress, (json, occ_bytes, clr_off))?;
            w.write_all(&vec![0u8; (clr_off - occ_bytes) as usize])?;
            let mut counted = CountingWriter { w, bytes: 0 };
            if let Err(e) = fill(&mut counted) {
                failed = Some(e);
                return Err(std::io::Error::other("the clearance could not be streamed"));
            }
            if counted.bytes != 2 * count {
                failed = Some(Error::runtime(format!(
                    "{}: {} clearance bytes streamed, the header says {}",
                    crate::term::shown(&path),
                    counted.bytes,
                    2 * count
                )));
                return Err(std::io::Error::other("clearance length"));
            }
            Ok(())
        });
        match failed {
            Some(e) => Err(e),
            None => r,
        }
    }

    /// Read and verify a file; errors name the file. Reads no more than it has validated: the
    /// path must be a regular file (a FIFO or `/dev/zero` is refused before any read), then the
    /// 16-byte prefix (magic, header length, checked against the file size), then the header
    /// (validated in full), then only the sections' bytes, after the memory budget allows them.
    pub fn read(path: &Path) -> Result<Self> {
        use std::io::{Seek, SeekFrom};
        let ctx = |e: Error| e.context(crate::term::shown(&path).to_string());
        let io = |e: std::io::Error| Error::read(path, e);
        let (header, lay, mut f) = open_header(path)?;
        check_memory(
            &format!(
                "{}: a grid of {} configurations",
                crate::term::shown(&path),
                lay.count
            ),
            estimate(lay.end - lay.data_start, 1.0, 0),
        )?;
        // Each section is read straight into its final vector (no byte copy beside it: a
        // 0.5° double turret is 1.3 GB of bits).
        let occ_path = lay.data_start + lay.occ.offset;
        f.seek(SeekFrom::Start(occ_path)).map_err(io)?;
        let mut words = vec![0u64; (lay.occ.bytes / 8) as usize];
        read_le_words(&mut f, &mut words).map_err(io)?;
        check_crc("occupancy", &lay.occ, crc32_words(&words)).map_err(ctx)?;
        let clearance = match &lay.clr {
            None => None,
            Some(s) => {
                f.seek(SeekFrom::Start(lay.data_start + s.offset))
                    .map_err(io)?;
                let mut c = vec![f16::ZERO; (s.bytes / 2) as usize];
                read_le_f16(&mut f, &mut c).map_err(io)?;
                check_crc("clearance", s, crc32_f16(&c)).map_err(ctx)?;
                Some(c)
            }
        };
        assemble(header, &lay, words, clearance).map_err(ctx)
    }

    /// The header and where the sections lie, validated as [`CSpaceFile::read`] validates them
    /// (regular file, prefix, header, `header_crc32`, section sizes within the file), reading
    /// only the prefix and the header: for memory-mapped readers. The sections' CRC-32, trailing
    /// bits and clearance values are not checked (that needs their bytes: see
    /// [`CSpaceFile::from_bytes`]).
    pub fn read_header(path: &Path) -> Result<(Header, Layout)> {
        open_header(path).map(|(h, lay, _)| (h, lay))
    }

    /// Parse and verify bytes: magic, version, header (and its `header_crc32` when present),
    /// section bounds, sizes, CRC-32, clearance values. Pure and never panicking: the entry
    /// point for fuzzing.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let n = prefix(&bytes[..bytes.len().min(16)], bytes.len() as u64)?;
        let json = &bytes[16..16 + n as usize];
        let (header, lay) = parse_header(json, 16 + n, bytes.len() as u64)?;
        decode(
            header,
            &lay,
            &bytes[lay.data_start as usize..lay.end as usize],
        )
    }

    /// Same as [`CSpaceFile::from_bytes`] (the older name).
    pub fn parse(bytes: &[u8]) -> Result<Self> {
        Self::from_bytes(bytes)
    }
}

/// Open `path` and read and validate its prefix and header (see [`CSpaceFile::read`]); the
/// file is returned positioned after the header.
fn open_header(path: &Path) -> Result<(Header, Layout, std::fs::File)> {
    use std::io::Read;
    let ctx = |e: Error| e.context(crate::term::shown(&path).to_string());
    let io = |e: std::io::Error| Error::read(path, e);
    let (mut f, len) = crate::input::open(path, crate::input::Kind::CSpace)?;
    let mut pre = [0u8; 16];
    let got = read_up_to(&mut f, &mut pre).map_err(io)?;
    let n = prefix(&pre[..got], len).map_err(ctx)?;
    let mut json = vec![0u8; n as usize];
    f.read_exact(&mut json).map_err(io)?;
    let (header, lay) = parse_header(&json, 16 + n, len).map_err(ctx)?;
    Ok((header, lay, f))
}

/// Key of the header checksum (contract §2), always the header's last key.
pub const HEADER_CRC_KEY: &str = "header_crc32";

/// Longest JSON header a reader accepts [bytes] (a real one is a few KiB).
pub const MAX_HEADER: u64 = 64 << 20;

/// Section names this reader knows; others are refused (contract §2).
pub const SECTIONS: [&str; 2] = ["occupancy", "clearance"];

/// A writer that counts the bytes through it.
struct CountingWriter<'a, W: std::io::Write> {
    w: &'a mut W,
    bytes: u64,
}

impl<W: std::io::Write> std::io::Write for CountingWriter<'_, W> {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let n = self.w.write(b)?;
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// A `.cspace` file opened for its sections one at a time (`merge` holds one shard's
/// occupancy and a piece of its clearance, never its whole clearance): the prefix and header
/// validated as [`CSpaceFile::read`] validates them, then each section checked as it does —
/// CRC-32, trailing bits, clearances finite and ≥ 0 — with errors naming the file.
pub struct SectionReader {
    path: std::path::PathBuf,
    pub header: Header,
    pub layout: Layout,
    f: std::fs::File,
}

impl SectionReader {
    pub fn open(path: &Path) -> Result<Self> {
        let (header, layout, f) = open_header(path)?;
        Ok(SectionReader {
            path: path.to_path_buf(),
            header,
            layout,
            f,
        })
    }

    /// The occupancy section, checked (its bytes within the memory budget first).
    pub fn occupancy(&mut self) -> Result<Bitmap> {
        use std::io::{Seek, SeekFrom};
        let path = self.path.as_path();
        let lay = &self.layout;
        let io = |e: std::io::Error| Error::read(path, e);
        let ctx = |e: Error| e.context(crate::term::shown(&path).to_string());
        check_memory(
            &format!(
                "{}: the occupancy of {} configurations",
                crate::term::shown(&path),
                lay.count
            ),
            estimate(lay.occ.bytes, 1.0, 0),
        )?;
        self.f
            .seek(SeekFrom::Start(lay.data_start + lay.occ.offset))
            .map_err(io)?;
        let mut words = vec![0u64; (lay.occ.bytes / 8) as usize];
        read_le_words(&mut self.f, &mut words).map_err(io)?;
        check_crc("occupancy", &lay.occ, crc32_words(&words)).map_err(ctx)?;
        Bitmap::from_words(words, lay.count as usize)
            .map_err(|e| ctx(Error::input(format!("section `occupancy`: {e}"))))
    }

    /// The clearance section (none: `Ok(false)`) in pieces of at most 4 Mi values, each
    /// checked before `each` sees it; the CRC-32 is checked after the last piece, so `each`
    /// may have seen the pieces of a corrupted file: write them only to a temporary file.
    pub fn clearance_pieces(&mut self, mut each: impl FnMut(&[f16]) -> Result<()>) -> Result<bool> {
        use std::io::{Seek, SeekFrom};
        let Some(s) = self.layout.clr.clone() else {
            return Ok(false);
        };
        let path = self.path.as_path();
        let io = |e: std::io::Error| Error::read(path, e);
        let ctx = |e: Error| e.context(crate::term::shown(&path).to_string());
        self.f
            .seek(SeekFrom::Start(self.layout.data_start + s.offset))
            .map_err(io)?;
        let total = (s.bytes / 2) as usize;
        let mut buf = vec![f16::ZERO; total.min(IO_CHUNK / 2)];
        let (mut done, mut h) = (0usize, crc32fast::Hasher::new());
        while done < total {
            let part = &mut buf[..(total - done).min(IO_CHUNK / 2)];
            read_le_f16(&mut self.f, part).map_err(io)?;
            check_clearances(&self.header.axes, done, part).map_err(ctx)?;
            hash_f16(&mut h, part);
            each(part)?;
            done += part.len();
        }
        check_crc("clearance", &s, h.finalize()).map_err(ctx)?;
        Ok(true)
    }
}

/// A writer stores distances saturated at the cap: never NaN, inf or negative. `c` holds the
/// clearances of configurations `first ..` of the grid of `axes`.
fn check_clearances(axes: &[Axis], first: usize, c: &[f16]) -> Result<()> {
    if let Some(i) = c.iter().position(|v| !(v.is_finite() && v.to_f32() >= 0.0)) {
        let g = Grid::new(axes.to_vec());
        return Err(Error::input(format!(
            "section `clearance`: configuration {} (grid {:?}) holds {}; clearances are finite and >= 0 mm: file is corrupted",
            first + i,
            g.unindex(first + i),
            c[i]
        )));
    }
    Ok(())
}

/// The header's JSON bytes ending in `"header_crc32":"XXXXXXXX"}`, XXXXXXXX being the CRC-32
/// of these bytes with the digits written as `00000000`.
fn header_json_with_crc(h: &Header) -> Vec<u8> {
    let mut json = serde_json::to_vec(h).expect("header serializes");
    debug_assert_eq!(json.last(), Some(&b'}'));
    json.pop();
    json.extend_from_slice(format!(",\"{HEADER_CRC_KEY}\":\"00000000\"}}").as_bytes());
    let crc = crc32fast::hash(&json);
    let at = json.len() - 10;
    json[at..at + 8].copy_from_slice(format!("{crc:08x}").as_bytes());
    json
}

/// Check `header_crc32` when the header has one: it must be the last key, written exactly as
/// the contract says, and match the CRC of the header with its digits zeroed.
fn check_header_crc(json: &[u8], raw: &Value) -> Result<()> {
    let Some(v) = raw.get(HEADER_CRC_KEY) else {
        return Ok(()); // written before this revision: still readable
    };
    let bad = |m: &str| Err(Error::input(format!("header: `{HEADER_CRC_KEY}` {m}")));
    let key = format!("\"{HEADER_CRC_KEY}\":\"");
    let key = key.as_bytes();
    let Some(pos) = json.windows(key.len()).rposition(|w| w == key) else {
        return bad("is not written as \"header_crc32\":\"XXXXXXXX\" (no spaces)");
    };
    let d0 = pos + key.len();
    let tail = &json[d0..];
    let digits = match tail.get(..8) {
        Some(d) if d.iter().all(|c| matches!(c, b'0'..=b'9' | b'a'..=b'f')) => d,
        _ => return bad("must be 8 lowercase hex digits"),
    };
    let rest = std::str::from_utf8(&tail[8..]).unwrap_or("");
    if !(rest.starts_with('"') && rest[1..].trim() == "}") {
        return bad("must be the header's last key");
    }
    if v.as_str().map(str::as_bytes) != Some(digits) {
        return bad("must be a string of 8 lowercase hex digits");
    }
    let mut z = json.to_vec();
    z[d0..d0 + 8].copy_from_slice(b"00000000");
    let crc = format!("{:08x}", crc32fast::hash(&z));
    if crc.as_bytes() != digits {
        return Err(Error::input(format!(
            "header: CRC-32 mismatch (header_crc32 {}, header bytes give {crc}): the header is corrupted",
            String::from_utf8_lossy(digits)
        )));
    }
    Ok(())
}

/// Read into `buf` until it is full or the file ends; returns the bytes read.
fn read_up_to(f: &mut impl std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match f.read(&mut buf[got..])? {
            0 => break,
            k => got += k,
        }
    }
    Ok(got)
}

/// Check the 16-byte prefix (magic, header length) of a file of `len` bytes; returns N.
fn prefix(pre: &[u8], len: u64) -> Result<u64> {
    let bad = |m: String| Error::input(m);
    if pre.len() < 16 {
        return Err(bad(format!(
            "truncated: {} bytes, a .cspace file has at least 16",
            pre.len()
        )));
    }
    if &pre[0..8] != MAGIC {
        return Err(bad(
            "bad magic: not a .cspace file (expected CSPACE01)".into()
        ));
    }
    let n = u64::from_le_bytes(pre[8..16].try_into().expect("8 bytes"));
    if n > MAX_HEADER {
        return Err(bad(format!(
            "header length {n} bytes is more than the {MAX_HEADER} a reader accepts: file is corrupted"
        )));
    }
    if 16 + n > len {
        return Err(bad(format!(
            "truncated: header of {n} bytes does not fit in {len} bytes"
        )));
    }
    Ok(n)
}

/// Where the sections lie, validated against the axes and the file length: section `s` holds
/// bytes `data_start + s.offset .. data_start + s.offset + s.bytes` of the file.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Configurations of the grid (the product of the axis counts).
    pub count: u64,
    /// First byte of the data (a multiple of 64).
    pub data_start: u64,
    /// End of the last section (absolute); the reader reads `data_start..end`.
    pub end: u64,
    pub occ: SectionInfo,
    pub clr: Option<SectionInfo>,
}

/// Parse and validate the header: version, `header_crc32`, format, positive finite δ and
/// steps, finite axis ends, unique axis names, known sections of the right sizes inside a file
/// of `len` bytes.
fn parse_header(json: &[u8], json_end: u64, len: u64) -> Result<(Header, Layout)> {
    let bad = |m: String| Error::input(m);
    let raw: Value =
        serde_json::from_slice(json).map_err(|e| bad(format!("header is not valid JSON: {e}")))?;
    let major = raw
        .get("version")
        .and_then(|v| v.as_f64())
        .ok_or_else(|| bad("header: missing numeric `version`".into()))?;
    if major.floor() as i64 != VERSION as i64 {
        return Err(bad(format!(
            "unknown version {major}: this reader understands version {VERSION}"
        )));
    }
    check_header_crc(json, &raw)?;
    let mut header: Header =
        serde_json::from_value(raw).map_err(|e| bad(format!("header: {e}")))?;
    header.extra.remove(HEADER_CRC_KEY);
    if header.format != "cspace" {
        return Err(bad(format!(
            "header: format is `{}`, expected `cspace`",
            esc(&header.format)
        )));
    }
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(bad(format!(
                "header: `{what}` = {v} must be finite and > 0"
            )))
        }
    };
    positive("safe_distance", header.safe_distance)?;
    positive("clearance_cap", header.clearance_cap)?;
    if let Some(d) = header.point_spacing {
        positive("point_spacing", d)?;
    }
    if header.axes.is_empty() {
        return Err(bad("header: no axes".into()));
    }
    // Names end up in messages, pictures and generated C: no control characters, so nothing
    // read from a file can move the cursor or forge a line of output.
    for (what, name) in std::iter::once(("scene", &header.scene))
        .chain(header.axes.iter().map(|a| ("axis name", &a.name)))
    {
        if !crate::term::is_clean(name) || name.is_empty() {
            return Err(bad(format!(
                "header: {what} `{}` is empty or has control characters",
                esc(name)
            )));
        }
    }
    let mut count: u64 = 1;
    for (k, a) in header.axes.iter().enumerate() {
        a.check().map_err(|e| bad(format!("header: {}", esc(&e))))?;
        if header.axes[..k].iter().any(|b| b.name == a.name) {
            return Err(bad(format!(
                "header: axis name `{}` appears twice",
                esc(&a.name)
            )));
        }
        count = count
            .checked_mul(a.count as u64)
            .filter(|&c| c <= 1u64 << 40)
            .ok_or_else(|| bad("header: grid too large (more than 2^40 configurations)".into()))?;
    }
    for k in header.sections.keys() {
        if !SECTIONS.contains(&k.as_str()) {
            return Err(bad(format!(
                "header: unknown section `{}` (this reader knows {})",
                esc(k),
                SECTIONS.join(", ")
            )));
        }
    }
    let data_start = align64(json_end);
    let section = |name: &str, dtype: &str, want: u64| -> Result<Option<SectionInfo>> {
        let Some(v) = header.sections.get(name) else {
            return Ok(None);
        };
        let s: SectionInfo = serde_json::from_value(v.clone())
            .map_err(|e| bad(format!("header: section `{name}`: {e}")))?;
        if s.dtype != dtype {
            return Err(bad(format!(
                "section `{name}`: dtype `{}`, expected `{dtype}`",
                esc(&s.dtype)
            )));
        }
        if s.bytes != want {
            return Err(bad(format!(
                "section `{name}`: {} bytes, the axes need {want}",
                s.bytes
            )));
        }
        let end = data_start
            .checked_add(s.offset)
            .and_then(|a| a.checked_add(s.bytes));
        match end {
            Some(e) if e <= len => Ok(Some(s)),
            _ => Err(bad(format!(
                "truncated: section `{name}` needs bytes up to {}, file has {len}",
                end.map_or("overflow".to_string(), |e| e.to_string()),
            ))),
        }
    };
    let occ = section("occupancy", "bits-u64le", 8 * count.div_ceil(64))?
        .ok_or_else(|| bad("header: no `occupancy` section".into()))?;
    let clr = section("clearance", "f16le", 2 * count)?;
    let end_of = |s: &SectionInfo| data_start + s.offset + s.bytes;
    let end = end_of(&occ).max(clr.as_ref().map_or(0, end_of));
    Ok((
        header,
        Layout {
            count,
            data_start,
            end,
            occ,
            clr,
        },
    ))
}

/// Check the sections' CRCs and decode them; `data` holds bytes `data_start..end`.
fn decode(header: Header, lay: &Layout, data: &[u8]) -> Result<CSpaceFile> {
    check_memory(
        &format!("a grid of {} configurations", lay.count),
        estimate(
            lay.count,
            0.125 + if lay.clr.is_some() { 2.0 } else { 0.0 },
            0,
        ),
    )?;
    let bytes_of = |name: &str, s: &SectionInfo| -> Result<&[u8]> {
        let a = s.offset as usize;
        let d = &data[a..a + s.bytes as usize];
        check_crc(name, s, crc32fast::hash(d))?;
        Ok(d)
    };
    let occ = bytes_of("occupancy", &lay.occ)?;
    let words: Vec<u64> = occ
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let clearance = match &lay.clr {
        None => None,
        Some(s) => Some(
            bytes_of("clearance", s)?
                .chunks_exact(2)
                .map(|b| f16::from_le_bytes([b[0], b[1]]))
                .collect(),
        ),
    };
    assemble(header, lay, words, clearance)
}

/// Refuse a section whose bytes give CRC-32 `crc` instead of the header's.
fn check_crc(name: &str, s: &SectionInfo, crc: u32) -> Result<()> {
    if crc != s.crc32 {
        return Err(Error::input(format!(
            "section `{name}`: CRC-32 mismatch (header {:#010x}, data {crc:#010x}): file is corrupted",
            s.crc32
        )));
    }
    Ok(())
}

/// The file from CRC-checked sections: trailing bits 0, clearances finite and ≥ 0.
fn assemble(
    header: Header,
    lay: &Layout,
    words: Vec<u64>,
    clearance: Option<Vec<f16>>,
) -> Result<CSpaceFile> {
    let bad = |m: String| Error::input(m);
    let occupancy = Bitmap::from_words(words, lay.count as usize)
        .map_err(|e| bad(format!("section `occupancy`: {e}")))?;
    if let Some(c) = &clearance {
        check_clearances(&header.axes, 0, c)?;
    }
    Ok(CSpaceFile {
        header,
        occupancy,
        clearance,
    })
}

/// Bytes per piece when streaming sections to and from disk.
const IO_CHUNK: usize = 8 << 20;

/// Files from this size show a progress bar while written [bytes].
pub const WRITE_BAR_MIN: u64 = 256 << 20;

/// Call `f` on the little-endian bytes of `words`, [`IO_CHUNK`] bytes at a time (on a
/// little-endian machine the words' own memory, no copy).
pub fn for_le_chunks<E>(
    words: &[u64],
    mut f: impl FnMut(&[u8]) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    for part in words.chunks(IO_CHUNK / 8) {
        if cfg!(target_endian = "little") {
            f(bytemuck::cast_slice(part))?;
        } else {
            let b: Vec<u8> = part.iter().flat_map(|w| w.to_le_bytes()).collect();
            f(&b)?;
        }
    }
    Ok(())
}

/// CRC-32 of the little-endian bytes of `words` (the occupancy section), without a copy.
pub fn crc32_words(words: &[u64]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    let _ = for_le_chunks::<()>(words, |b| {
        h.update(b);
        Ok(())
    });
    h.finalize()
}

/// Call `f` on the little-endian bytes of clearance values, [`IO_CHUNK`] bytes at a time (on
/// a little-endian machine the values' own memory, no copy).
pub fn for_le_f16_chunks<E>(
    c: &[f16],
    mut f: impl FnMut(&[u8]) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    for part in c.chunks(IO_CHUNK / 2) {
        if cfg!(target_endian = "little") {
            f(bytemuck::cast_slice(part))?;
        } else {
            let b: Vec<u8> = part.iter().flat_map(|v| v.to_le_bytes()).collect();
            f(&b)?;
        }
    }
    Ok(())
}

/// Feed the little-endian bytes of clearance values to a CRC-32 (a section's, or one made of
/// several files' pieces in order, as `merge` does).
pub fn hash_f16(h: &mut crc32fast::Hasher, c: &[f16]) {
    let _ = for_le_f16_chunks::<()>(c, |b| {
        h.update(b);
        Ok(())
    });
}

/// CRC-32 of the little-endian bytes of a clearance array.
fn crc32_f16(c: &[f16]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    hash_f16(&mut h, c);
    h.finalize()
}

/// Fill `words` from little-endian bytes read from `r`.
fn read_le_words(r: &mut impl std::io::Read, words: &mut [u64]) -> std::io::Result<()> {
    r.read_exact(bytemuck::cast_slice_mut(words))?;
    if cfg!(target_endian = "big") {
        words.iter_mut().for_each(|w| *w = u64::from_le(*w));
    }
    Ok(())
}

/// Fill `c` from little-endian halves read from `r`.
fn read_le_f16(r: &mut impl std::io::Read, c: &mut [f16]) -> std::io::Result<()> {
    r.read_exact(bytemuck::cast_slice_mut(c))?;
    if cfg!(target_endian = "big") {
        c.iter_mut()
            .for_each(|v| *v = f16::from_bits(u16::from_le(v.to_bits())));
    }
    Ok(())
}

/// First multiple of 64 ≥ `x`.
pub fn align64(x: u64) -> u64 {
    x.div_ceil(64) * 64
}
