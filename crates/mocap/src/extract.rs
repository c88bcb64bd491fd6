//! Files, folders and zip archives of motion capture to canonical sequences: format dispatch,
//! ASF/AMC pairing and the parallel walk of a tree (zips inside it walked like folders).

use crate::archive::{self, Archives};
use crate::normalize::{to_sequence, ExtractOptions};
use crate::{acclaim, bvh, FrameRates, MocapError, NamedTracks};
use pointlight_fileio::input::{read_input, Content};
use pointlight_skeleton::InputErrorKind::Io;
use pointlight_skeleton::Sequence;
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::borrow::Cow;
use std::collections::BTreeMap;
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

/// Where a file's bytes are: on disk, or a member of a zip archive.
#[derive(Clone, Debug)]
enum Location {
    File(PathBuf),
    Member { archive: PathBuf, name: String },
}

impl Location {
    /// The path the parsers put in their errors: the file, or the member's name (see `locate`).
    fn parser_path(&self) -> &Path {
        match self {
            Location::File(path) => path,
            Location::Member { name, .. } => Path::new(name),
        }
    }

    /// Puts a parser's error for this file (or its ASF, in the same place) under its archive.
    fn locate(&self, error: MocapError) -> MocapError {
        match self {
            Location::File(_) => error,
            Location::Member { archive, .. } => error.in_archive(archive),
        }
    }

    /// Sorts files by path and members by archive, then name.
    fn key(&self) -> (&Path, &str) {
        match self {
            Location::File(path) => (path, ""),
            Location::Member { archive, name } => (archive, name),
        }
    }

    /// The bytes, and their SHA-256 for the data digest.
    fn read(&self, archives: &mut Archives) -> Result<(String, [u8; 32]), MocapError> {
        let bytes = match self {
            Location::File(path) => {
                read_input(path, Content::Text).map_err(|e| MocapError::read(&e).at_line(path, None))?
            }
            Location::Member { archive, name } => archives
                .read(archive, name)
                .map_err(|message| MocapError::new(Io, message).at_line(name, None).in_archive(archive))?,
        };
        let sha = Sha256::digest(&bytes).into();
        // Stray non-UTF-8 bytes (e.g. Latin-1 in a comment) become U+FFFD, not an error.
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
        };
        Ok((text, sha))
    }
}

/// A file to read and its path relative to the walk's root (`/`-separated).
#[derive(Clone, Debug)]
struct Entry {
    location: Location,
    relative: String,
}

/// A motion file; an AMC with its ASF, or why none could be paired with it.
struct Job {
    motion: Entry,
    skeleton: Skeleton,
}

enum Skeleton {
    /// BVH carries its own.
    Inside,
    Asf(Result<Entry, String>),
}

impl Job {
    fn read(
        &self,
        archives: &mut Archives,
        options: &ExtractOptions,
        frame_rates: &FrameRates,
    ) -> Result<ExtractedFile, MocapError> {
        let location = &self.motion.location;
        // An AMC without its skeleton cannot be read.
        let error =
            |message: String| location.locate(MocapError::new(Io, message).at_line(location.parser_path(), None));
        let (text, sha) = location.read(archives)?;
        let mut inputs = vec![(self.motion.relative.clone(), sha)];
        let tracks: NamedTracks = match &self.skeleton {
            Skeleton::Inside => bvh::read_bvh(&text, location.parser_path()).map_err(|e| location.locate(e))?,
            Skeleton::Asf(Err(message)) => return Err(error(message.clone())),
            Skeleton::Asf(Ok(asf)) => {
                let (asf_text, asf_sha) = asf.location.read(archives)?;
                inputs.push((asf.relative.clone(), asf_sha));
                acclaim::read_asf_amc(&asf_text, asf.location.parser_path(), &text, location.parser_path())
                    .map_err(|e| location.locate(e))?
            }
        };
        let fps = options.fps.or_else(|| frame_rates.fps_for(&self.motion.relative));
        let options = match fps {
            Some(fps) if options.fps.is_none() => Cow::Owned(ExtractOptions { fps: Some(fps), ..options.clone() }),
            _ => Cow::Borrowed(options),
        };
        let sequence = to_sequence(&tracks, &options).map_err(error)?;
        let (path, member) = match location {
            Location::File(path) => (path.clone(), None),
            Location::Member { archive, name } => (archive.clone(), Some(name.clone())),
        };
        Ok(ExtractedFile {
            path,
            member,
            relative: self.motion.relative.clone(),
            sequence,
            fps_overridden: fps.is_some(),
            inputs,
        })
    }
}

