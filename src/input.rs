//! The one door for input files (contract §1 *Resources*, issue 25): every file the program
//! reads — scene, mesh, point cloud, URDF, SRDF, `package://` target, `.cspace`, scenario, path
//! CSV — is opened here, and nowhere else (`clippy.toml` forbids `std::fs::read*` and
//! `File::open` outside this module). The rules, once for every kind:
//!
//! - a **regular file** only, decided from metadata before opening (a FIFO would block, a
//!   device like `/dev/zero` streams forever, a folder is no input);
//! - a **size cap per kind** ([`Kind::max_bytes`]), and the parse's memory checked against the
//!   budget before a byte is read;
//! - **bounded reads**: never more than the size that was checked, even if the file grows;
//! - errors name the file (escaped: [`crate::term::shown`]) and what it was read as.
//!
//! Paths named inside an input (a scene's `mesh =`, a URDF's `package://`) are confined to their
//! root by [`confined`].

use std::fs::{File, Metadata};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use crate::error::{Error, Result};
use crate::resources::{check_memory, estimate, human};
use crate::term::shown;

/// What an input file is read as: its size cap and how much memory parsing a byte of it takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A scene TOML (contract §1).
    Scene,
    /// An End Damping scenario TOML.
    Scenario,
    /// A mesh or point cloud (STL, OBJ, PLY, XYZ).
    Mesh,
    /// A URDF robot description.
    Urdf,
    /// A MoveIt SRDF (its `disable_collisions`).
    Srdf,
    /// A `.cspace` file (its size is checked against the header, not capped here).
    CSpace,
    /// A path CSV (`t_s,<axis names…>`).
    PathCsv,
}

impl Kind {
    /// Largest file accepted [bytes]. Real files are far smaller: the caps only stop a wrong
    /// or hostile path before it costs memory or time.
    pub fn max_bytes(self) -> u64 {
        match self {
            Kind::Scene | Kind::Scenario => 16 << 20,
            Kind::Mesh => 4 << 30,
            Kind::Urdf | Kind::Srdf => 64 << 20,
            Kind::CSpace => u64::MAX,
            Kind::PathCsv => 256 << 20,
        }
    }

    /// Memory a parse takes per byte of the file (a bound, for the budget check).
    fn per_byte(self) -> f64 {
        match self {
            Kind::Mesh => crate::scene::bounds::BYTES_PER_FILE_BYTE,
            Kind::CSpace => 1.0,
            // Text parsed into a tree (TOML, XML) or rows of numbers.
            _ => 64.0,
        }
    }

    /// The kind in words, for messages.
    pub fn what(self) -> &'static str {
        match self {
            Kind::Scene => "scene",
            Kind::Scenario => "scenario",
            Kind::Mesh => "mesh or point cloud",
            Kind::Urdf => "URDF",
            Kind::Srdf => "SRDF",
            Kind::CSpace => ".cspace",
            Kind::PathCsv => "path CSV",
        }
    }
}

/// Metadata of `path` if it is a regular file; else the reason, naming the path.
fn regular(path: &Path, kind: Kind) -> Result<Metadata> {
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if meta.is_file() {
        return Ok(meta);
    }
    let is = if meta.is_dir() {
        "a directory"
    } else {
        "a device, FIFO or socket"
    };
    Err(Error::input(format!(
        "{}: is {is}, not a regular file (a {} input must be a regular file)",
        shown(path),
        kind.what()
    )))
}

/// Files read so far (device, inode, path), when [`track_reads`] is on: the output door
/// ([`crate::output::check_output`]) refuses to replace any of them.
static READ: Mutex<Vec<(u64, u64, PathBuf)>> = Mutex::new(Vec::new());
static TRACK: AtomicBool = AtomicBool::new(false);

/// Remember every file read from now on, so no output of this process replaces one (the
/// command line turns this on; a library caller may well rewrite a file it read).
pub fn track_reads(on: bool) {
    TRACK.store(on, Ordering::Relaxed);
}

/// The path by which this process read the file with `meta`'s identity (same device and
/// inode: another spelling or a hard link is the same file), if it did.
pub fn read_as(meta: &Metadata) -> Option<PathBuf> {
    use std::os::unix::fs::MetadataExt;
    let l = READ.lock().unwrap_or_else(|e| e.into_inner());
    l.iter()
        .find(|(d, i, _)| *d == meta.dev() && *i == meta.ino())
        .map(|(_, _, p)| p.clone())
}

