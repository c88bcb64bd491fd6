//! The crate's error: which file (source, output or session sidecar) and what is wrong with it.

use std::path::PathBuf;

/// A fault of the source, the output or the session sidecar.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct AnnotateError {
    /// The file at fault.
    pub path: PathBuf,
    /// What is wrong with it.
    pub message: String,
}

impl AnnotateError {
    /// An error about `path`.
    pub fn new(path: impl Into<PathBuf>, message: impl Into<String>) -> AnnotateError {
        AnnotateError { path: path.into(), message: message.into() }
    }
}
