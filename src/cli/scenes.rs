//! `confmap scenes [--extract DIR] [--json]`: the scenes bundled in the binary (the whole
//! `meshes/` folder of the source tree, see `build.rs`), and [`resolve`], which lets every
//! command that takes a scene (`build`, `scene`, `verify`, `bench`) run a bundled scene's path
//! from any folder: a path that exists is used as it is; a missing path that names a bundled
//! scene (`meshes/double_turret/scene.toml`) is read from the bundle, unpacked into a private
//! temporary folder for the command's lifetime (meshes are found relative to the scene file).

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::error::{Error, Result};

mod bundle {
    include!(concat!(env!("OUT_DIR"), "/bundle.rs"));
}

/// List or write out the bundled scenes.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Write the bundled `meshes/` folder (scenes and meshes) into DIR, as `DIR/meshes/…`
    /// (DIR is made if its own folder exists; files there are replaced).
    #[arg(long, value_name = "DIR")]
    pub extract: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Every bundled file: (path like `meshes/parts/gun.stl`, bytes).
pub fn files() -> &'static [(&'static str, &'static [u8])] {
    bundle::FILES
}

/// The bundled scene files (`meshes/**/*.toml`), in path order.
pub fn scene_paths() -> impl Iterator<Item = &'static str> {
    files()
        .iter()
        .map(|(p, _)| *p)
        .filter(|p| p.ends_with(".toml"))
}

/// The scene's own description: its first comment line (every generated scene starts with one).
fn description(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes)
        .lines()
        .next()
        .and_then(|l| l.strip_prefix('#'))
        .map_or(String::new(), |l| l.trim().to_string())
}

/// The bundled scene that `p` names (`meshes/…/x.toml`, `./meshes/…`), if any.
fn bundled_name(p: &Path) -> Option<&'static str> {
    let s = p.to_str()?;
    let s = s.trim_start_matches("./");
    scene_paths().find(|b| *b == s)
}

/// A scene path ready to load, and the temporary folder holding it when it came from the bundle.
pub struct Resolved {
    pub path: PathBuf,
    _dir: Option<tempfile::TempDir>,
}

/// `p` as it is when it exists (or names no bundled scene: loading then reports it missing);
/// else the bundled copy, unpacked privately, saying so on stderr.
pub fn resolve(p: &Path) -> Result<Resolved> {
    let plain = Resolved {
        path: p.to_path_buf(),
        _dir: None,
    };
    if p.exists() {
        return Ok(plain);
    }
    let Some(name) = bundled_name(p) else {
        return Ok(plain);
    };
    let dir = tempfile::Builder::new()
        .prefix("confmap-scenes.")
        .tempdir()
        .map_err(|e| Error::runtime(format!("bundled scene {name}: cannot unpack: {e}")))?;
    for (f, bytes) in files() {
        let dst = dir.path().join(f);
        if let Some(parent) = dst.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::write(&dst, e))?;
        }
        std::fs::write(&dst, bytes).map_err(|e| Error::write(&dst, e))?;
    }
    eprintln!(
        "note: {} is not in this folder; using the copy bundled in the binary (`confmap scenes`)",
        crate::term::shown(&p)
    );
    Ok(Resolved {
        path: dir.path().join(name),
        _dir: Some(dir),
    })
}

pub fn run(a: Args) -> Result<u8> {
    let default = crate::cli::build::DEFAULT_SCENE;
    if let Some(dir) = &a.extract {
        crate::output::output_dir(dir)?;
        for (f, bytes) in files() {
            let dst = dir.join(f);
            // Sub-folders of DIR are part of the output itself.
            if let Some(parent) = dst.parent() {
                std::fs::create_dir_all(parent).map_err(|e| Error::write(&dst, e))?;
            }
            crate::output::write_atomic(&dst, bytes)?;
        }
        let n = files().len();
        if a.json {
            crate::cli::emit_json(&json!({
                "extracted": n,
                "folder": dir.join("meshes").to_string_lossy(),
                "default": dir.join(default).to_string_lossy(),
            }));
        } else {
            crate::cli::outln!(
                "wrote {n} files into {}; the default scene is {}",
                crate::term::shown(&dir.join("meshes")).to_string(),
                crate::term::shown(&dir.join(default)).to_string()
            );
        }
        return Ok(0);
    }
    let list: Vec<(&str, String)> = files()
        .iter()
        .filter(|(p, _)| p.ends_with(".toml"))
        .map(|(p, b)| (*p, description(b)))
        .collect();
    if a.json {
        crate::cli::emit_json(&json!({
            "default": default,
            "scenes": list.iter().map(|(p, d)| json!({"path": p, "description": d}))
                .collect::<Vec<_>>(),
        }));
    } else {
        let w = list.iter().map(|(p, _)| p.len()).max().unwrap_or(0);
        for (p, d) in &list {
            let mark = if *p == default { " (default)" } else { "" };
            crate::cli::outln!("{p:<w$}  {d}{mark}");
        }
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_default_scene_is_bundled() {
        assert!(super::scene_paths().any(|p| p == crate::cli::build::DEFAULT_SCENE));
        assert_eq!(
            super::bundled_name(std::path::Path::new("./meshes/double_turret/scene.toml")),
            Some(crate::cli::build::DEFAULT_SCENE)
        );
        assert_eq!(
            super::bundled_name(std::path::Path::new("x/scene.toml")),
            None
        );
    }
}
