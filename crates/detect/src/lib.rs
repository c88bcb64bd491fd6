//! A pose detector over a video or a folder of images: MediaPipe Pose (its `mediapipe` Python
//! package, 0.10.21, which carries its models and runs offline), driven by a small script that this
//! crate carries and runs in a temporary folder. The script writes MediaPipe's landmarks, which
//! [`pointlight_import`] turns into a pose2d document, so that a detection and an imported
//! detector file take one path.
#![warn(missing_docs)]

use pointlight_fileio::input::{read_text, Content};
use pointlight_import::{ImportError, Options as ImportOptions, Person};
use pointlight_skeleton::pose2d;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The package the script needs, as `pip install` takes it.
pub const PACKAGE: &str = "mediapipe==0.10.21";

/// Extensions (lower case) of the images a folder's frames may be.
pub const IMAGE_EXTENSIONS: [&str; 7] = ["png", "jpg", "jpeg", "bmp", "tif", "tiff", "webp"];

const SCRIPT: &str = include_str!("detect.py");

/// Exit codes of the script (see its docstring).
const EXIT_MISSING: i32 = 3;
const EXIT_UNREADABLE: i32 = 4;
const EXIT_MODEL: i32 = 5;

/// A detection to run.
#[derive(Clone, Debug)]
pub struct Request {
    /// The input as the user named it (a video, or a folder of images), for messages.
    pub input: PathBuf,
    /// Its frames.
    pub frames: Frames,
    /// Detect on every n-th frame (1: all); the others are left out, their numbers kept.
    pub every: usize,
    /// The Python interpreter that has [`PACKAGE`].
    pub python: PathBuf,
    /// Joints below this detector confidence become missing.
    pub min_confidence: f64,
    /// The frame rate to record (a folder of images has none of its own).
    pub fps: Option<f64>,
    /// A pixel (x, y) on the person to follow, where they first appear: each frame is searched
    /// around them alone. `None`: the largest person of the first frame that shows anyone.
    pub person: Option<[f64; 2]>,
}

/// What a detection gives.
#[derive(Clone, Debug)]
pub struct Detected {
    /// The annotations: one person, 12 joints with confidences, frames numbered as in the input.
    pub document: pose2d::Document,
    /// Frames detected on.
    pub frames: usize,
    /// Of those, frames where the detector found nobody (12 missing points each).
    pub empty_frames: usize,
}

/// Why a detection failed.
#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    /// The interpreter or its `mediapipe` package is missing.
    #[error("the pose detector is not installed: {reason}. Install it with `{python} -m pip install {PACKAGE}` (or give the interpreter that has it with --python)", python = python.display())]
    NotInstalled {
        /// The interpreter tried.
        python: PathBuf,
        /// What failed.
        reason: String,
    },
    /// The input (a video, an image, a folder) cannot be used.
    #[error(transparent)]
    Input(#[from] ImportError),
    /// The detector's model fails to load or to run.
    #[error("the pose detector fails: {0}")]
    Model(String),
    /// The script failed in a way it does not name (its last words).
    #[error("the pose detector stopped unexpectedly ({how}): {message}")]
    Crashed {
        /// How it ended: "exit code 1", "killed by signal 11".
        how: String,
        /// The end of what it printed.
        message: String,
    },
}

/// The frames to detect in.
#[derive(Clone, Debug, PartialEq)]
pub enum Frames {
    /// A video file: its frames as decoded.
    Video(PathBuf),
    /// Images: frame n is the n-th.
    Images(Vec<PathBuf>),
}

impl Frames {
    /// The frames of `input`: a video file as it is, a folder as its images
    /// ([`IMAGE_EXTENSIONS`]) in name order; a folder with none is refused.
    pub fn of(input: &Path) -> Result<Frames, ImportError> {
        let io = |e: &std::io::Error| ImportError::read(e).with_path(input);
        if !input.is_dir() {
            std::fs::metadata(input).map_err(|e| io(&e))?;
            return Ok(Frames::Video(input.to_path_buf()));
        }
        let mut images = Vec::new();
        for entry in std::fs::read_dir(input).map_err(|e| io(&e))? {
            let path = entry.map_err(|e| io(&e))?.path();
            let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
            if path.is_file() && ext.is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.as_str())) {
                images.push(path);
            }
        }
        if images.is_empty() {
            let m = format!("the folder has no images ({})", IMAGE_EXTENSIONS.join(", "));
            return Err(ImportError::value(m).with_path(input));
        }
        images.sort();
        Ok(Frames::Images(images))
    }
}

/// How a process ended, in words: "exit code 1", "killed by signal 11".
fn ended(code: Option<i32>, status: &std::process::ExitStatus) -> String {
    #[cfg(unix)]
    if let Some(signal) = std::os::unix::process::ExitStatusExt::signal(status) {
        return format!("killed by signal {signal}");
    }
    match code {
        Some(code) => format!("exit code {code}"),
        None => format!("{status}"),
    }
}

