//! The runner's error type: one line per error, naming the file, the key,
//! the value and the allowed range where those exist.

use std::fmt;
use std::path::Path;

/// What kind of failure an [`Error`] is; decides the process exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Malformed or out-of-range input (scene, VTU, checkpoint, arguments):
    /// exit code 2.
    Input,
    /// A file could not be read or written: exit code 1.
    Io,
    /// The simulation itself failed (e.g. a violated invariant): exit code 1.
    Runtime,
}

/// A one-line, user-facing error.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The failure class.
    pub kind: ErrorKind,
    /// The message (a single line).
    pub message: String,
}

impl Error {
    /// A malformed-input error with a message.
    pub fn input(message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Input, message)
    }

    /// An I/O error concerning `path`.
    pub fn io(path: &Path, what: &str, e: &std::io::Error) -> Error {
        Error::new(ErrorKind::Io, format!("{}: cannot {what}: {e}", path.display()))
    }

    /// A runtime failure.
    pub fn runtime(message: impl Into<String>) -> Error {
        Error::new(ErrorKind::Runtime, message)
    }

    /// An out-of-range value: `FILE: KEY = VALUE is out of range (allowed: RANGE)`.
    pub fn range(file: &Path, key: &str, value: impl fmt::Display, allowed: &str) -> Error {
        Error::input(format!(
            "{}: {key} = {value} is out of range (allowed: {allowed})",
            file.display()
        ))
    }

    fn new(kind: ErrorKind, message: impl Into<String>) -> Error {
        // Keep the promise of one line: fold any embedded line breaks.
        let message: String = message.into();
        let message = message.split_whitespace().collect::<Vec<_>>().join(" ");
        Error { kind, message }
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            ErrorKind::Input => 2,
            ErrorKind::Io | ErrorKind::Runtime => 1,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// Shorthand for results of the runner.
pub type Result<T, E = Error> = std::result::Result<T, E>;
