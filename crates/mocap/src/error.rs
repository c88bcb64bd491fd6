//! The one error type of the motion-capture readers: what went wrong, in which file, on which line.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct MocapError {
    pub path: PathBuf,
    /// 1-based line number, where the fault has one.
    pub line: Option<usize>,
    pub message: String,
}

impl MocapError {
    pub fn new(path: impl Into<PathBuf>, line: Option<usize>, message: impl Into<String>) -> MocapError {
        MocapError { path: path.into(), line, message: message.into() }
    }
}
