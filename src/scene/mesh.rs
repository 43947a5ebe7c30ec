//! Mesh and point-cloud loaders: STL (binary and ASCII, `stl_io`), OBJ (`tobj`), PLY
//! (`ply-rs`), XYZ (one `x y z` per line). Errors name the file and what is wrong.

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
    Error::input(format!("{}: {m}", path.display()))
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

/// Load a mesh as triangles; refuses empty meshes and non-finite coordinates.
pub fn load_mesh(path: &Path) -> Result<Triangles> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let (verts, faces): (Vec<Vec3>, Vec<[usize; 3]>) = match ext(path).as_str() {
        "stl" => {
            let m = stl_io::read_stl(&mut std::io::Cursor::new(&bytes))
                .map_err(|e| bad(path, format!("not a valid STL: {e}")))?;
            (
                m.vertices
                    .iter()
                    .map(|v| Vec3::new(v[0], v[1], v[2]))
                    .collect(),
                m.faces.iter().map(|f| f.vertices).collect(),
            )
        }
        "obj" => {
            let opts = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(&bytes), &opts, |_| {
                Err(tobj::LoadError::OpenFileFailed)
            })
            .map_err(|e| bad(path, format!("not a valid OBJ: {e}")))?;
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
            let (v, f) = read_ply(path, &bytes)?;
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

/// Load a ready point cloud (PLY vertices or XYZ text), used as is.
pub fn load_points(path: &Path) -> Result<Vec<Vec3>> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let pts = match ext(path).as_str() {
        "ply" => read_ply(path, &bytes)?.0,
        "xyz" | "txt" => {
            let text = std::str::from_utf8(&bytes).map_err(|_| bad(path, "not UTF-8 text"))?;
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

fn read_ply(path: &Path, bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[usize; 3]>)> {
    use ply_rs::ply::Property as P;
    let parser = ply_rs::parser::Parser::<ply_rs::ply::DefaultElement>::new();
    let ply = parser
        .read_ply(&mut std::io::Cursor::new(bytes))
        .map_err(|e| bad(path, format!("not a valid PLY: {e}")))?;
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
