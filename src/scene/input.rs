//! Reading user input files safely (contract §1 *Resources*): only regular files, of bounded
//! size, checked against the memory budget before a byte is read.

use std::path::Path;

use crate::error::{Error, Result};
use crate::resources::{check_memory, estimate, human};

/// Read `path` whole. Refuses what is not a regular file (directory, FIFO, device, socket —
/// decided from metadata, so nothing blocks on a FIFO or streams `/dev/zero` forever), files
/// larger than `max_bytes`, files whose parsing (`per_byte` bytes of memory per file byte)
/// would not fit the memory budget, and empty files; then reads at most the size it saw.
pub fn read_bounded(path: &Path, max_bytes: u64, per_byte: f64) -> Result<Vec<u8>> {
    use std::io::Read;
    let bad = |m: String| Error::input(format!("{}: {m}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a device, FIFO or socket)"
        };
        return Err(bad(format!("is {kind}; an input must be a regular file")));
    }
    let size = meta.len();
    if size > max_bytes {
        return Err(bad(format!(
            "is {} large, more than the {} accepted for this input",
            human(size),
            human(max_bytes)
        )));
    }
    check_memory(
        &format!("{}: parsing this {} file", path.display(), human(size)),
        estimate(size, per_byte, 0),
    )?;
    let f = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    let mut bytes = Vec::with_capacity(size as usize);
    // `take`: a file that grows while we read cannot push us past what was checked.
    f.take(size)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::read(path, e))?;
    if bytes.is_empty() {
        return Err(bad("the file is empty".into()));
    }
    Ok(bytes)
}

/// [`read_bounded`] for TOML text (scene, scenario): at most `max_bytes`, UTF-8.
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String> {
    let bytes = read_bounded(path, max_bytes, 64.0)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{}: not UTF-8 text (byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}
