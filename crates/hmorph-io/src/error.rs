//! The one error type of hmorph-io: a file name and what is wrong with it, printed on one line.

use std::path::Path;

/// What went wrong with a file, without the file's name. The per-format functions that read from
/// bytes return this; the path-level functions wrap it into an [`IoError`].
#[derive(Debug, thiserror::Error)]
pub enum ErrorKind {
    /// The file could not be opened or read (the OS error text, without the `(os error N)` tail).
    #[error("cannot read: {0}")]
    Read(String),
    /// The file (or its temporary sibling) could not be created, written or renamed into place.
    #[error("cannot write: {0}")]
    Write(String),
    /// The extension does not name a supported format.
    #[error("unknown file extension '{ext}' (expected {expected})")]
    UnknownExtension {
        /// The extension found, with its dot (empty when there was none).
        ext: String,
        /// The supported extensions, as a human-readable list.
        expected: &'static str,
    },
    /// The file has no content at all.
    #[error("empty file")]
    Empty,
    /// A problem located on a line of a text file (1-based line number).
    #[error("line {line}: {msg}")]
    AtLine {
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        msg: String,
    },
    /// Binary data ends before the amount the file's own headers announce.
    #[error("truncated binary data: {0}")]
    Truncated(String),
    /// Any other problem of content (or of a mesh given to a writer), described in one line.
    #[error("{0}")]
    Invalid(String),
}

impl ErrorKind {
    /// An [`ErrorKind::AtLine`].
    pub(crate) fn at(line: usize, msg: impl Into<String>) -> Self {
        ErrorKind::AtLine { line, msg: msg.into() }
    }

    /// An [`ErrorKind::Invalid`].
    pub(crate) fn invalid(msg: impl Into<String>) -> Self {
        ErrorKind::Invalid(msg.into())
    }

    /// An [`ErrorKind::Truncated`].
    pub(crate) fn truncated(msg: impl Into<String>) -> Self {
        ErrorKind::Truncated(msg.into())
    }

    /// A read failure from an OS error.
    pub(crate) fn read(e: &std::io::Error) -> Self {
        ErrorKind::Read(os_text(e))
    }

    /// A write failure from an OS error.
    pub(crate) fn write(e: &std::io::Error) -> Self {
        ErrorKind::Write(os_text(e))
    }
}

/// The OS message without the trailing ` (os error N)` that `std` appends: the file name already
/// says which file, and the number adds nothing for a person.
fn os_text(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// An error of reading or writing a mesh file. Its `Display` is a single line `FILE: PROBLEM`,
/// e.g. `cube.obj: line 12: face has 2 vertices (at least 3 needed)`.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {kind}")]
pub struct IoError {
    /// The file as the caller named it (`Path::display`).
    pub file: String,
    /// What is wrong.
    pub kind: ErrorKind,
}

impl IoError {
    /// Attaches a file name to a problem.
    pub fn new(path: &Path, kind: ErrorKind) -> Self {
        IoError { file: path.display().to_string(), kind }
    }
}
