//! The one error type of the crate: what went wrong, in which file and which frame.

use std::fmt;
use std::path::PathBuf;

/// Bad input to the lifting pipeline (an annotation file, a bone-length file, a value).
#[derive(Debug, Clone, PartialEq)]
pub struct LiftError {
    pub path: Option<PathBuf>,
    /// The frame number as written in the file, when the fault is in one frame.
    pub frame: Option<u64>,
    pub message: String,
}

impl LiftError {
    pub fn new(message: impl Into<String>) -> LiftError {
        LiftError { path: None, frame: None, message: message.into() }
    }

    pub fn in_file(path: impl Into<PathBuf>, frame: Option<u64>, message: impl Into<String>) -> LiftError {
        LiftError { path: Some(path.into()), frame, message: message.into() }
    }

    pub fn at_frame(frame: u64, message: impl Into<String>) -> LiftError {
        LiftError { path: None, frame: Some(frame), message: message.into() }
    }

    /// Attaches the file the faulty data came from, unless one is already named.
    pub fn with_path(mut self, path: impl Into<PathBuf>) -> LiftError {
        self.path.get_or_insert_with(|| path.into());
        self
    }
}

impl fmt::Display for LiftError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut place = Vec::new();
        if let Some(path) = &self.path {
            place.push(path.display().to_string());
        }
        if let Some(frame) = self.frame {
            place.push(format!("frame {frame}"));
        }
        if place.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", place.join(", "), self.message)
        }
    }
}

impl std::error::Error for LiftError {}
