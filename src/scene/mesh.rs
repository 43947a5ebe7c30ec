//! Mesh and point-cloud loaders: STL (binary read here, ASCII through `stl_io`), OBJ (`tobj`),
//! PLY (`ply-rs`), XYZ (one `x y z` per line). Errors name the file and what is wrong in plain
//! words. Every input is checked to be a regular file of bounded size (from its metadata, so a
//! FIFO or device is refused without opening it) before a byte is read, and counts inside a
//! file are checked against its size before anything is allocated from them.

use std::path::Path;

use crate::error::{Error, Result};
use crate::math::Vec3;

/// A triangle soup, world frame at the zero pose [mm].
pub type Triangles = Vec<[Vec3; 3]>;

fn ext(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn bad(path: &Path, m: impl std::fmt::Display) -> Error {
    Error::input(format!("{}: {m}", crate::term::shown(&path)))
}

fn check_finite(path: &Path, v: &[Vec3]) -> Result<()> {
    if let Some(i) = v.iter().position(|p| !p.is_finite()) {
        return Err(bad(
            path,
            format!("vertex {i} has a NaN or infinite coordinate"),
        ));
    }
    Ok(())
}

/// Largest mesh or point-cloud file accepted [bytes] (also bounded by the memory budget).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// Read a mesh or point cloud through the input door ([`crate::input::read`]).
fn read_input(path: &Path) -> Result<Vec<u8>> {
    crate::input::read(path, crate::input::Kind::Mesh)
}

/// STL: binary when the header's triangle count matches the file size exactly, else ASCII
/// (`solid …`); anything else is named for what it is.
fn read_stl(path: &Path, bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[usize; 3]>)> {
    let count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64);
    if let Some(n) = count {
        let want = 84 + 50 * n;
        if want == bytes.len() as u64 {
            let mut verts = Vec::with_capacity(3 * n as usize);
            for t in bytes[84..].chunks_exact(50) {
                let f = |o: usize| f32::from_le_bytes([t[o], t[o + 1], t[o + 2], t[o + 3]]);
                for v in 0..3 {
                    let o = 12 + 12 * v;
                    verts.push(Vec3::new(f(o), f(o + 4), f(o + 8)));
                }
            }
            let faces = (0..n as usize)
                .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
                .collect();
            return Ok((verts, faces));
        }
    }
    let head = &bytes[..bytes.len().min(512)];
    let ascii = String::from_utf8_lossy(head);
    if !ascii.trim_start().starts_with("solid") || bytes.contains(&0) {
        return Err(bad(
            path,
            match count {
                Some(n) => format!(
                    "not a valid STL: as binary STL its header declares {n} triangles, which need {} bytes, but the file has {} bytes; it is not ASCII STL (`solid …`) either",
                    84 + 50 * n,
                    bytes.len()
                ),
                None => format!(
                    "not a valid STL: {} bytes is shorter than a binary STL header (84 bytes) and the file is not ASCII STL (`solid …`)",
                    bytes.len()
                ),
            },
        ));
    }
    let m = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| {
        bad(
            path,
            format!("not a valid ASCII STL (expected `solid`, then `facet normal x y z`, `outer loop`, three `vertex x y z`, `endloop`, `endfacet` per triangle, `endsolid`): {}", plain_io(&e)),
        )
    })?;
    Ok((
        m.vertices
            .iter()
            .map(|v| Vec3::new(v[0], v[1], v[2]))
            .collect(),
        m.faces.iter().map(|f| f.vertices).collect(),
    ))
}

/// An I/O error from a parser in plain words: "failed to fill whole buffer" means the file
/// ended early.
fn plain_io(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::UnexpectedEof => "the file ends in the middle of a record".into(),
        std::io::ErrorKind::InvalidData => {
            let m = e.to_string();
            if m.len() > 120 {
                "malformed data".into()
            } else {
                m
            }
        }
        _ => e.to_string(),
    }
}