/// Runs the detector on `request.input`; `progress(done, total)` hears of each frame detected.
/// Nothing is written: the caller writes the document once it has it.
pub fn detect(request: &Request, progress: &mut dyn FnMut(usize, usize)) -> Result<Detected, DetectError> {
    if request.every == 0 {
        return Err(ImportError::parameter("--every must be at least 1").into());
    }
    let work =
        pointlight_fileio::Scratch::new().map_err(|e| DetectError::Model(format!("no temporary folder: {e}")))?;
    let [script, job, landmarks, reason] =
        ["detect.py", "request.json", "landmarks.json", "error.txt"].map(|name| work.path().join(name));
    let mut spec = serde_json::json!({ "every": request.every });
    if let Some(person) = request.person {
        spec["person"] = person.to_vec().into();
    }
    match &request.frames {
        Frames::Video(path) => spec["video"] = path.display().to_string().into(),
        Frames::Images(paths) => {
            spec["images"] = paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().into()
        }
    }
    let write = |path: &Path, text: &str| {
        std::fs::write(path, text).map_err(|e| DetectError::Model(format!("cannot write {}: {e}", path.display())))
    };
    write(&script, SCRIPT)?;
    write(&job, &spec.to_string())?;
    let not_installed = |reason: String| DetectError::NotInstalled { python: request.python.clone(), reason };
    let mut child = Command::new(&request.python)
        .arg(&script)
        .arg(&job)
        .arg(&landmarks)
        .arg(&reason)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| not_installed(format!("{} cannot be run ({e})", request.python.display())))?;
    let mut said = Vec::new();
    if let Some(stderr) = child.stderr.take() {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            match parse_progress(&line) {
                Some((done, total)) => progress(done, total),
                // MediaPipe's own logging is noise unless the script fails.
                None => said.push(line),
            }
        }
    }
    let status = child.wait().map_err(|e| DetectError::Model(format!("waiting for the detector: {e}")))?;
    // The script's own reason, in a file of its own: MediaPipe's logging on stderr may cut into a line.
    let last = read_text(&reason, Content::Text).unwrap_or_default().trim().to_string();
    match status.code() {
        Some(0) => {}
        Some(EXIT_MISSING) => return Err(not_installed(last)),
        Some(EXIT_UNREADABLE) => return Err(unreadable(&last, &request.input).into()),
        Some(EXIT_MODEL) => return Err(DetectError::Model(last)),
        code => {
            let tail = said.iter().rev().take(5).rev().cloned().collect::<Vec<_>>().join(" | ");
            return Err(DetectError::Crashed { how: ended(code, &status), message: tail });
        }
    }
    let text = read_text(&landmarks, Content::Text).map_err(|e| DetectError::Crashed {
        how: "exit code 0".into(),
        message: format!("no landmarks written: {e}"),
    })?;
    let detections = pointlight_import::mediapipe::parse(&text, &request.input, None)?;
    // The script numbers the frames it read; one beyond the folder's images is no frame of it.
    if let (Frames::Images(paths), Some(last)) = (&request.frames, detections.frames.last()) {
        if last.frame >= paths.len() as u64 {
            let message = format!("it reported frame {} of a folder of {} images", last.frame, paths.len());
            return Err(DetectError::Crashed { how: "exit code 0".into(), message });
        }
    }
    let options = ImportOptions {
        min_confidence: Some(request.min_confidence),
        person: Person::Largest,
        fps: request.fps,
        image_size: None,
    };
    let frames = detections.frames.len();
    let imported = pointlight_import::build(&request.input, detections, &options, request.min_confidence)?;
    Ok(Detected { document: imported.document, frames, empty_frames: imported.empty_frames })
}

/// `progress DONE TOTAL` from the script.
fn parse_progress(line: &str) -> Option<(usize, usize)> {
    let mut words = line.strip_prefix("progress ")?.split(' ');
    Some((words.next()?.parse().ok()?, words.next()?.parse().ok()?))
}

/// The script's "FILE: frame N: what" as an input error naming the file and the frame.
fn unreadable(message: &str, input: &Path) -> ImportError {
    let (file, rest) = message.split_once(": ").map_or((input.to_path_buf(), message), |(f, r)| (PathBuf::from(f), r));
    match rest.strip_prefix("frame ").and_then(|r| r.split_once(": ")) {
        Some((frame, what)) if frame.parse::<u64>().is_ok() => {
            ImportError::value(what).at_place(file, Some(format!("frame {frame}")))
        }
        _ => ImportError::value(rest).with_path(file),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_lines_are_read_and_others_are_not() {
        assert_eq!(parse_progress("progress 3 10"), Some((3, 10)));
        assert_eq!(parse_progress("progress 3"), None);
        assert_eq!(parse_progress("W0000 progress 3 10"), None);
    }

    #[test]
    fn an_undecodable_frame_is_named_with_its_file() {
        let e = unreadable("/a/b.mp4: frame 12: cannot be decoded", Path::new("/a/b.mp4"));
        assert_eq!(e.path.as_deref(), Some(Path::new("/a/b.mp4")));
        assert!(e.to_string().contains("frame 12"), "{e}");
        let e = unreadable("/a/x.png: not a video", Path::new("/a"));
        assert_eq!(e.path.as_deref(), Some(Path::new("/a/x.png")));
    }

    #[test]
    fn a_folder_lists_its_images_in_name_order_and_refuses_none() {
        let dir = tempfile::tempdir().unwrap();
        assert!(Frames::of(dir.path()).unwrap_err().to_string().contains("no images"));
        for name in ["b.PNG", "a.jpg", "notes.txt", "c.webp"] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        let names = |f: Frames| match f {
            Frames::Images(p) => p.iter().map(|p| p.file_name().unwrap().to_str().unwrap().to_string()).collect(),
            Frames::Video(_) => Vec::new(),
        };
        assert_eq!(names(Frames::of(dir.path()).unwrap()), ["a.jpg", "b.PNG", "c.webp"]);
        assert!(Frames::of(&dir.path().join("missing.mp4")).is_err());
    }
}