/// One motion file that a walk read.
#[derive(Debug)]
pub struct ExtractedFile {
    /// The file on disk, or the zip archive holding `member`.
    pub path: PathBuf,
    /// Its name inside the zip archive `path`, for a member.
    pub member: Option<String>,
    /// Its path relative to the walk's root, `/`-separated, through any zip (`dumps/a.zip/08/08_01.bvh`):
    /// what frame-rate rules match.
    pub relative: String,
    /// The 12-joint sequence, y up, metres.
    pub sequence: Sequence,
    /// Whether `--fps` or a frame-rate rule replaced the file's own frame rate.
    pub fps_overridden: bool,
    /// `(relative path, SHA-256)` of every file it was read from (an AMC's ASF too), hashed as it
    /// was read, so that a data digest needs no second pass over the data.
    pub inputs: Vec<(String, [u8; 32])>,
}

impl ExtractedFile {
    /// The path that names the take: its member name inside a zip archive, else its path. A
    /// subject or a take is named from this, never from the archive's own name.
    pub fn named(&self) -> &Path {
        self.member.as_deref().map_or(self.path.as_path(), Path::new)
    }
}

/// What a walk extracted and what it skipped, each sorted by path (then member).
#[derive(Debug, Default)]
pub struct TreeReport {
    /// Files extracted.
    pub extracted: Vec<ExtractedFile>,
    /// Files (and folders, archives) that could not be read, and why.
    pub skipped: Vec<MocapError>,
    /// Folders reached a second time through a link (to a parent, or twice to one folder),
    /// and not walked again: every folder is walked once.
    pub walked_once: Vec<PathBuf>,
}

/// Reads a BVH file, or an AMC file with `asf` (or the ASF found by [`find_asf`]), into a
/// 12-joint sequence in metres, y up.
pub fn read_motion_file(path: &Path, asf: Option<&Path>, options: &ExtractOptions) -> Result<Sequence, MocapError> {
    let job = file_job(path, asf)?;
    Ok(job.read(&mut Archives::default(), options, &FrameRates::default())?.sequence)
}

/// A motion file on disk, named by its file name.
fn file_job(path: &Path, asf: Option<&Path>) -> Result<Job, MocapError> {
    let entry = |p: &Path| Entry { location: Location::File(p.to_path_buf()), relative: file_name(p) };
    let skeleton = match (format_of(path), asf) {
        (Some(Format::Bvh), None) => Skeleton::Inside,
        (Some(Format::Bvh), Some(_)) => {
            return Err(MocapError::parameter("an ASF skeleton is only for AMC files, not BVH").at_line(path, None))
        }
        (Some(Format::Amc), Some(asf)) => Skeleton::Asf(Ok(entry(asf))),
        (Some(Format::Amc), None) => Skeleton::Asf(find_asf(path).map(|asf| entry(&asf))),
        (None, _) => {
            return Err(
                MocapError::parameter("not a motion file: expected a .bvh or .amc extension").at_line(path, None)
            )
        }
    };
    Ok(Job { motion: entry(path), skeleton })
}

fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

/// The last component of a `/`-separated path.
fn base_name(relative: &str) -> &str {
    relative.rsplit('/').next().unwrap_or(relative)
}

