//! Reading input files: capped in size, and judged by their first bytes before the rest is read,
//! so that a gigabyte of NULs or `/dev/zero` is refused at once instead of filling memory.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The largest input file (or zip member) read: far above any annotation, detection or motion
/// file (the biggest CMU BVH is ~50 MB), far below what would exhaust memory.
pub const MAX_INPUT_BYTES: u64 = 512 << 20;

/// How much of a file is looked at before the rest is read.
const HEAD_BYTES: usize = 8 << 10;

/// What a file must look like from its first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Content {
    /// Anything.
    Binary,
    /// A binary file that starts with these bytes (a model file's magic): `/dev/zero` or a
    /// text file is refused before the rest of it is read.
    Magic(&'static [u8]),
    /// Text: no NUL byte.
    Text,
    /// A JSON document: text whose first character other than white space is `{` or `[`.
    Json,
}

/// The bytes of `path`, at most [`MAX_INPUT_BYTES`], refused early when they are not `content`.
pub fn read_input(path: &Path, content: Content) -> io::Result<Vec<u8>> {
    let file = File::open(path)?;
    let metadata = file.metadata()?;
    if metadata.is_file() && metadata.len() > MAX_INPUT_BYTES {
        return Err(too_large());
    }
    let mut reader = file.take(MAX_INPUT_BYTES + 1);
    let mut bytes = Vec::with_capacity(HEAD_BYTES);
    (&mut reader).take(HEAD_BYTES as u64).read_to_end(&mut bytes)?;
    check_head(&bytes, content)?;
    if metadata.is_file() {
        // The file's length, not a number written in it, and within the cap checked above.
        bytes.reserve(metadata.len() as usize);
    }
    reader.read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large());
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text; the first byte that is not is named by line and column (characters).
pub fn read_text(path: &Path, content: Content) -> io::Result<String> {
    String::from_utf8(read_input(path, content)?).map_err(|e| {
        // Valid UTF-8 up to there, so borrowed as it is.
        let before = String::from_utf8_lossy(&e.as_bytes()[..e.utf8_error().valid_up_to()]);
        let line = 1 + before.matches('\n').count();
        let column = 1 + before.chars().rev().take_while(|c| *c != '\n').count();
        io::Error::new(io::ErrorKind::InvalidData, format!("line {line}, column {column}: the file is not UTF-8 text"))
    })
}

fn too_large() -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("larger than {} MiB, the most an input file may have", MAX_INPUT_BYTES >> 20),
    )
}

/// Judges the file by its first bytes (all of it when it is shorter).
fn check_head(head: &[u8], content: Content) -> io::Result<()> {
    let invalid = |message: String| Err(io::Error::new(io::ErrorKind::InvalidData, message));
    match content {
        Content::Binary => return Ok(()),
        Content::Magic(magic) if head.starts_with(magic) => return Ok(()),
        Content::Magic(magic) => {
            let shown = String::from_utf8_lossy(&head[..head.len().min(magic.len())]).into_owned();
            return invalid(format!(
                "does not start with {:?} ({shown:?}): not this kind of file",
                String::from_utf8_lossy(magic)
            ));
        }
        Content::Text | Content::Json => {}
    }
    if let Some(at) = head.iter().position(|b| *b == 0) {
        return invalid(format!("a NUL byte at offset {at}: binary data, not a text file"));
    }
    if content == Content::Json {
        if let Some(first) = head.iter().find(|b| !b.is_ascii_whitespace()) {
            if !matches!(first, b'{' | b'[') {
                let shown = String::from_utf8_lossy(&head[..head.len().min(20)]).trim().to_string();
                return invalid(format!("not a JSON document (it starts {shown:?}, not with '{{' or '[')"));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_non_json_files_are_refused_at_their_first_bytes() {
        assert!(check_head(b"  {\"version\": 1", Content::Json).is_ok());
        assert!(check_head(b"\n[1, 2]", Content::Json).is_ok());
        assert!(check_head(b"", Content::Json).is_ok(), "an empty file is the parser's to name");
        let e = check_head(b"HIERARCHY", Content::Json).unwrap_err().to_string();
        assert!(e.contains("not a JSON document") && e.contains("HIERARCHY"), "{e}");
        assert!(check_head(b"HIERARCHY", Content::Text).is_ok());
        let e = check_head(b"ab\0cd", Content::Text).unwrap_err().to_string();
        assert!(e.contains("NUL byte at offset 2"), "{e}");
        assert!(check_head(b"\0\0", Content::Binary).is_ok());
    }

    #[test]
    fn a_device_of_endless_nuls_is_refused_without_reading_it_whole() {
        // /dev/zero never ends: without the look at its first bytes this would exhaust memory.
        let e = read_input(Path::new("/dev/zero"), Content::Text).unwrap_err();
        assert!(e.to_string().contains("NUL byte at offset 0"), "{e}");
        // A binary format names its magic: 512 MiB of NULs were read before the model refused them.
        let e = read_input(Path::new("/dev/zero"), Content::Magic(b"PLPRIOR")).unwrap_err();
        assert!(e.to_string().contains("does not start with \"PLPRIOR\""), "{e}");
        assert!(check_head(b"PLPRIOR\x1a...", Content::Magic(b"PLPRIOR")).is_ok());
    }

    #[test]
    fn files_over_the_cap_are_refused_by_their_length() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.json");
        // A sparse file: its length is over the cap without a byte written.
        std::fs::File::create(&path).unwrap().set_len(MAX_INPUT_BYTES + 1).unwrap();
        let e = read_input(&path, Content::Binary).unwrap_err().to_string();
        assert!(e.contains("larger than 512 MiB"), "{e}");
        std::fs::write(&path, b"[1]").unwrap();
        assert_eq!(read_text(&path, Content::Json).unwrap(), "[1]");
    }

    #[test]
    fn text_that_is_not_utf8_is_named_at_its_first_bad_byte() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("latin1.json");
        // "é" in Latin-1 on the third line, after a two-byte UTF-8 "ü" (one column) on the same line.
        std::fs::write(&path, b"[\n1,\n\"\xc3\xbc\xe9\"]").unwrap();
        let e = read_text(&path, Content::Json).unwrap_err().to_string();
        assert!(e.contains("line 3, column 3: the file is not UTF-8 text"), "{e}");
    }
}