/// Open `path` for reading as `kind`: a regular file within the kind's size cap. Returns the
/// file and the size that was checked; read no more than that (see [`read`]).
pub fn open(path: &Path, kind: Kind) -> Result<(File, u64)> {
    let size = regular(path, kind)?.len();
    if size > kind.max_bytes() {
        return Err(Error::input(format!(
            "{}: is {} large, more than the {} accepted for a {} file",
            shown(path),
            human(size),
            human(kind.max_bytes()),
            kind.what()
        )));
    }
    #[allow(clippy::disallowed_methods)] // the door itself
    let f = File::open(path).map_err(|e| Error::read(path, e))?;
    if TRACK.load(Ordering::Relaxed) {
        use std::os::unix::fs::MetadataExt;
        if let Ok(m) = f.metadata() {
            let mut l = READ.lock().unwrap_or_else(|e| e.into_inner());
            l.push((m.dev(), m.ino(), path.to_path_buf()));
        }
    }
    Ok((f, size))
}

/// Read `path` whole as `kind`: [`open`]'s checks, the parse's memory against the budget, then
/// at most the size seen (`take`: a file that grows while read cannot pass what was checked).
/// An empty file is refused.
pub fn read(path: &Path, kind: Kind) -> Result<Vec<u8>> {
    use std::io::Read;
    let (f, size) = open(path, kind)?;
    check_memory(
        &format!(
            "{}: parsing this {} {} file",
            shown(path),
            human(size),
            kind.what()
        ),
        estimate(size, kind.per_byte(), 0),
    )?;
    let mut bytes = Vec::with_capacity(size as usize);
    f.take(size)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::read(path, e))?;
    if bytes.is_empty() {
        return Err(Error::input(format!(
            "{}: the {} file is empty",
            shown(path),
            kind.what()
        )));
    }
    Ok(bytes)
}

/// [`read`] for text kinds: UTF-8, or an error naming the first bad byte.
pub fn read_text(path: &Path, kind: Kind) -> Result<String> {
    String::from_utf8(read(path, kind)?).map_err(|e| {
        Error::input(format!(
            "{}: not UTF-8 text (byte {})",
            shown(path),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// A small system file (`/proc/meminfo`, `/proc/self/status`, cgroup limits): at most 1 MiB,
/// `None` when it cannot be read. These are not user input, but go through the door too.
pub fn read_system(path: &str) -> Option<String> {
    use std::io::Read;
    #[allow(clippy::disallowed_methods)] // the door itself
    let f = File::open(path).ok()?;
    let mut s = String::new();
    f.take(1 << 20).read_to_string(&mut s).ok()?;
    Some(s)
}

/// `rel` (a path named inside an input) joined to `root`, refused when it would leave `root`:
/// an absolute path, or one whose `..` climb above `root`, decided on the spelling (no file is
/// touched), so `package://p/../../x.stl` cannot reach outside package `p`. `field` names where
/// the path came from, for the message.
pub fn confined(root: &Path, rel: &str, field: &str) -> Result<PathBuf> {
    let p = Path::new(rel);
    let mut depth = 0usize;
    for c in p.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir if depth > 0 => depth -= 1,
            Component::ParentDir | Component::RootDir | Component::Prefix(_) => {
                return Err(Error::input(format!(
                    "{field}: `{}` leaves its folder {} (an absolute path or `..` above it); \
                     refused",
                    crate::term::esc(rel),
                    shown(root)
                )));
            }
        }
    }
    Ok(root.join(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_is_not_a_regular_file_within_its_cap() {
        let d = std::env::temp_dir().join(format!("confmap-input-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let e = read(&d, Kind::Urdf).unwrap_err().to_string();
        assert!(e.contains("is a directory") && e.contains("URDF"), "{e}");
        let e = read(Path::new("/dev/zero"), Kind::PathCsv)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
        let f = d.join("empty.csv");
        std::fs::write(&f, b"").unwrap();
        let e = read(&f, Kind::PathCsv).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        // Over the cap: a sparse file, so nothing is written.
        let big = d.join("big.toml");
        let h = std::fs::File::create(&big).unwrap();
        h.set_len(Kind::Scene.max_bytes() + 1).unwrap();
        let e = read(&big, Kind::Scene).unwrap_err().to_string();
        assert!(e.contains("more than the 16.0 MiB"), "{e}");
        let bad = d.join("bad\nerror: fake.toml");
        let e = read(&bad, Kind::Scene).unwrap_err().to_string();
        assert!(!e.contains('\n'), "a newline in a path is escaped: {e}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn confines_relative_paths() {
        let r = Path::new("/pkg/p");
        assert_eq!(
            confined(r, "meshes/../meshes/a.stl", "mesh").unwrap(),
            r.join("meshes/../meshes/a.stl")
        );
        for bad in ["../x.stl", "a/../../x.stl", "/etc/passwd", "./../x"] {
            let e = confined(r, bad, "`mesh`").unwrap_err().to_string();
            assert!(e.contains("leaves its folder"), "{bad}: {e}");
        }
    }
}
