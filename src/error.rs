//! Typed errors. Every error says which file, field or value is wrong; the binary maps
//! [`Error::exit_code`] to the process exit status (contract §3: 1 runtime, 2 bad input).

use std::path::{Path, PathBuf};

/// What went wrong, and whose fault it is.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad usage or bad input (a scene, a `.cspace`, an argument): exit code 2.
    #[error("{0}")]
    Input(String),
    /// A failure while doing valid work (I/O on output, GPU lost, no path found): exit code 1.
    #[error("{0}")]
    Runtime(String),
}

/// Result alias used across the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Bad input: message should name the file/field/value.
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }
    /// Runtime failure.
    pub fn runtime(msg: impl Into<String>) -> Self {
        Error::Runtime(msg.into())
    }
    /// Reading an input file failed (missing, unreadable): bad input.
    pub fn read(path: &Path, e: std::io::Error) -> Self {
        Error::Input(format!("{}: cannot read: {e}", path.display()))
    }
    /// Writing an output failed: runtime.
    pub fn write(path: &Path, e: std::io::Error) -> Self {
        Error::Runtime(format!("{}: cannot write: {e}", path.display()))
    }
    /// Process exit code per contract §3.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) => 2,
            Error::Runtime(_) => 1,
        }
    }
    /// Prefix the message with context (keeps the kind).
    pub fn context(self, ctx: impl std::fmt::Display) -> Self {
        match self {
            Error::Input(m) => Error::Input(format!("{ctx}: {m}")),
            Error::Runtime(m) => Error::Runtime(format!("{ctx}: {m}")),
        }
    }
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

/// Like [`write_atomic`], with a writer callback for large or streamed outputs.
///
/// The temporary file comes from `tempfile` (`O_CREAT|O_EXCL`, random name, never follows a
/// symlink), is registered for removal on SIGINT/SIGTERM ([`crate::output`]) and removed on
/// failure. The final path is checked again here ([`crate::output::check_output`]: no folder,
/// device, FIFO or symlink), and every error names it, never the temporary file.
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
        if let Some(ms) = std::env::var(SLOW_WRITE_ENV)
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
        {
            std::thread::sleep(std::time::Duration::from_millis(ms.min(60_000)));
        }
        let mut w = std::io::BufWriter::new(tmp.as_file().try_clone()?);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        Ok(())
    })();
    let done = match result {
        // Dropping `tmp` removes the temporary file.
        Err(e) => Err(Error::write(path, e)),
        Ok(()) => tmp
            .persist(path)
            .map(|_| ())
            .map_err(|e| Error::write(path, e.error)),
    };
    crate::output::unregister(&tmp_path);
    done
}

/// The checked final path's temporary file in the same folder (created with it), registered
/// for removal on SIGINT/SIGTERM.
fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile> {
    crate::output::check_output(path, &[])?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| Error::write(path, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| Error::input(format!("{}: not a file name", path.display())))?;
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.to_string_lossy()))
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(|e| Error::write(path, e))?;
    crate::output::register(tmp.path());
    Ok(tmp)
}

/// Write several files as a set: each to a temporary file beside its final name first, then
/// all renamed. A failure before the renames leaves none of them; the renames themselves are
/// each atomic, so a reader sees every file either old or complete.
pub fn write_atomic_set(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    use std::io::Write;
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        let mut tmp = temp_beside(path)?;
        let r = tmp
            .write_all(bytes)
            .and_then(|_| tmp.as_file().sync_all());
        staged.push((path, tmp));
        if let Err(e) = r {
            for (_, t) in &staged {
                crate::output::unregister(t.path());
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
        crate::output::unregister(&tmp_path);
    }
    result
}

