//! The crate's error: which file (source, output or session sidecar) and what is wrong with it.

use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct AnnotateError {
    pub path: PathBuf,
    pub message: String,
}

impl AnnotateError {
    pub fn new(path: impl Into<PathBuf>, message: impl Into<String>) -> AnnotateError {
        AnnotateError { path: path.into(), message: message.into() }
    }
}
