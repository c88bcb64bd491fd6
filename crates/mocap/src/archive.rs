//! Zip archives read like folders: their member list, and one member's bytes through a bounded
//! reader (a member's declared size is checked against a cap and never used to allocate).

use crate::MocapError;
use pointlight_skeleton::InputErrorKind;
use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use zip::ZipArchive;

/// The largest member we read: the cap on every input file.
pub const MAX_MEMBER_BYTES: u64 = pointlight_fileio::input::MAX_INPUT_BYTES;

type Archive = ZipArchive<BufReader<File>>;

/// Whether `path` names a zip archive (by its extension, any case), which the walks read like a folder.
pub fn is_zip(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("zip"))
}

fn open(path: &Path) -> Result<Archive, String> {
    let file = File::open(path).map_err(|e| e.to_string())?;
    ZipArchive::new(BufReader::new(file)).map_err(|e| format!("not a readable zip archive: {e}"))
}

/// The names of the archive's files (folders left out), sorted, and the members refused
/// because their names could escape a folder (absolute, or with `..`).
pub(crate) fn list(path: &Path) -> Result<(Vec<String>, Vec<MocapError>), MocapError> {
    let err = |message: String| MocapError::new(InputErrorKind::Io, message).at_line(path, None);
    let mut archive = open(path).map_err(err)?;
    let mut names = Vec::new();
    let mut refused = Vec::new();
    for index in 0..archive.len() {
        let member = archive.by_index_raw(index).map_err(|e| err(format!("member {index}: {e}")))?;
        if member.is_dir() {
            continue;
        }
        let name = member.name().to_string();
        if member.enclosed_name().is_none() {
            refused.push(
                MocapError::syntax("unsafe member name (absolute, or climbing out with ..)")
                    .at_line(&name, None)
                    .in_archive(path),
            );
        } else {
            names.push(name);
        }
    }
    names.sort();
    Ok((names, refused))
}

/// Open archives, kept by each reader thread so that a zip's central directory is read once
/// per thread, not once per member.
#[derive(Default)]
pub(crate) struct Archives {
    open: HashMap<PathBuf, Archive>,
}

impl Archives {
    /// The bytes of member `name` of `archive`, checked (CRC) by the zip reader.
    pub(crate) fn read(&mut self, archive: &Path, name: &str) -> Result<Vec<u8>, String> {
        let zip = match self.open.entry(archive.to_path_buf()) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(open(archive)?),
        };
        let mut member = zip.by_name(name).map_err(|e| e.to_string())?;
        let declared = member.size();
        if declared > MAX_MEMBER_BYTES {
            return Err(format!(
                "declares {declared} bytes uncompressed, more than the {} MiB a motion file may have: refused",
                MAX_MEMBER_BYTES >> 20
            ));
        }
        let mut bytes = Vec::new();
        (&mut member).take(declared + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
        if bytes.len() as u64 > declared {
            return Err(format!("holds more than the {declared} bytes it declares: a forged size?"));
        }
        Ok(bytes)
    }
}
