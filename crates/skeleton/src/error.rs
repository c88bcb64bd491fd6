//! The one error type of bad input: what is wrong, in which file and where in it.
//!
//! Every reader of the project (pose2d, pose3d, motion capture, detector output) reports through
//! it, so a place is always written the same way: `file:member:line`, then `, frame N`, then a
//! reader's own place (`images[3]`, `line 4, column 2`), then the message.

use std::fmt;
use std::path::{Path, PathBuf};

/// What kind of fault an [`InputError`] is, so that a caller can tell a bad option from bad data
/// without reading the message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputErrorKind {
    /// An option or argument out of range or inconsistent: the caller's fault, not the file's.
    Parameter,
    /// A value in well-formed data that is wrong: NaN or out of range, too few points in a frame,
    /// frame numbers out of order, nothing to work with.
    Value,
    /// A file that does not parse: malformed or truncated, or the wrong structure.
    Syntax,
    /// A file of a format version this build does not read.
    Version,
    /// A file that could not be read at all (missing, unreadable, a folder that cannot be listed),
    /// or an annotation session's file that could not be written.
    Io,
}

/// Bad input: a file (or an option, with no file), the place in it, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    kind: InputErrorKind,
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
    /// What is wrong, in words, without the place.
    pub message: String,
}

impl InputError {
    /// A fault of `kind`, at no place yet: the place helpers below add it.
    pub fn new(kind: InputErrorKind, message: impl Into<String>) -> InputError {
        InputError { kind, path: None, member: None, line: None, frame: None, place: None, message: message.into() }
    }

    /// An option or argument out of its range or inconsistent with another.
    pub fn parameter(message: impl Into<String>) -> InputError {
        InputError::new(InputErrorKind::Parameter, message)
    }

    /// A value in the data that cannot be right: NaN, out of range, too few joints in a frame.
    pub fn value(message: impl Into<String>) -> InputError {
        InputError::new(InputErrorKind::Value, message)
    }

    /// A file that is malformed, truncated or not of the expected structure.
    pub fn syntax(message: impl Into<String>) -> InputError {
        InputError::new(InputErrorKind::Syntax, message)
    }

    /// A format version this build does not read.
    pub fn version(message: impl Into<String>) -> InputError {
        InputError::new(InputErrorKind::Version, message)
    }

    /// A failed read of an input ([`pointlight_fileio::input`]): content that is not what the reader takes
    /// (not text, not JSON, too large) is a syntax fault, anything else could not be read.
    pub fn read(error: &std::io::Error) -> InputError {
        let kind = match error.kind() {
            std::io::ErrorKind::InvalidData => InputErrorKind::Syntax,
            _ => InputErrorKind::Io,
        };
        InputError::new(kind, error.to_string())
    }

    /// What kind of fault it is, for a caller that treats them differently.
    pub fn kind(&self) -> InputErrorKind {
        self.kind
    }

    /// Places the fault in a frame (numbered as in the file).
    pub fn at_frame(self, frame: u64) -> InputError {
        InputError { frame: Some(frame), ..self }
    }

    /// Places the fault in file `path`, in a frame when given.
    pub fn in_file(self, path: impl Into<PathBuf>, frame: Option<u64>) -> InputError {
        InputError { path: Some(path.into()), frame, ..self }
    }

    /// Places the fault in file `path`, at a line when given.
    pub fn at_line(self, path: impl Into<PathBuf>, line: Option<usize>) -> InputError {
        InputError { path: Some(path.into()), line, ..self }
    }

    /// Places the fault in file `path`, at a place named in words when given.
    pub fn at_place(self, path: impl Into<PathBuf>, place: Option<String>) -> InputError {
        InputError { path: Some(path.into()), place: place.map(String::into_boxed_str), ..self }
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
        let bad = || InputError::value("bad");
        let cases = [
            (bad(), "bad"),
            (bad().at_frame(7), "frame 7: bad"),
            (bad().in_file("a.json", None), "a.json: bad"),
            (bad().in_file("a.json", Some(3)), "a.json, frame 3: bad"),
            (bad().at_frame(3).with_path("a.json").with_path("b.json"), "a.json, frame 3: bad"),
            (bad().at_line("a.bvh", Some(12)), "a.bvh:12: bad"),
            (bad().at_line("08/08_01.bvh", Some(12)).in_archive(Path::new("d.zip")), "d.zip:08/08_01.bvh:12: bad"),
            (bad().at_line("a.bvh", None).in_archive(Path::new("d.zip")), "d.zip:a.bvh: bad"),
            (bad().at_place("c.json", Some("images[2]".into())), "c.json: images[2]: bad"),
            (bad().at_place("c.json", None), "c.json: bad"),
        ];
        for (error, text) in cases {
            assert_eq!(error.to_string(), text);
        }
    }

    #[test]
    fn the_kind_is_kept_through_the_place_helpers_and_a_read_is_judged_by_its_io_kind() {
        let error = InputError::version("v2").at_line("a.bvh", Some(1)).with_path("b").in_archive(Path::new("d.zip"));
        assert_eq!(error.kind(), InputErrorKind::Version);
        assert_eq!(InputError::parameter("p").at_frame(1).in_file("a", None).kind(), InputErrorKind::Parameter);
        assert_eq!(InputError::syntax("s").at_place("a", None).kind(), InputErrorKind::Syntax);
        let missing = std::io::Error::from(std::io::ErrorKind::NotFound);
        assert_eq!(InputError::read(&missing).kind(), InputErrorKind::Io);
        let binary = std::io::Error::new(std::io::ErrorKind::InvalidData, "a NUL byte");
        assert_eq!(InputError::read(&binary).kind(), InputErrorKind::Syntax);
        assert_eq!(InputError::read(&binary).to_string(), "a NUL byte");
    }
}