/// The pairing rule, on names: among the (sorted) ASF file names of an AMC's folder, the one
/// named by the AMC's subject prefix (`walk_01.amc` -> `walk.asf`, `01_02.amc` -> `01.asf`), else
/// the only one. Returns its index; `folder` names the folder in errors.
fn pick_asf(amc_name: &str, asf_names: &[&str], folder: &dyn std::fmt::Display) -> Result<usize, String> {
    let stem = |name: &str| Path::new(name).file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
    let amc_stem = stem(amc_name);
    let subject = amc_stem.split('_').next().unwrap_or(&amc_stem);
    let named = asf_names.iter().position(|asf| stem(asf).eq_ignore_ascii_case(subject));
    match (named, asf_names.len()) {
        (Some(index), _) => Ok(index),
        (None, 1) => Ok(0),
        (None, 0) => Err(format!("no ASF skeleton in {folder} for this AMC file (give --asf)")),
        (None, several) => {
            Err(format!("{several} ASF skeletons in {folder} and none is named {subject}.asf; give --asf"))
        }
    }
}

/// The skeleton of an AMC file on disk: in its folder, by the rule of `pick_asf`.
pub fn find_asf(amc: &Path) -> Result<PathBuf, String> {
    let folder = amc.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut asfs: Vec<(String, PathBuf)> = std::fs::read_dir(folder)
        .map_err(|e| format!("cannot list {} to find its ASF skeleton: {e}", folder.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| has_extension(p, "asf") && p.is_file())
        .map(|p| (file_name(&p), p))
        .collect();
    asfs.sort();
    let names: Vec<&str> = asfs.iter().map(|(name, _)| name.as_str()).collect();
    let index = pick_asf(&file_name(amc), &names, &folder.display())?;
    Ok(asfs.swap_remove(index).1)
}

/// Extracts every BVH and AMC file under `root` in parallel: `root` is a folder (walked
/// recursively, zip archives in it walked like folders), a zip archive, or one motion file.
/// AMC files pair with an ASF of their folder (zip folder) by the rule of [`find_asf`];
/// `frame_rates` (matched on paths relative to `root`) override the files' frame rates.
/// `on_file` is called with each file's relative path as it finishes (for a progress bar).
/// The report is the same whatever the thread count.
pub fn extract_tree(
    root: &Path,
    options: &ExtractOptions,
    frame_rates: &FrameRates,
    on_file: &(dyn Fn(&str) + Sync),
) -> TreeReport {
    let mut jobs = Vec::new();
    let mut skipped = Vec::new();
    let mut walk = Walk::default();
    if !root.is_dir() && archive::is_zip(root) {
        collect_archive(root, "", &mut jobs, &mut skipped);
    } else if !root.is_dir() && format_of(root).is_some() {
        match file_job(root, None) {
            Ok(job) => jobs.push(job),
            Err(e) => skipped.push(e),
        }
    } else {
        collect_folder(root, "", &mut walk, &mut jobs, &mut skipped);
    }
    jobs.sort_by(|a, b| a.motion.location.key().cmp(&b.motion.location.key()));
    let results: Vec<Result<ExtractedFile, MocapError>> = jobs
        .par_iter()
        .map_init(Archives::default, |archives, job| {
            let result = job.read(archives, options, frame_rates);
            on_file(&job.motion.relative);
            result
        })
        .collect();
    let mut extracted = Vec::new();
    for result in results {
        match result {
            Ok(file) => extracted.push(file),
            Err(e) => skipped.push(e),
        }
    }
    skipped.sort_by(|a, b| (&a.path, &a.member).cmp(&(&b.path, &b.member)));
    TreeReport { extracted, skipped, walked_once: walk.repeated }
}

/// The folders a walk has entered, by identity (device and inode), and those it met again.
#[derive(Default)]
struct Walk {
    entered: std::collections::BTreeSet<(u64, u64)>,
    repeated: Vec<PathBuf>,
}

impl Walk {
    /// Whether `dir` is entered for the first time (a folder whose identity cannot be read is
    /// entered, and its listing then fails as usual).
    fn enter(&mut self, dir: &Path) -> bool {
        let Some(identity) = folder_identity(dir) else { return true };
        let first = self.entered.insert(identity);
        if !first {
            self.repeated.push(dir.to_path_buf());
        }
        first
    }
}

#[cfg(unix)]
fn folder_identity(dir: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(dir).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn folder_identity(dir: &Path) -> Option<(u64, u64)> {
    use std::hash::{Hash, Hasher};
    let canonical = std::fs::canonicalize(dir).ok()?;
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    canonical.hash(&mut hasher);
    Some((0, hasher.finish()))
}

/// The motion files under `dir` (relative paths starting with `prefix`), recursively;
/// unreadable folders are reported as skipped.
fn collect_folder(dir: &Path, prefix: &str, walk: &mut Walk, jobs: &mut Vec<Job>, skipped: &mut Vec<MocapError>) {
    if !walk.enter(dir) {
        return;
    }
    let cannot_list = |e: std::io::Error| MocapError::new(Io, format!("cannot list folder: {e}")).at_line(dir, None);
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) => return skipped.push(cannot_list(e)),
    };
    let mut motions = Vec::new();
    let mut asfs = Vec::new();
    let mut paths = Vec::new();
    for entry in entries {
        match entry {
            Ok(entry) => paths.push(entry.path()),
            Err(e) => skipped.push(cannot_list(e)),
        }
    }
    // In name order, so that which path reaches a folder first (and is walked) is always the same.
    paths.sort();
    for path in paths {
        let relative = format!("{prefix}{}", file_name(&path));
        if path.is_dir() {
            collect_folder(&path, &format!("{relative}/"), walk, jobs, skipped);
        } else if !path.is_file() {
            // A FIFO, a socket or a device: reading it could block or never end.
            continue;
        } else if archive::is_zip(&path) {
            collect_archive(&path, &format!("{relative}/"), jobs, skipped);
        } else if has_extension(&path, "asf") {
            asfs.push(Entry { location: Location::File(path), relative });
        } else if format_of(&path).is_some() {
            motions.push(Entry { location: Location::File(path), relative });
        }
    }
    asfs.sort_by(|a, b| a.relative.cmp(&b.relative));
    push_jobs(motions, &asfs, &dir.display(), jobs);
}

