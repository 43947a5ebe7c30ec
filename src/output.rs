//! Outputs (contract §2, §3): which paths a command may write, safe default names, the one
//! atomic writer ([`write_atomic_with`]) and the registry of live temporary files that a
//! SIGINT/SIGTERM removes before the process exits.
//!
//! Every command that writes calls [`check_output`] on each output **before** its computation,
//! so a refused `-o` costs nothing; [`write_atomic_with`] checks again at write time (the path
//! may have changed meanwhile) and creates the temporary file exclusively.
//!
//! Folders: only the default `out/` is created ([`default_dir`]); the folder of an explicit
//! `-o` must exist (exit 2 naming it), so a typo never makes a tree of folders, as root least of
//! all. I/O failures while writing are exit 1.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Error, Result};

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

/// Remove every live temporary file (before an early exit: a closed stdout, a signal).
pub fn remove_live_temporaries() {
    let l = LIVE.lock().unwrap_or_else(|e| e.into_inner());
    for p in l.iter() {
        let _ = std::fs::remove_file(p);
    }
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
            remove_live_temporaries();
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
/// inode, so a hard link or another spelling of the path is caught too), or whose folder does
/// not exist. A path that does not exist yet in an existing folder is fine. A folder that is not
/// one (`-o afile/run.csv`) or cannot be looked at is an I/O failure: exit 1.
pub fn check_output(path: &Path, inputs: &[&Path]) -> Result<()> {
    let shown = crate::term::shown(&path).to_string();
    if path.file_name().is_none() {
        return Err(Error::input(format!(
            "output {shown}: not a file name (ends in `..` or `/`)"
        )));
    }
    check_parent(path)?;
    let m = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::write(path, e)),
    };
    if !m.file_type().is_file() {
        return Err(Error::input(format!(
            "output {shown}: is {}; refused (outputs are regular files, replaced by rename)",
            kind(&m)
        )));
    }
    use std::os::unix::fs::MetadataExt;
    // Every file this command has read (through the input door) is an input too.
    if let Some(inp) = crate::input::read_as(&m) {
        return Err(Error::input(format!(
            "output {shown}: is the same file as the input {}; refused (it would be overwritten)",
            crate::term::shown(&inp)
        )));
    }
    for inp in inputs {
        if let Ok(i) = std::fs::metadata(inp) {
            if i.dev() == m.dev() && i.ino() == m.ino() {
                return Err(Error::input(format!(
                    "output {shown}: is the same file as the input {}; refused (it would be overwritten)",
                    crate::term::shown(&inp)
                )));
            }
        }
    }
    Ok(())
}

/// The folder an output goes to (`.` for a bare file name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The folder of `path` must exist (exit 2 naming it: bad usage) and be a folder (else exit 1);
/// only the default `out/` may be missing, since the writer makes it.
fn check_parent(path: &Path) -> Result<()> {
    let dir = parent_of(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && dir == Path::new(DEFAULT_DIR) => {
            Ok(())
        }
        Ok(_) => Err(Error::runtime(format!(
            "output {}: cannot write: {} is not a folder",
            crate::term::shown(&path),
            crate::term::shown(&dir)
        ))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Error::input(format!(
            "output {}: the folder {} does not exist (create it first; only the default out/ is \
             made)",
            crate::term::shown(&path),
            crate::term::shown(&dir)
        ))),
        Err(e) => Err(Error::write(path, e)),
    }
}

/// Make `dir` if it is missing (one level: its own folder must exist, as for a file output).
/// For the default `out/`, and for a folder that an explicit `-o` names as the output itself
/// (`export --format c|npy -o DIR`, a group build's `-o DIR`).
pub fn output_dir(dir: &Path) -> Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    // Something that is not a folder already has the name (a file, FIFO, device, dangling or
    // looping symlink): bad usage, named, before anything is written.
    if let Ok(m) = std::fs::symlink_metadata(dir) {
        let what = if m.is_file() { "a file" } else { kind(&m) };
        return Err(Error::input(format!(
            "output folder {}: is {what}, not a folder",
            crate::term::shown(dir)
        )));
    }
    check_parent(dir)?;
    match std::fs::create_dir(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => Ok(()),
        Err(e) => Err(Error::write(dir, e)),
    }
}

/// The default output folder `out/` (contract §3), the one folder made without being asked
/// (by [`write_atomic_with`], just before writing, so a refusal leaves nothing behind), also
/// for an explicit `-o out/NAME`.
pub const DEFAULT_DIR: &str = "out";

/// [`check_output`] for an output in a folder that this command may make ([`output_dir`]): the
/// default `out/`, or a folder `-o`. While that folder is missing only its own folder is checked.
pub fn check_output_in_new_dir(path: &Path, inputs: &[&Path]) -> Result<()> {
    let dir = parent_of(path);
    if dir.is_dir() {
        check_output(path, inputs)
    } else {
        check_parent(&dir)
    }
}

/// The mode of a file that a plain `File::create` would make: 0666 less the process umask, read
/// from `/proc/self/status` (calling `umask(2)` to read it would race with other threads).
fn create_mode() -> u32 {
    let umask = crate::input::read_system("/proc/self/status")
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Umask:"))
                .and_then(|v| u32::from_str_radix(v.trim(), 8).ok())
        })
        .unwrap_or(0o022);
    0o666 & !umask
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename.
/// A crash never leaves a half-written file under the final name (contract §2).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |f| {
        use std::io::Write;
        f.write_all(bytes)
    })
}