/// OBJ faces need ≥ 3 vertices (`tobj` would silently drop or degenerate shorter ones), and
/// every `v/vt/vn` index of a face, line (`l`) or point (`p`) element must name an element
/// declared before it (1…n, or −n…−1 counted back): `tobj` overflows on wild indices in any
/// of them (found by fuzzing, faces first, then `l 2/-333`).
fn check_obj_faces(path: &Path, bytes: &[u8]) -> Result<()> {
    let text =
        std::str::from_utf8(bytes).map_err(|_| bad(path, "not a valid OBJ: not UTF-8 text"))?;
    let mut counts = [0i64; 3]; // v, vt, vn declared so far
    for (ln, line) in text.lines().enumerate() {
        let mut tok = line.split_whitespace();
        match tok.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some(kind @ ("f" | "l" | "p")) => {
                let what = match kind {
                    "f" => "face",
                    "l" => "line element",
                    _ => "point element",
                };
                let verts: Vec<&str> = tok.collect();
                if kind == "f" && verts.len() < 3 {
                    return Err(bad(
                        path,
                        format!(
                            "line {}: a face needs at least 3 vertices, this one has {}",
                            ln + 1,
                            verts.len()
                        ),
                    ));
                }
                for v in verts {
                    for (k, part) in v.split('/').enumerate().take(3) {
                        if part.is_empty() && k > 0 {
                            continue; // `1//3`: no texture coordinate
                        }
                        let ok = part
                            .parse::<i64>()
                            .is_ok_and(|i| i != 0 && i.abs() <= counts[k]);
                        if !ok {
                            return Err(bad(
                                path,
                                format!(
                                    "line {}: {what} vertex `{}` refers to a {} that is not declared before it",
                                    ln + 1,
                                    v.escape_debug(),
                                    ["vertex", "texture coordinate", "normal"][k]
                                ),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Load a mesh as triangles; refuses empty meshes and non-finite coordinates.
pub fn load_mesh(path: &Path) -> Result<Triangles> {
    let bytes = read_input(path)?;
    mesh_from_bytes(path, &bytes)
}

/// [`load_mesh`] on bytes already read (`path` names the format by extension and the file in
/// messages); the entry point of the fuzz targets.
pub fn mesh_from_bytes(path: &Path, bytes: &[u8]) -> Result<Triangles> {
    let (verts, faces): (Vec<Vec3>, Vec<[usize; 3]>) = match ext(path).as_str() {
        "stl" => read_stl(path, bytes)?,
        "obj" => {
            check_obj_faces(path, bytes)?;
            let opts = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(&bytes), &opts, |_| {
                Err(tobj::LoadError::OpenFileFailed)
            })
            .map_err(|e| bad(path, format!("not a valid OBJ: {}", obj_error(&e))))?;
            let mut verts = Vec::new();
            let mut faces = Vec::new();
            for m in models {
                let base = verts.len();
                let p = &m.mesh.positions;
                verts.extend(p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])));
                faces.extend(m.mesh.indices.chunks_exact(3).map(|c| {
                    [
                        base + c[0] as usize,
                        base + c[1] as usize,
                        base + c[2] as usize,
                    ]
                }));
            }
            (verts, faces)
        }
        "ply" => {
            let (v, f) = read_ply(path, bytes)?;
            if f.is_empty() {
                return Err(bad(
                    path,
                    "PLY has no faces: use `points =` for a point cloud",
                ));
            }
            (v, f)
        }
        e => {
            return Err(bad(
                path,
                format!("unknown mesh extension `.{e}` (use .stl, .obj or .ply)"),
            ))
        }
    };
    check_finite(path, &verts)?;
    let mut tris = Vec::with_capacity(faces.len());
    for (k, f) in faces.iter().enumerate() {
        if f.iter().any(|&i| i >= verts.len()) {
            return Err(bad(path, format!("face {k} refers to a missing vertex")));
        }
        tris.push([verts[f[0]], verts[f[1]], verts[f[2]]]);
    }
    if tris.is_empty() {
        return Err(bad(path, "mesh has no triangles"));
    }
    Ok(tris)
}

/// `tobj`'s error in plain words.
fn obj_error(e: &tobj::LoadError) -> &'static str {
    use tobj::LoadError as L;
    match e {
        L::OpenFileFailed | L::ReadError => "the file could not be read",
        L::UnrecognizedCharacter => "a line starts with an unknown keyword",
        L::PositionParseError => "a `v` line does not have three numbers",
        L::NormalParseError => "a `vn` line does not have three numbers",
        L::TexcoordParseError => "a `vt` line has bad numbers",
        L::FaceParseError => "an `f` line is malformed",
        L::FaceVertexOutOfBounds | L::FaceTexCoordOutOfBounds | L::FaceNormalOutOfBounds => {
            "a face refers to a vertex that does not exist"
        }
        L::FaceColorOutOfBounds => "a face refers to a color that does not exist",
        L::MaterialParseError | L::InvalidLoadOptionConfig => "the file is malformed",
        _ => "the file is malformed",
    }
}

/// Load a ready point cloud (PLY vertices or XYZ text), used as is.
pub fn load_points(path: &Path) -> Result<Vec<Vec3>> {
    let bytes = read_input(path)?;
    points_from_bytes(path, &bytes)
}

/// [`load_points`] on bytes already read; the entry point of the fuzz targets.
pub fn points_from_bytes(path: &Path, bytes: &[u8]) -> Result<Vec<Vec3>> {
    let pts = match ext(path).as_str() {
        "ply" => read_ply(path, bytes)?.0,
        "xyz" | "txt" => {
            let text = std::str::from_utf8(bytes).map_err(|_| bad(path, "not UTF-8 text"))?;
            let mut pts = Vec::new();
            for (ln, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                let v: Vec<f32> = line
                    .split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|t| !t.is_empty())
                    .take(3)
                    .map(|t| t.parse::<f32>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| bad(path, format!("line {}: expected `x y z` numbers", ln + 1)))?;
                if v.len() < 3 {
                    return Err(bad(path, format!("line {}: expected `x y z`", ln + 1)));
                }
                pts.push(Vec3::new(v[0], v[1], v[2]));
            }
            pts
        }
        e => {
            return Err(bad(
                path,
                format!("unknown point-cloud extension `.{e}` (use .ply or .xyz)"),
            ))
        }
    };
    check_finite(path, &pts)?;
    if pts.is_empty() {
        return Err(bad(path, "point cloud is empty"));
    }
    Ok(pts)
}

/// Plain-words description of the PLY layout we read, for every PLY error.
const PLY_HELP: &str =
    "expected a `ply` header with `format ascii 1.0` (or binary_little_endian / \
binary_big_endian), `element vertex N` with float properties x, y, z, optionally `element face M` \
with `property list uchar int vertex_indices`, then `end_header` and exactly that data";

/// The length of a PLY header as `ply-rs` reads it: lines up to `\n` (`read_line`), until one
/// that is `end_header`, then optional spaces or tabs and one optional line break (its grammar's
/// `line` rule); `None` when no line is. `end_header` inside a line does not end the header
/// (found by fuzzing: the parser then reads the data as header lines, and panics on a long
/// number there).
fn ply_header_end(bytes: &[u8]) -> Option<usize> {
    let mut at = 0;
    for line in bytes.split_inclusive(|&b| b == b'\n') {
        at += line.len();
        if let Some(rest) = line.strip_prefix(b"end_header") {
            let k = rest
                .iter()
                .take_while(|&&b| b == b' ' || b == b'\t')
                .count();
            if matches!(&rest[k..], b"" | b"\n" | b"\r\n" | b"\r") {
                return Some(at);
            }
        }
    }
    None
}

/// Checks the PLY header before `ply-rs` sees it: the magic, and element counts that the file's
/// size can hold (each element takes at least one byte per property in binary and two in ASCII),
/// so a 200-byte file cannot declare 4·10⁹ vertices and make the parser allocate for them.
fn check_ply_header(path: &Path, bytes: &[u8]) -> Result<()> {
    if !bytes.starts_with(b"ply") {
        return Err(bad(
            path,
            format!("not a valid PLY: the file does not start with `ply` ({PLY_HELP})"),
        ));
    }
    let end = ply_header_end(bytes).ok_or_else(|| {
        bad(
            path,
            format!("not a valid PLY: no `end_header` line ({PLY_HELP})"),
        )
    })?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| {
        bad(
            path,
            format!("not a valid PLY: the header is not text ({PLY_HELP})"),
        )
    })?;
    // `ply-rs` unwraps every number of the header into a u64 (found by fuzzing): no digit run
    // may be longer than 19 digits.
    let mut run = 0;
    for c in header.chars() {
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        if run > 19 {
            return Err(bad(
                path,
                format!("not a valid PLY: a number in the header is too long ({PLY_HELP})"),
            ));
        }
    }
    let body = (bytes.len() - end) as f64;
    let ascii = header.contains("format ascii");
    let mut elements: Vec<(String, f64, f64)> = Vec::new(); // name, count, properties
    for (ln, line) in header.lines().enumerate() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first().copied() {
            Some("element") => {
                let n = t.get(2).and_then(|c| c.parse::<u64>().ok()).ok_or_else(|| {
                    bad(path, format!("not a valid PLY: header line {}: `element NAME COUNT` needs a whole count", ln + 1))
                })?;
                elements.push((t.get(1).unwrap_or(&"").to_string(), n as f64, 0.0));
            }
            Some("property") => {
                if let Some(e) = elements.last_mut() {
                    e.2 += 1.0;
                }
            }
            _ => {}
        }
    }
    let need: f64 = elements
        .iter()
        .map(|(_, n, p)| n * p.max(1.0) * if ascii { 2.0 } else { 1.0 })
        .sum();
    if need > body {
        let (name, n, _) = elements
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .cloned()
            .unwrap_or_default();
        return Err(bad(
            path,
            format!(
                "not a valid PLY: the header declares {n} `{name}` elements, more than the {} bytes after the header can hold",
                body as u64
            ),
        ));
    }
    Ok(())
}