/// The motion members of the zip archive `zip` (relative paths starting with `prefix`), each
/// zip folder paired like a folder on disk.
fn collect_archive(zip: &Path, prefix: &str, jobs: &mut Vec<Job>, skipped: &mut Vec<MocapError>) {
    let (names, refused) = match archive::list(zip) {
        Ok(listed) => listed,
        Err(e) => return skipped.push(e),
    };
    skipped.extend(refused);
    let mut folders: BTreeMap<&str, (Vec<Entry>, Vec<Entry>)> = BTreeMap::new();
    for name in &names {
        let folder = name.rsplit_once('/').map_or("", |(folder, _)| folder);
        let entry = Entry {
            location: Location::Member { archive: zip.to_path_buf(), name: name.clone() },
            relative: format!("{prefix}{name}"),
        };
        let (motions, asfs) = folders.entry(folder).or_default();
        if has_extension(Path::new(name), "asf") {
            asfs.push(entry);
        } else if format_of(Path::new(name)).is_some() {
            motions.push(entry);
        }
    }
    for (folder, (motions, asfs)) in folders {
        let shown = match folder {
            "" => zip.display().to_string(),
            folder => format!("{}:{folder}", zip.display()),
        };
        push_jobs(motions, &asfs, &shown, jobs);
    }
}

/// The jobs of one folder's motion files, each AMC paired with one of the folder's `asfs` (sorted).
fn push_jobs(motions: Vec<Entry>, asfs: &[Entry], folder: &dyn std::fmt::Display, jobs: &mut Vec<Job>) {
    let names: Vec<&str> = asfs.iter().map(|asf| base_name(&asf.relative)).collect();
    for motion in motions {
        let name = base_name(&motion.relative);
        let skeleton = match format_of(Path::new(name)) {
            Some(Format::Amc) => Skeleton::Asf(pick_asf(name, &names, folder).map(|index| asfs[index].clone())),
            _ => Skeleton::Inside,
        };
        jobs.push(Job { motion, skeleton });
    }
}
