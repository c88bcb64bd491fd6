//! Files and folders of motion capture to canonical sequences: format dispatch, ASF/AMC
//! pairing and the parallel walk of a folder tree.

use crate::normalize::{to_sequence, ExtractOptions};
use crate::{acclaim, bvh, MocapError, NamedTracks};
use pointlight_skeleton::Sequence;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The motion formats, by file extension (any case).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Bvh,
    Amc,
}

fn format_of(path: &Path) -> Option<Format> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "bvh" => Some(Format::Bvh),
        "amc" => Some(Format::Amc),
        _ => None,
    }
}

fn has_extension(path: &Path, wanted: &str) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case(wanted))
}

/// Reads a BVH file, or an AMC file with `asf` (or the ASF found by [`find_asf`]), into a
/// 12-joint sequence in metres, y up.
pub fn read_motion_file(path: &Path, asf: Option<&Path>, options: &ExtractOptions) -> Result<Sequence, MocapError> {
    let tracks = read_tracks(path, asf)?;
    to_sequence(&tracks, options).map_err(|message| MocapError::new(path, None, message))
}

fn read_tracks(path: &Path, asf: Option<&Path>) -> Result<NamedTracks, MocapError> {
    match format_of(path) {
        Some(Format::Bvh) if asf.is_some() => {
            Err(MocapError::new(path, None, "an ASF skeleton is only for AMC files, not BVH"))
        }
        Some(Format::Bvh) => bvh::read_bvh(&read_text(path)?, path),
        Some(Format::Amc) => {
            let asf = match asf {
                Some(asf) => asf.to_path_buf(),
                None => find_asf(path).map_err(|message| MocapError::new(path, None, message))?,
            };
            acclaim::read_asf_amc(&read_text(&asf)?, &asf, &read_text(path)?, path)
        }
        None => Err(MocapError::new(path, None, "not a motion file: expected a .bvh or .amc extension")),
    }
}

/// Reads a text file; stray non-UTF-8 bytes (e.g. Latin-1 in a comment) become U+FFFD, not an error.
fn read_text(path: &Path) -> Result<String, MocapError> {
    let bytes = std::fs::read(path).map_err(|e| MocapError::new(path, None, e.to_string()))?;
    Ok(match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    })
}

/// The skeleton of an AMC file: in its folder, the ASF named by its subject prefix
/// (`walk_01.amc` -> `walk.asf`, `01_02.amc` -> `01.asf`), else the only ASF there.
pub fn find_asf(amc: &Path) -> Result<PathBuf, String> {
    let folder = amc.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut asfs: Vec<PathBuf> = std::fs::read_dir(folder)
        .map_err(|e| format!("cannot list {} to find its ASF skeleton: {e}", folder.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| has_extension(p, "asf") && p.is_file())
        .collect();
    asfs.sort();
    let stem = amc.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let subject = stem.split('_').next().unwrap_or(stem);
    let named =
        asfs.iter().find(|p| p.file_stem().and_then(|s| s.to_str()).is_some_and(|s| s.eq_ignore_ascii_case(subject)));
    match (named, asfs.as_slice()) {
        (Some(asf), _) => Ok(asf.clone()),
        (None, [only]) => Ok(only.clone()),
        (None, []) => Err(format!("no ASF skeleton in {} for this AMC file (give --asf)", folder.display())),
        (None, several) => Err(format!(
            "{} ASF skeletons in {} and none is named {subject}.asf; give --asf",
            several.len(),
            folder.display()
        )),
    }
}

/// What a folder walk extracted and what it skipped, each sorted by path.
#[derive(Debug, Default)]
pub struct TreeReport {
    pub extracted: Vec<(PathBuf, Sequence)>,
    /// Files that could not be read, and why: a whole message, `path[:line]: what`.
    pub skipped: Vec<(PathBuf, String)>,
}

/// Extracts every BVH and AMC file under `root` (recursively, ASFs paired by [`find_asf`]),
/// in parallel; `on_file` is called as each file finishes (for a progress bar).
/// The report is the same whatever the thread count.
pub fn extract_tree(root: &Path, options: &ExtractOptions, on_file: &(dyn Fn(&Path) + Sync)) -> TreeReport {
    let mut files = Vec::new();
    let mut skipped = Vec::new();
    collect_motion_files(root, &mut files, &mut skipped);
    files.sort();
    let results: Vec<(PathBuf, Result<Sequence, MocapError>)> = files
        .into_par_iter()
        .map(|path| {
            let result = read_motion_file(&path, None, options);
            on_file(&path);
            (path, result)
        })
        .collect();
    let mut extracted = Vec::new();
    for (path, result) in results {
        match result {
            Ok(sequence) => extracted.push((path, sequence)),
            Err(e) => skipped.push((path, e.to_string())),
        }
    }
    skipped.sort_by(|a, b| a.0.cmp(&b.0));
    TreeReport { extracted, skipped }
}

/// The motion files under `dir`, recursively; unreadable folders are reported as skipped.
fn collect_motion_files(dir: &Path, files: &mut Vec<PathBuf>, skipped: &mut Vec<(PathBuf, String)>) {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) => return skipped.push((dir.to_path_buf(), format!("{}: cannot list folder: {e}", dir.display()))),
    };
    for entry in entries {
        let path = match entry {
            Ok(entry) => entry.path(),
            Err(e) => {
                skipped.push((dir.to_path_buf(), format!("{}: cannot list folder: {e}", dir.display())));
                continue;
            }
        };
        if path.is_dir() {
            collect_motion_files(&path, files, skipped);
        } else if format_of(&path).is_some() {
            files.push(path);
        }
    }
}
