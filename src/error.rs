//! Typed errors. Every error says which file, field or value is wrong; the binary maps
//! [`Error::exit_code`] to the process exit status (contract §3: 1 runtime, 2 bad input).

use std::path::Path;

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
        Error::Input(format!("{}: cannot read: {e}", crate::term::shown(path)))
    }
    /// Writing an output failed: runtime.
    pub fn write(path: &Path, e: std::io::Error) -> Self {
        Error::Runtime(format!("{}: cannot write: {e}", crate::term::shown(path)))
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

// The one atomic writer lives in `crate::output` (with the checks it shares); re-exported here
// because every writer of the library names it `error::write_atomic*`.
pub use crate::output::{write_atomic, write_atomic_set, write_atomic_with, SLOW_WRITE_ENV};