fn read_ply(path: &Path, bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[usize; 3]>)> {
    use ply_rs::ply::Property as P;
    check_ply_header(path, bytes)?;
    let parser = ply_rs::parser::Parser::<ply_rs::ply::DefaultElement>::new();
    let ply = parser
        .read_ply(&mut std::io::Cursor::new(bytes))
        .map_err(|e| {
            let what = if e.kind() == std::io::ErrorKind::UnexpectedEof {
                "the data ends before the counts in the header are read"
            } else {
                "the header or the data is malformed"
            };
            bad(path, format!("not a valid PLY: {what} ({PLY_HELP})"))
        })?;
    let num = |p: Option<&P>| -> Option<f32> {
        match p? {
            P::Float(v) => Some(*v),
            P::Double(v) => Some(*v as f32),
            P::Int(v) => Some(*v as f32),
            P::UInt(v) => Some(*v as f32),
            P::Short(v) => Some(*v as f32),
            P::UShort(v) => Some(*v as f32),
            P::Char(v) => Some(*v as f32),
            P::UChar(v) => Some(*v as f32),
            _ => None,
        }
    };
    let mut verts = Vec::new();
    for (i, e) in ply
        .payload
        .get("vertex")
        .map(|v| v.as_slice())
        .unwrap_or(&[])
        .iter()
        .enumerate()
    {
        match (num(e.get("x")), num(e.get("y")), num(e.get("z"))) {
            (Some(x), Some(y), Some(z)) => verts.push(Vec3::new(x, y, z)),
            _ => return Err(bad(path, format!("vertex {i} lacks numeric x, y, z"))),
        }
    }
    let mut faces = Vec::new();
    for (k, e) in ply
        .payload
        .get("face")
        .map(|v| v.as_slice())
        .unwrap_or(&[])
        .iter()
        .enumerate()
    {
        let idx: Vec<i64> = match e.get("vertex_indices").or_else(|| e.get("vertex_index")) {
            Some(P::ListInt(v)) => v.iter().map(|&x| x as i64).collect(),
            Some(P::ListUInt(v)) => v.iter().map(|&x| x as i64).collect(),
            Some(P::ListUChar(v)) => v.iter().map(|&x| x as i64).collect(),
            Some(P::ListChar(v)) => v.iter().map(|&x| x as i64).collect(),
            Some(P::ListShort(v)) => v.iter().map(|&x| x as i64).collect(),
            Some(P::ListUShort(v)) => v.iter().map(|&x| x as i64).collect(),
            _ => return Err(bad(path, format!("face {k} lacks a vertex_indices list"))),
        };
        if idx.len() < 3 || idx.iter().any(|&i| i < 0 || i as usize >= verts.len()) {
            return Err(bad(
                path,
                format!("face {k} has fewer than 3 or out-of-range vertex indices"),
            ));
        }
        for t in 1..idx.len() - 1 {
            faces.push([idx[0] as usize, idx[t] as usize, idx[t + 1] as usize]);
        }
    }
    Ok((verts, faces))
}

#[cfg(test)]
mod tests {
    use super::ply_header_end;

    /// The header ends where `ply-rs` ends it: at a line that is `end_header` (spaces, tabs and
    /// one line break after it allowed), not at `end_header` inside a line.
    #[test]
    fn ply_header_ends_at_an_end_header_line() {
        let h = b"ply\nformat ascii 1.0\nend_header\n0 0 0\n";
        assert_eq!(ply_header_end(h), Some(32));
        assert_eq!(ply_header_end(b"ply\nend_header \t\r\n1"), Some(18));
        assert_eq!(ply_header_end(b"ply\nend_header"), Some(14));
        assert_eq!(ply_header_end(b"ply\nend_header\r"), Some(15));
        for no in [
            &b"ply\nproperty list uchar int vertex_indices0end_header\n1\n"[..],
            b"ply\nend_headerx\n",
            b"ply\nend_header\r \n",
            b"ply\n end_header\n",
        ] {
            assert_eq!(ply_header_end(no), None, "{}", String::from_utf8_lossy(no));
        }
    }
}