/// Test hook: milliseconds to wait after creating the temporary file (at most 60 s).
pub const SLOW_WRITE_ENV: &str = "CONFMAP_TEST_SLOW_WRITE_MS";

/// [`SLOW_WRITE_ENV`]: 0 to 60 000 ms, strictly (see [`crate::env`]).
pub fn slow_write_from_env() -> Result<Option<u64>> {
    crate::env::whole(SLOW_WRITE_ENV, 0, 60_000)
}

/// Like [`write_atomic`], with a writer callback for large or streamed outputs.
///
/// The temporary file comes from `tempfile` (`O_CREAT|O_EXCL`, random name, mode 0600, never
/// follows a symlink), is registered for removal on SIGINT/SIGTERM and removed on failure. It is
/// private while written; just before the rename it gets the mode of a plain `File::create`
/// (0666 less the umask), so results on a shared file system are readable as any file is. The
/// final path is checked again here ([`check_output`]: no folder, device, FIFO or symlink, an
/// existing folder), and every error names it, never the temporary file.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    use std::io::Write;
    let tmp = temp_beside(path)?;
    let tmp_path = tmp.path().to_path_buf();
    let result = (|| -> std::io::Result<()> {
        // Test hook: hold the temporary file open a while, so a test can signal the process
        // while the file exists (tests/hostile_output.rs).
        if let Ok(Some(ms)) = slow_write_from_env() {
            std::thread::sleep(std::time::Duration::from_millis(ms));
        }
        let mut w = std::io::BufWriter::new(tmp.as_file().try_clone()?);
        fill(&mut w)?;
        w.flush()?;
        finish_temp(&tmp)
    })();
    let done = match result {
        // Dropping `tmp` removes the temporary file.
        Err(e) => Err(Error::write(path, e)),
        Ok(()) => tmp
            .persist(path)
            .map(|_| ())
            .map_err(|e| Error::write(path, e.error)),
    };
    unregister(&tmp_path);
    done
}

/// The checked final path's temporary file in the same folder (private, 0600, until
/// [`finish_temp`]), registered for removal on SIGINT/SIGTERM; only the default `out/` is made.
fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile> {
    check_output(path, &[])?;
    let dir = parent_of(path);
    if dir == Path::new(DEFAULT_DIR) {
        output_dir(&dir)?;
    }
    let name = path
        .file_name()
        .ok_or_else(|| Error::input(format!("{}: not a file name", crate::term::shown(&path))))?;
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.to_string_lossy()))
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(|e| Error::write(path, without_temp_name(e)))?;
    register(tmp.path());
    Ok(tmp)
}

/// tempfile's errors carry the temporary file's random name; a message names only the final
/// path (the same text every run, and nothing a user never asked for), so keep the OS error.
fn without_temp_name(e: std::io::Error) -> std::io::Error {
    if let Some(code) = e.raw_os_error() {
        return std::io::Error::from_raw_os_error(code);
    }
    // tempfile's wrapper prints `{os error} at path "{temporary file}"`.
    let text = e.to_string();
    let text = text.split(" at path ").next().unwrap_or(&text).to_string();
    std::io::Error::new(e.kind(), text)
}

/// Flush a finished temporary file to disk and give it the mode a plain create would.
fn finish_temp(tmp: &tempfile::NamedTempFile) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    tmp.as_file().sync_all()?;
    tmp.as_file()
        .set_permissions(std::fs::Permissions::from_mode(create_mode()))
}

/// Write several files as a set: each to a temporary file beside its final name first, then
/// all renamed. A failure before the renames leaves none of them; the renames themselves are
/// each atomic, so a reader sees every file either old or complete.
pub fn write_atomic_set(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    use std::io::Write;
    let mut staged: Vec<(&PathBuf, tempfile::NamedTempFile)> = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        let tmp = match temp_beside(path) {
            Ok(t) => t,
            Err(e) => {
                for (_, t) in &staged {
                    unregister(t.path());
                }
                return Err(e);
            }
        };
        let r = tmp
            .as_file()
            .write_all(bytes)
            .and_then(|_| finish_temp(&tmp));
        staged.push((path, tmp));
        if let Err(e) = r {
            for (_, t) in &staged {
                unregister(t.path());
            }
            return Err(Error::write(path, e));
        }
    }
    let mut result = Ok(());
    for (path, tmp) in staged {
        let tmp_path = tmp.path().to_path_buf();
        if result.is_ok() {
            result = tmp
                .persist(path)
                .map(|_| ())
                .map_err(|e| Error::write(path, e.error));
        }
        unregister(&tmp_path);
    }
    result
}

/// Refuse the same output twice in one command (e.g. `drive -o X --plot X`).
pub fn check_distinct(outputs: &[&Path]) -> Result<()> {
    for (i, a) in outputs.iter().enumerate() {
        for b in &outputs[..i] {
            if a == b {
                return Err(Error::input(format!(
                    "output {}: named twice",
                    crate::term::shown(&a)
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
