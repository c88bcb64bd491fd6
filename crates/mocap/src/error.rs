//! The one error type of the motion-capture readers: what went wrong, in which file (and zip
//! member), on which line.

use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub struct MocapError {
    /// The file on disk: the motion file itself, or the zip archive holding `member`.
    pub path: PathBuf,
    /// The member's name inside the zip archive `path`, for a file read from one.
    pub member: Option<String>,
    /// 1-based line number, where the fault has one.
    pub line: Option<usize>,
    pub message: String,
}

impl MocapError {
    pub fn new(path: impl Into<PathBuf>, line: Option<usize>, message: impl Into<String>) -> MocapError {
        MocapError { path: path.into(), member: None, line, message: message.into() }
    }

    /// The parsers name a zip member by its name as their path; this moves that name under the
    /// archive, so the error reads `dump.zip:08/08_01.bvh:LINE: ...`.
    pub fn in_archive(self, archive: &Path) -> MocapError {
        let member = self.path.to_string_lossy().replace('\\', "/");
        MocapError { path: archive.to_path_buf(), member: Some(member), ..self }
    }
}

impl fmt::Display for MocapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(member) = &self.member {
            write!(f, ":{member}")?;
        }
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": {}", self.message)
    }
}
