//! The crate's one error type: what is wrong, in which file and where in it.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad detector output (or a bad option): the file, the place in it (line, frame, person,
/// keypoint) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportError {
    pub path: Option<PathBuf>,
    /// Where in the file, e.g. "line 4" or "frame 12, person 1"; `None` for the file as a whole.
    pub place: Option<String>,
    pub message: String,
}

impl ImportError {
    /// A fault of an option, not of a file.
    pub fn option(message: impl Into<String>) -> ImportError {
        ImportError { path: None, place: None, message: message.into() }
    }

    pub fn in_file(path: &Path, place: Option<String>, message: impl Into<String>) -> ImportError {
        ImportError { path: Some(path.to_path_buf()), place, message: message.into() }
    }
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(path) = &self.path {
            write!(f, "{}: ", path.display())?;
        }
        if let Some(place) = &self.place {
            write!(f, "{place}: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for ImportError {}
