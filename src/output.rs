//! Output paths (contract §2): which paths a command may write, safe default names, and the
//! registry of live temporary files that a SIGINT/SIGTERM removes before the process exits.
//!
//! Every command that writes calls [`check_output`] on each output **before** its computation,
//! so a refused `-o` costs nothing; [`crate::error::write_atomic_with`] checks again at write
//! time (the path may have changed meanwhile) and creates the temporary file exclusively.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Error, Result};
use crate::term::esc;

/// Temporary files being written now; removed by the signal handler.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Remember a temporary file so a signal removes it.
pub(crate) fn register(p: &Path) {
    LIVE.lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(p.to_path_buf());
}

/// Forget a temporary file (persisted or removed).
pub(crate) fn unregister(p: &Path) {
    let mut l = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    l.retain(|x| x != p);
}

/// Install the SIGINT/SIGTERM handler of the binary: a thread waits for the signal, removes the
/// live temporary files and exits with 128 + signal (130, 143). A thread, not the handler
/// itself, does the work, since taking a lock is not async-signal-safe. Call once, from `main`.
pub fn install_signal_cleanup() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return; // no handler: the default action still kills; only the cleanup is lost
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            let l = LIVE.lock().unwrap_or_else(|e| e.into_inner());
            for p in l.iter() {
                let _ = std::fs::remove_file(p);
            }
            std::process::exit(128 + sig);
        }
    });
}

/// What kind of thing `m` is, for messages about refused outputs.
fn kind(m: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = m.file_type();
    if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Refuse (exit 2) an output path that names a folder, a device, a FIFO, a socket or a symbolic
/// link, that has no file name, or that is the same file as one of `inputs` (same device and
/// inode, so a hard link or another spelling of the path is caught too). A path that does not
/// exist yet is fine: its folder is created at write time.
pub fn check_output(path: &Path, inputs: &[&Path]) -> Result<()> {
    let shown = esc(&path.display().to_string()).into_owned();
    if path.file_name().is_none() {
        return Err(Error::input(format!(
            "output {shown}: not a file name (ends in `..` or `/`)"
        )));
    }
    let m = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::input(format!("output {shown}: {e}"))),
    };
    if !m.file_type().is_file() {
        return Err(Error::input(format!(
            "output {shown}: is {}; refused (outputs are regular files, replaced by rename)",
            kind(&m)
        )));
    }
    use std::os::unix::fs::MetadataExt;
    for inp in inputs {
        if let Ok(i) = std::fs::metadata(inp) {
            if i.dev() == m.dev() && i.ino() == m.ino() {
                return Err(Error::input(format!(
                    "output {shown}: is the same file as the input {}; refused (it would be overwritten)",
                    esc(&inp.display().to_string())
                )));
            }
        }
    }
    Ok(())
}

/// Refuse the same output twice in one command (e.g. `drive -o X --plot X`).
pub fn check_distinct(outputs: &[&Path]) -> Result<()> {
    for (i, a) in outputs.iter().enumerate() {
        for b in &outputs[..i] {
            if a == b {
                return Err(Error::input(format!(
                    "output {}: named twice",
                    esc(&a.display().to_string())
                )));
            }
        }
    }
    Ok(())
}

/// A file name stem made from a name found in a file (scene, group): only `[A-Za-z0-9._-]`
/// survive, others become `_`, leading dots are dropped (no `..`, no hidden file) and the length
/// is capped, so a path built from it can never leave its folder (defence in depth: the scene
/// loader validates names too, contract §1).
pub fn safe_stem(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    while s.starts_with('.') {
        s.remove(0);
    }
    s.truncate(200);
    if s.is_empty() {
        s.push_str("unnamed");
    }
    s
}

/// `dir/<safe stem>.<ext>`: the default output of a scene or group (contract §3: `out/<name>`).
pub fn default_path(dir: &Path, name: &str, ext: &str) -> PathBuf {
    dir.join(format!("{}.{ext}", safe_stem(name)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_never_leave_the_folder() {
        for n in [
            "../../x/evil",
            "..",
            ".",
            "a/b",
            "\u{1b}[31m\n",
            "",
            "/etc/passwd",
        ] {
            let p = default_path(Path::new("out"), n, "cspace");
            assert_eq!(p.parent(), Some(Path::new("out")), "{n:?} → {p:?}");
            let f = p.file_name().unwrap().to_str().unwrap();
            assert!(!f.starts_with('.'), "{f}");
            assert!(f.chars().all(|c| c.is_ascii_graphic()), "{f}");
        }
        assert_eq!(safe_stem("double-turret"), "double-turret");
    }
}
