//! The one error type of bad input: what is wrong, in which file and where in it.
//!
//! Every reader of the project (pose2d, pose3d, motion capture, detector output) reports through
//! it, so a place is always written the same way: `file:member:line`, then `, frame N`, then a
//! reader's own place (`images[3]`, `line 4, column 2`), then the message.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: a file (or an option, with no file), the place in it, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file on disk: the input itself, or the zip archive holding `member`.
    pub path: Option<PathBuf>,
    /// The member's name inside the zip archive `path`, for a file read from one.
    pub member: Option<Box<str>>,
    /// 1-based line number, where the fault has one.
    pub line: Option<usize>,
    /// The frame number as written in the file, when the fault is in one frame.
    pub frame: Option<u64>,
    /// Any other place a reader names, e.g. "line 4" or "frame 12, person 1".
    pub place: Option<Box<str>>,
    /// What is wrong.
    pub message: String,
}

impl InputError {
    /// A fault of a value or an option, not (yet) of a file.
    pub fn new(message: impl Into<String>) -> InputError {
        InputError { path: None, member: None, line: None, frame: None, place: None, message: message.into() }
    }

    /// A fault in one frame, before the file is known.
    pub fn at_frame(frame: u64, message: impl Into<String>) -> InputError {
        InputError { frame: Some(frame), ..InputError::new(message) }
    }

    /// A fault in file `path`, in a frame when given.
    pub fn in_file(path: impl Into<PathBuf>, frame: Option<u64>, message: impl Into<String>) -> InputError {
        InputError { path: Some(path.into()), frame, ..InputError::new(message) }
    }

    /// A fault in file `path`, at a line when given.
    pub fn at_line(path: impl Into<PathBuf>, line: Option<usize>, message: impl Into<String>) -> InputError {
        InputError { path: Some(path.into()), line, ..InputError::new(message) }
    }

    /// A fault in file `path`, at a place named in words when given.
    pub fn at_place(path: impl Into<PathBuf>, place: Option<String>, message: impl Into<String>) -> InputError {
        InputError { path: Some(path.into()), place: place.map(String::into_boxed_str), ..InputError::new(message) }
    }

    /// Attaches the file the faulty data came from, unless one is already named.
    pub fn with_path(mut self, path: impl Into<PathBuf>) -> InputError {
        self.path.get_or_insert_with(|| path.into());
        self
    }

    /// The parsers name a zip member by its name as their path; this moves that name under the
    /// archive, so the error reads `dump.zip:08/08_01.bvh:LINE: ...`.
    pub fn in_archive(self, archive: &Path) -> InputError {
        let member = self.path.as_ref().map(|p| p.to_string_lossy().replace('\\', "/").into_boxed_str());
        InputError { path: Some(archive.to_path_buf()), member, ..self }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut place = String::new();
        if let Some(path) = &self.path {
            place += &path.display().to_string();
        }
        for part in self.member.iter().map(|m| m.to_string()).chain(self.line.map(|l| l.to_string())) {
            place += &format!(":{part}");
        }
        if let Some(frame) = self.frame {
            place += &format!("{}frame {frame}", if place.is_empty() { "" } else { ", " });
        }
        if let Some(named) = &self.place {
            place += &format!("{}{named}", if place.is_empty() { "" } else { ": " });
        }
        if place.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "{place}: {}", self.message)
        }
    }
}

impl std::error::Error for InputError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn places_are_written_in_one_order() {
        let cases = [
            (InputError::new("bad"), "bad"),
            (InputError::at_frame(7, "bad"), "frame 7: bad"),
            (InputError::in_file("a.json", None, "bad"), "a.json: bad"),
            (InputError::in_file("a.json", Some(3), "bad"), "a.json, frame 3: bad"),
            (InputError::at_frame(3, "bad").with_path("a.json").with_path("b.json"), "a.json, frame 3: bad"),
            (InputError::at_line("a.bvh", Some(12), "bad"), "a.bvh:12: bad"),
            (
                InputError::at_line("08/08_01.bvh", Some(12), "bad").in_archive(Path::new("d.zip")),
                "d.zip:08/08_01.bvh:12: bad",
            ),
            (InputError::at_line("a.bvh", None, "bad").in_archive(Path::new("d.zip")), "d.zip:a.bvh: bad"),
            (InputError::at_place("c.json", Some("images[2]".into()), "bad"), "c.json: images[2]: bad"),
            (InputError::at_place("c.json", None, "bad"), "c.json: bad"),
        ];
        for (error, text) in cases {
            assert_eq!(error.to_string(), text);
        }
    }
}
