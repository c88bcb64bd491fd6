//! The annotation state: which frames are chosen, and each joint's state in each frame.
//!
//! Two files hold it, both written atomically after every change:
//! - the pose2d output, with the frames whose 12 joints are all decided (clicked or not visible,
//!   the latter written as `null`; a frame with a copied point not yet confirmed is not complete);
//! - the session sidecar `<output>.session.json`, with the selection, the image size and every
//!   touched frame including half-done ones (`"pending"` joints), so that a crash or Ctrl-C loses
//!   at most the change being written.
//!
//! Both also hold the depth signs the user fixed in a frame (pose2d's `depth_signs`).
//!
//! Reopening the same output resumes from the sidecar, else from the pose2d file alone.

use crate::{AnnotateError, Source};
use pointlight_fileio::input::{read_text, Content};
use pointlight_fileio::{remove_output, write_atomic};
use pointlight_skeleton::pose2d::{self, DepthSign, DepthSigns, Point, SignsByName};
use pointlight_skeleton::ranges::{CONFIDENCE, FPS, FRAME_COUNT, IMAGE_SIZE, PIXELS};
use pointlight_skeleton::InputErrorKind::{Io, Parameter, Syntax, Value, Version};
use pointlight_skeleton::{Joint, Segment, JOINT_COUNT, SEGMENT_COUNT};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The only sidecar format version this build reads and writes.
pub const SESSION_VERSION: u32 = 1;

/// The frame rate when neither the command line nor a saved session gives one: a video's
/// sampling rate, or the rate of an image folder's pictures (the ffmpeg line of
/// [`crate::conversion_hint`] extracts them at this rate). Written into the pose2d either way, so
/// that `reconstruct` does not assume another.
pub const DEFAULT_ANNOTATION_FPS: f64 = 10.0;

/// Where a session's frame rate came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FpsSource {
    /// `--fps`.
    Flag,
    /// The resumed sidecar or pose2d file.
    Saved,
    /// [`DEFAULT_ANNOTATION_FPS`].
    Default,
}

/// One joint in one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawJoint", into = "RawJoint")]
pub enum JointState {
    /// Not decided yet.
    Pending,
    /// Decided: not visible in this frame (`null` in pose2d).
    Hidden,
    /// Clicked at (u, v) pixels, u right and v down from the image's top-left corner.
    Clicked([f64; 2]),
    /// Copied from another frame, or placed by a detector (with its confidence), and not yet moved
    /// or confirmed: not decided, so that a stale copy is never saved as a click.
    Copied([f64; 2], Option<f64>),
}

impl JointState {
    /// Whether the joint is settled: clicked or not visible.
    pub fn is_decided(self) -> bool {
        matches!(self, JointState::Clicked(_) | JointState::Hidden)
    }
}

/// The file form of a joint: `[u, v]`, `{"copied": [u, v], "confidence"?: c}`, `"hidden"` or
/// `"pending"` (the page sends the same).
#[derive(Clone, Serialize, Deserialize)]
#[serde(untagged)]
enum RawJoint {
    Point([f64; 2]),
    Copied {
        copied: [f64; 2],
        #[serde(default, skip_serializing_if = "Option::is_none")]
        confidence: Option<f64>,
    },
    Word(String),
}

/// A point within the pose2d reader's range ([`PIXELS`]), so that what the page posts is what
/// `reconstruct` reads back.
fn checked_point(uv: [f64; 2]) -> Result<[f64; 2], String> {
    PIXELS.check_each(&["u", "v"], uv).map_err(|m| format!("a point's {m}"))?;
    Ok(uv)
}

/// An image size (if known) and a video's frame count (if known) within the pose2d reader's
/// ranges and [`FRAME_COUNT`].
fn checked_media(image_size: Option<[f64; 2]>, frame_count: Option<u64>) -> Result<(), String> {
    IMAGE_SIZE
        .check_each(&["width", "height"], image_size.into_iter().flatten())
        .map_err(|m| format!("image_size {m}"))?;
    if let Some(n) = frame_count {
        FRAME_COUNT.check(n as f64).map_err(|m| format!("frame_count {m}"))?;
    }
    Ok(())
}

impl TryFrom<RawJoint> for JointState {
    type Error = String;
    fn try_from(raw: RawJoint) -> Result<JointState, String> {
        match raw {
            RawJoint::Point(uv) => Ok(JointState::Clicked(checked_point(uv)?)),
            RawJoint::Copied { copied, confidence } => {
                if let Some(c) = confidence {
                    CONFIDENCE.check(c).map_err(|m| format!("a copied point's confidence {m}"))?;
                }
                Ok(JointState::Copied(checked_point(copied)?, confidence))
            }
            RawJoint::Word(w) if w == "pending" => Ok(JointState::Pending),
            RawJoint::Word(w) if w == "hidden" => Ok(JointState::Hidden),
            RawJoint::Word(w) => {
                Err(format!("a joint is [u, v], {{\"copied\": [u, v]}}, \"hidden\" or \"pending\", got \"{w}\""))
            }
        }
    }
}

impl From<JointState> for RawJoint {
    fn from(state: JointState) -> RawJoint {
        match state {
            JointState::Pending => RawJoint::Word("pending".into()),
            JointState::Hidden => RawJoint::Word("hidden".into()),
            JointState::Clicked(uv) => RawJoint::Point(uv),
            JointState::Copied(copied, confidence) => RawJoint::Copied { copied, confidence },
        }
    }
}

/// A change the page posts, parsed from its JSON body (a point is range-checked as the pose2d
/// reader checks it); [`Session::apply`] checks the rest against the session and makes it.
#[derive(Clone, Debug, PartialEq)]
#[expect(clippy::large_enum_variant, reason = "one short-lived value per request")]
pub enum Change {
    /// `POST /api/media`.
    Media(MediaChange),
    /// `POST /api/frame`.
    Frame(FrameChange),
    /// `POST /api/depth-sign`.
    DepthSign(DepthSignChange),
}

/// The body of `POST /api/media`: the picture size, and a video's frame count at the chosen fps.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MediaChange {
    /// Width and height in pixels.
    pub image_size: [f64; 2],
    /// Frames of a video (an image folder's count is its number of files).
    pub frame_count: Option<u64>,
}

/// The body of `POST /api/frame`: one frame's 12 joints.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameChange {
    /// The frame's number in the source.
    pub frame: u64,
    /// The joints in [`Joint::ALL`] order.
    pub joints: [JointState; JOINT_COUNT],
}

/// The body of `POST /api/depth-sign`: fix one segment's depth sign in one complete frame, or
/// (`sign` null) let the reconstruction choose it again.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthSignChange {
    /// The frame's number in the source.
    pub frame: u64,
    /// The segment's canonical name.
    pub segment: String,
    /// The sign to keep, or `None` to release it.
    pub sign: Option<DepthSign>,
}

fn body<B: for<'de> Deserialize<'de>>(json: &[u8]) -> Result<B, String> {
    serde_json::from_slice(json).map_err(|e| format!("bad request body: {e}"))
}

impl Change {
    /// The body of `POST /api/media`.
    pub fn media_from_json(json: &[u8]) -> Result<Change, String> {
        body(json).map(Change::Media)
    }

    /// The body of `POST /api/frame`.
    pub fn frame_from_json(json: &[u8]) -> Result<Change, String> {
        body(json).map(Change::Frame)
    }

    /// The body of `POST /api/depth-sign`.
    pub fn depth_sign_from_json(json: &[u8]) -> Result<Change, String> {
        body(json).map(Change::DepthSign)
    }
}

/// Which frames are annotated: frame numbers 0, every, 2·every, ... below the source's frame count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selection {
    /// Step between annotated frame numbers (1: every frame).
    pub every: u64,
    /// For a video, its sampling rate (frame n is at t = n / fps); for images, the rate they were
    /// taken at. Written as pose2d's `fps`.
    pub fps: f64,
}

impl Selection {
    /// The selected frame numbers below `count`.
    pub fn frames(&self, count: u64) -> impl Iterator<Item = u64> {
        (0..count).step_by(usize::try_from(self.every).unwrap_or(usize::MAX))
    }

    /// Whether frame `n` is one of [`Self::frames`] of `count`, without listing them.
    pub fn holds(&self, n: u64, count: u64) -> bool {
        n < count && n.is_multiple_of(self.every)
    }
}

/// How far a session is: frames whose 12 joints are decided, and touched frames that are not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Frames whose 12 joints are all decided.
    pub complete: usize,
    /// Touched frames with some joint still pending.
    pub half_done: usize,
}

/// `<output>.session.json`, beside the output.
pub fn sidecar_path(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_owned();
    name.push(".session.json");
    PathBuf::from(name)
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SessionFile<'a> {
    version: u32,
    /// The source's canonical path: a session is not resumed on another video or folder.
    source: PathBuf,
    every: u64,
    fps: Option<f64>,
    image_size: Option<[f64; 2]>,
    frame_count: Option<u64>,
    joints: Vec<String>,
    frames: SavedFrames<'a>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    depth_signs: Vec<FixedFrame>,
}

/// The depth signs fixed in one frame, as the sidecar holds them.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FixedFrame {
    frame: u64,
    signs: SignsByName,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SavedFrame {
    frame: u64,
    joints: [JointState; JOINT_COUNT],
}

/// The saved frames by number, filled as the list is read (no second copy of them), a frame
/// listed twice refused.
struct SavedFrames<'a>(Cow<'a, BTreeMap<u64, [JointState; JOINT_COUNT]>>);

impl Serialize for SavedFrames<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.iter().map(|(&frame, &joints)| SavedFrame { frame, joints }))
    }
}

impl<'de> Deserialize<'de> for SavedFrames<'_> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct List;
        impl<'de> serde::de::Visitor<'de> for List {
            type Value = SavedFrames<'static>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a list of frames")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<SavedFrames<'static>, A::Error> {
                let mut frames = BTreeMap::new();
                while let Some(f) = seq.next_element::<SavedFrame>()? {
                    if frames.insert(f.frame, f.joints).is_some() {
                        return Err(serde::de::Error::custom(format!("frame {} is listed twice", f.frame)));
                    }
                }
                Ok(SavedFrames(Cow::Owned(frames)))
            }
        }
        deserializer.deserialize_seq(List)
    }
}

/// What was resumed from disk before the command-line flags are applied.
struct Saved {
    every: Option<u64>,
    fps: Option<f64>,
    image_size: Option<[f64; 2]>,
    frame_count: Option<u64>,
    frames: BTreeMap<u64, [JointState; JOINT_COUNT]>,
    depth_signs: BTreeMap<u64, DepthSigns>,
}

/// The joints decided so far, with what the pose2d output needs; saved after every change.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    output: PathBuf,
    source: PathBuf,
    video: bool,
    selection: Selection,
    fps_source: FpsSource,
    image_size: Option<[f64; 2]>,
    /// Frames in the source: the number of images, or for a video as the page measured it.
    frame_count: Option<u64>,
    /// Every frame with at least one decided joint.
    frames: BTreeMap<u64, [JointState; JOINT_COUNT]>,
    /// Frames with a depth sign fixed: each is one of `frames`.
    depth_signs: BTreeMap<u64, DepthSigns>,
}

fn joint_names() -> Vec<String> {
    Joint::ALL.iter().map(|j| j.name().to_string()).collect()
}

fn valid_fps(fps: f64) -> bool {
    FPS.contains(fps)
}

impl Session {
    /// Resumes the session of `output` (sidecar first, else the pose2d file) or starts a new one.
    /// `every` and `fps` override the saved selection, except that for a video a different `fps`
    /// is refused (it would change which picture the saved frame numbers mean; an image folder's
    /// frame n is its n-th image whatever the rate).
    pub fn open(
        source: &Source,
        output: &Path,
        every: Option<u64>,
        fps: Option<f64>,
    ) -> Result<Session, AnnotateError> {
        let bad_flag = AnnotateError::parameter;
        if every == Some(0) {
            return Err(bad_flag("--every must be at least 1".into()));
        }
        if let Some(f) = fps.filter(|f| !valid_fps(*f)) {
            return Err(bad_flag(format!("--fps must be {FPS}, got {f:?}")));
        }
        // Found now rather than at the first click, whose save would fail.
        if output.parent().is_some_and(|d| !d.as_os_str().is_empty() && !d.is_dir()) {
            return Err(bad_flag("the output's folder does not exist".into()));
        }
        check_writable(output)?;
        let canonical =
            std::fs::canonicalize(source.path()).map_err(|e| AnnotateError::read(&e).in_file(source.path(), None))?;
        let sidecar = sidecar_path(output);
        let (saved, saved_in) = if sidecar.exists() {
            (read_sidecar(&sidecar, &canonical)?, sidecar)
        } else if output.exists() {
            (read_pose2d(output)?, output.to_path_buf())
        } else {
            let (frames, depth_signs) = (BTreeMap::new(), BTreeMap::new());
            (Saved { every: None, fps: None, image_size: None, frame_count: None, frames, depth_signs }, sidecar)
        };
        if let (Some(given), Some(was), true) = (fps, saved.fps, source.is_video()) {
            if given != was {
                let m =
                    format!("was annotated at {was} fps; run again with --fps {was}, or choose another output file");
                return Err(AnnotateError::parameter(m).in_file(saved_in, None));
            }
        }
        let (fps, fps_source) = match (fps, saved.fps) {
            (Some(given), _) => (given, FpsSource::Flag),
            (None, Some(was)) => (was, FpsSource::Saved),
            (None, None) => (DEFAULT_ANNOTATION_FPS, FpsSource::Default),
        };
        let frame_count = source.frame_count().or(saved.frame_count);
        if let (Some(count), Some(&last)) = (frame_count, saved.frames.keys().next_back()) {
            if last >= count {
                let what = if source.is_video() { "frames (as the page measured it)" } else { "images" };
                let m = format!("holds frame {last}, but {} has only {count} {what}", source.path().display());
                return Err(AnnotateError::value(m).in_file(saved_in, None));
            }
        }
        Ok(Session {
            output: output.to_path_buf(),
            source: canonical,
            video: source.is_video(),
            selection: Selection { every: every.or(saved.every).unwrap_or(1), fps },
            fps_source,
            image_size: saved.image_size,
            frame_count,
            frames: saved.frames,
            depth_signs: saved.depth_signs,
        })
    }

    /// The pose2d file the session writes.
    pub fn output(&self) -> &Path {
        &self.output
    }

    /// Which frames are annotated.
    pub fn selection(&self) -> Selection {
        self.selection
    }

    /// Where the frame rate came from.
    pub fn fps_source(&self) -> FpsSource {
        self.fps_source
    }

    /// Width and height in pixels, once known.
    pub fn image_size(&self) -> Option<[f64; 2]> {
        self.image_size
    }

    /// The source's frame count, once known (a video's is reported by the page).
    pub fn frame_count(&self) -> Option<u64> {
        self.frame_count
    }

    /// The frames the page steps through: the selection, plus any saved frame outside it (from an
    /// earlier run with another `--every`), in increasing order.
    pub fn frame_numbers(&self) -> Vec<u64> {
        let mut all: Vec<u64> = self.selection.frames(self.frame_count.unwrap_or(0)).collect();
        all.extend(self.frames.keys());
        all.sort_unstable();
        all.dedup();
        all
    }

    /// The joints of frame `n`, all pending when untouched.
    pub fn frame(&self, n: u64) -> [JointState; JOINT_COUNT] {
        self.frames.get(&n).copied().unwrap_or([JointState::Pending; JOINT_COUNT])
    }

    /// Frames with at least one decided joint.
    pub fn touched(&self) -> impl Iterator<Item = (u64, &[JointState; JOINT_COUNT])> {
        self.frames.iter().map(|(n, j)| (*n, j))
    }

    /// How far the session is.
    pub fn progress(&self) -> Progress {
        let complete = self.frames.values().filter(|joints| joints.iter().all(|j| j.is_decided())).count();
        Progress { complete, half_done: self.frames.len() - complete }
    }

    /// What the page measured: the picture size, and for a video the number of frames at `fps`.
    pub fn set_media(&mut self, image_size: [f64; 2], video_frames: Option<u64>) -> Result<(), String> {
        checked_media(Some(image_size), video_frames)?;
        self.image_size = Some(image_size);
        if self.video {
            match (video_frames, self.frames.keys().next_back()) {
                (Some(n), Some(&last)) if last >= n => {
                    return Err(format!("frame_count {n} leaves out frame {last}, which holds clicks"))
                }
                (Some(n), _) if n > 0 => self.frame_count = Some(n),
                (other, _) => return Err(format!("a video needs a positive frame_count, got {other:?}")),
            }
        }
        Ok(())
    }

    /// Fills each selected frame (a multiple of `every`) that is not yet touched with a detector's
    /// points as points to confirm, with their confidences; a joint not found stays pending, and a
    /// frame with none found stays untouched. Returns the number of frames filled; the caller saves.
    pub fn prefill(&mut self, detected: impl IntoIterator<Item = (u64, [Option<Point>; JOINT_COUNT])>) -> usize {
        let mut filled = 0;
        for (frame, points) in detected {
            // A video's frame count is unknown until the page reports it.
            let selected = self.selection.holds(frame, self.frame_count.unwrap_or(u64::MAX));
            if !selected || self.frames.contains_key(&frame) || points.iter().all(Option::is_none) {
                continue;
            }
            let joints = points.map(|p| p.map_or(JointState::Pending, |p| JointState::Copied(p.uv, p.confidence)));
            self.frames.insert(frame, joints);
            filled += 1;
        }
        filled
    }

    /// Replaces the joints of one frame of [`Self::frame_numbers`].
    pub fn set_frame(&mut self, frame: u64, joints: [JointState; JOINT_COUNT]) -> Result<(), String> {
        if !self.selection.holds(frame, self.frame_count.unwrap_or(0)) && !self.frames.contains_key(&frame) {
            return Err(format!("frame {frame} is not one of the frames being annotated"));
        }
        if joints.iter().all(|j| *j == JointState::Pending) {
            self.frames.remove(&frame);
            self.depth_signs.remove(&frame);
        } else {
            self.frames.insert(frame, joints);
        }
        Ok(())
    }

    /// Fixes `segment`'s depth sign in `frame` (a frame whose 12 joints are decided), or with
    /// `None` releases it.
    pub fn set_depth_sign(&mut self, frame: u64, segment: Segment, sign: Option<DepthSign>) -> Result<(), String> {
        if !self.frames.get(&frame).is_some_and(|joints| joints.iter().all(|j| j.is_decided())) {
            return Err(format!("frame {frame} does not have all 12 joints decided: there is no 3D pose to fix"));
        }
        let signs = self.depth_signs.entry(frame).or_insert([None; SEGMENT_COUNT]);
        signs[segment.index()] = sign;
        if signs.iter().all(Option::is_none) {
            self.depth_signs.remove(&frame);
        }
        Ok(())
    }

    /// The frames with a depth sign fixed, and their signs.
    pub fn depth_signs(&self) -> impl Iterator<Item = (u64, &DepthSigns)> {
        self.depth_signs.iter().map(|(n, s)| (*n, s))
    }

    /// Makes a change the page posted.
    pub fn apply(&mut self, change: Change) -> Result<(), String> {
        match change {
            Change::Media(MediaChange { image_size, frame_count }) => self.set_media(image_size, frame_count),
            Change::Frame(FrameChange { frame, joints }) => self.set_frame(frame, joints),
            Change::DepthSign(DepthSignChange { frame, segment, sign }) => {
                let named = Segment::from_name(&segment).ok_or_else(|| format!("unknown segment {segment:?}"))?;
                self.set_depth_sign(frame, named, sign)
            }
        }
    }

    /// The frames whose 12 joints are all decided, as pose2d; `None` while there is none.
    pub fn to_pose2d(&self) -> Option<pose2d::Document> {
        let frames: Vec<pose2d::Frame> = self
            .frames
            .iter()
            .filter(|(_, joints)| joints.iter().all(|j| j.is_decided()))
            .map(|(&frame, joints)| pose2d::Frame {
                frame,
                points: joints.map(|j| match j {
                    JointState::Clicked(uv) => Some(Point { uv, confidence: None }),
                    _ => None,
                }),
                depth_signs: self.depth_signs.get(&frame).copied().unwrap_or([None; SEGMENT_COUNT]),
            })
            .collect();
        (!frames.is_empty()).then_some(pose2d::Document {
            image_size: self.image_size,
            fps: Some(self.selection.fps),
            frames,
        })
    }

    /// Writes the sidecar, then the pose2d output, each atomically. With no complete frame the
    /// output is removed rather than left stale (pose2d cannot hold an empty frame list).
    pub fn save(&self) -> Result<(), AnnotateError> {
        let sidecar = sidecar_path(&self.output);
        let file = SessionFile {
            version: SESSION_VERSION,
            source: self.source.clone(),
            every: self.selection.every,
            fps: Some(self.selection.fps),
            image_size: self.image_size,
            frame_count: self.frame_count,
            joints: joint_names(),
            frames: SavedFrames(Cow::Borrowed(&self.frames)),
            depth_signs: self
                .depth_signs
                .iter()
                .map(|(&frame, &signs)| FixedFrame { frame, signs: SignsByName(signs) })
                .collect(),
        };
        write_atomic(&sidecar, |w| {
            serde_json::to_writer_pretty(&mut *w, &file)?;
            w.write_all(b"\n")
        })
        .map_err(|e| AnnotateError::new(Io, e.to_string()).in_file(&sidecar, None))?;
        let written = match self.to_pose2d() {
            Some(doc) => write_atomic(&self.output, |w| doc.write_json(w)),
            None => remove_output(&self.output),
        };
        written.map_err(|e| AnnotateError::new(Io, e.to_string()).in_file(&self.output, None))
    }
}

/// Whether saves can write `output` (and its sidecar) the way they do: a new file in its folder,
/// renamed over it.
fn check_writable(output: &Path) -> Result<(), AnnotateError> {
    pointlight_fileio::check_writable(output)
        .map_err(|e| AnnotateError::new(Io, format!("cannot be written: {e}")).in_file(output, None))
}

fn read_sidecar(path: &Path, source: &Path) -> Result<Saved, AnnotateError> {
    let err = |kind, m: String| AnnotateError::new(kind, m).in_file(path, None);
    let text = read_text(path, Content::Json).map_err(|e| AnnotateError::read(&e).in_file(path, None))?;
    let file: SessionFile<'static> =
        serde_json::from_str(&text).map_err(|e| err(Syntax, pointlight_skeleton::json::placed(&e)))?;
    if file.version != SESSION_VERSION {
        return Err(err(
            Version,
            format!("session version {} is not supported (this build reads {SESSION_VERSION})", file.version),
        ));
    }
    if file.joints != joint_names() {
        return Err(err(Syntax, format!("joints must be {:?} in this order", joint_names())));
    }
    if file.source != source {
        return Err(err(
            Parameter,
            format!(
                "is a session on {}, not {}; pass that source, or choose another output file",
                file.source.display(),
                source.display()
            ),
        ));
    }
    checked_media(file.image_size, file.frame_count).map_err(|m| err(Value, m))?;
    if file.every == 0 || file.fps.is_some_and(|f| !valid_fps(f)) {
        return Err(err(
            Value,
            format!("every must be at least 1 and fps positive, got {} and {:?}", file.every, file.fps),
        ));
    }
    let frames = file.frames.0.into_owned();
    let mut depth_signs = BTreeMap::new();
    for FixedFrame { frame, signs } in file.depth_signs {
        if !frames.contains_key(&frame) {
            return Err(err(Value, format!("depth_signs: frame {frame} is not one of the saved frames")));
        }
        if depth_signs.insert(frame, signs.0).is_some() {
            return Err(err(Value, format!("depth_signs: frame {frame} is listed twice")));
        }
    }
    Ok(Saved {
        every: Some(file.every),
        fps: file.fps,
        image_size: file.image_size,
        frame_count: file.frame_count,
        frames,
        depth_signs,
    })
}

/// Resumes from an output without sidecar. Detector confidences, if the file has any, are not kept:
/// a joint saved by this tool is a click.
fn read_pose2d(path: &Path) -> Result<Saved, AnnotateError> {
    let doc = pose2d::Document::read(path).map_err(|e| {
        let place = e.frame.map(|f| format!("frame {f}: ")).unwrap_or_default();
        AnnotateError::new(e.kind(), format!("{place}{}", e.message)).in_file(path, None)
    })?;
    let frames = doc
        .frames
        .iter()
        .map(|f| (f.frame, f.points.map(|p| p.map_or(JointState::Hidden, |p| JointState::Clicked(p.uv)))))
        .collect();
    let depth_signs = doc
        .frames
        .iter()
        .filter(|f| f.depth_signs.iter().any(Option::is_some))
        .map(|f| (f.frame, f.depth_signs))
        .collect();
    Ok(Saved { every: None, fps: doc.fps, image_size: doc.image_size, frame_count: None, frames, depth_signs })
}

#[cfg(test)]
mod tests {
    use super::*;
    use JointState::{Clicked, Copied, Hidden, Pending};

    struct Fixture {
        dir: tempfile::TempDir,
        images: Source,
        video: Source,
    }

    fn fixture() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let frames = dir.path().join("frames");
        std::fs::create_dir(&frames).unwrap();
        for i in 0..7 {
            std::fs::write(frames.join(format!("{i:03}.png")), b"png").unwrap();
        }
        std::fs::write(dir.path().join("clip.mp4"), b"mp4").unwrap();
        let images = Source::open(&frames).unwrap();
        let video = Source::open(&dir.path().join("clip.mp4")).unwrap();
        Fixture { dir, images, video }
    }

    fn complete(seed: f64) -> [JointState; JOINT_COUNT] {
        std::array::from_fn(|j| Clicked([seed + j as f64, 2.0 * seed + 0.5 * j as f64]))
    }

    #[test]
    fn selection_takes_every_nth_frame() {
        let s = Selection { every: 3, fps: DEFAULT_ANNOTATION_FPS };
        assert_eq!(s.frames(7).collect::<Vec<_>>(), [0, 3, 6]);
        assert_eq!(s.frames(6).collect::<Vec<_>>(), [0, 3]);
        assert_eq!(Selection { every: 1, fps: DEFAULT_ANNOTATION_FPS }.frames(3).collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!(s.frames(0).count(), 0);
        assert_eq!(Selection { every: u64::MAX, fps: DEFAULT_ANNOTATION_FPS }.frames(5).collect::<Vec<_>>(), [0]);
        // `holds` answers what `frames` lists.
        for every in [1, 2, 3, 7, u64::MAX] {
            let s = Selection { every, fps: DEFAULT_ANNOTATION_FPS };
            for count in [0, 1, 6, 7, 20] {
                let listed: Vec<u64> = s.frames(count).collect();
                assert!((0..25).all(|n| s.holds(n, count) == listed.contains(&n)), "every {every}, count {count}");
            }
        }
        assert_eq!(sidecar_path(Path::new("out/a.pose2d.json")), Path::new("out/a.pose2d.json.session.json"));
    }

    #[test]
    fn pose2d_holds_decided_frames_and_the_sidecar_the_rest() {
        let f = fixture();
        let out = f.dir.path().join("a.pose2d.json");
        let mut s = Session::open(&f.images, &out, Some(2), Some(25.0)).unwrap();
        assert_eq!(s.frame_numbers(), [0, 2, 4, 6]);
        s.set_media([160.0, 120.0], None).unwrap();
        assert_eq!(s.frame_count(), Some(7), "an image folder's count does not come from the page");
        let mut with_hidden = complete(1.0);
        with_hidden[Joint::RightWrist.index()] = Hidden;
        let mut partial = [Pending; JOINT_COUNT];
        partial[0] = Clicked([3.0, 4.0]);
        s.set_frame(0, complete(0.0)).unwrap();
        s.set_frame(2, with_hidden).unwrap();
        s.set_frame(4, partial).unwrap();
        assert!(s.set_frame(1, complete(0.0)).unwrap_err().contains("frame 1 is not"));
        assert!(s.set_frame(8, complete(0.0)).is_err());
        s.save().unwrap();

        let doc = pose2d::Document::read(&out).unwrap();
        assert_eq!((doc.image_size, doc.fps), (Some([160.0, 120.0]), Some(25.0)));
        assert_eq!(doc.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [0, 2]);
        assert_eq!(doc.frames[0].complete().unwrap()[11], [11.0, 5.5]);
        assert_eq!(doc.frames[1].points[Joint::RightWrist.index()], None);
        assert_eq!(doc.frames[1].points[0], Some(Point { uv: [1.0, 2.0], confidence: None }));

        // Reopened without flags: the sidecar gives back everything, half-done frame included.
        let back = Session::open(&f.images, &out, None, None).unwrap();
        assert_eq!((s.fps_source(), back.fps_source()), (FpsSource::Flag, FpsSource::Saved));
        assert_eq!(back, Session { fps_source: FpsSource::Saved, ..s.clone() });
        assert_eq!(back.frame(4), partial);
        assert_eq!(back.frame(6), [Pending; JOINT_COUNT]);
        // A new --every keeps the saved frames reachable.
        assert_eq!(Session::open(&f.images, &out, Some(3), None).unwrap().frame_numbers(), [0, 2, 3, 4, 6]);

        // Without the sidecar, the pose2d file alone: complete frames, hidden joints, fps, size.
        std::fs::remove_file(sidecar_path(&out)).unwrap();
        let alone = Session::open(&f.images, &out, Some(2), None).unwrap();
        assert_eq!(alone.frame(2), with_hidden);
        assert_eq!(alone.frame(4), [Pending; JOINT_COUNT]);
        assert_eq!((alone.selection().fps, alone.image_size()), (25.0, Some([160.0, 120.0])));
        assert_eq!(alone.to_pose2d(), s.to_pose2d());
    }

    #[test]
    fn copied_points_keep_a_frame_half_done_until_confirmed() {
        let f = fixture();
        let out = f.dir.path().join("copy.pose2d.json");
        let mut s = Session::open(&f.images, &out, None, None).unwrap();
        let mut copied = complete(0.0).map(|j| match j {
            Clicked(uv) => Copied(uv, None),
            other => other,
        });
        copied[0] = Clicked([1.0, 2.0]);
        s.set_frame(1, complete(1.0)).unwrap();
        s.set_frame(2, copied).unwrap();
        s.save().unwrap();
        assert_eq!(s.progress(), Progress { complete: 1, half_done: 1 });
        assert_eq!(pose2d::Document::read(&out).unwrap().frames.len(), 1, "frame 2 is not written");
        let text = std::fs::read_to_string(sidecar_path(&out)).unwrap();
        assert!(text.contains("\"copied\""), "{text}");
        let back = Session::open(&f.images, &out, None, None).unwrap();
        assert_eq!(back.frame(2), copied);
        s.set_frame(2, complete(0.0)).unwrap();
        assert_eq!(s.progress(), Progress { complete: 2, half_done: 0 });
        assert_eq!(s.to_pose2d().unwrap().frames.len(), 2);
    }

    /// Every selected, untouched frame takes the detector's points to confirm, with their
    /// confidences, and keeps them through the sidecar; a touched frame, an unselected one and a
    /// frame where nobody was found are left alone.
    #[test]
    fn a_detectors_points_fill_untouched_frames_to_confirm() {
        let f = fixture();
        let out = f.dir.path().join("detected.pose2d.json");
        let mut s = Session::open(&f.images, &out, Some(2), None).unwrap();
        s.set_frame(2, complete(2.0)).unwrap();
        let found = |n: u64| -> [Option<Point>; JOINT_COUNT] {
            std::array::from_fn(|j| {
                (j != 5).then_some(Point { uv: [n as f64, j as f64], confidence: Some(0.05 * j as f64) })
            })
        };
        let detected = (0..9).map(|n| (n, if n == 4 { [None; JOINT_COUNT] } else { found(n) }));
        // Frames 0 and 6 (2 is touched, 4 empty, odd ones and 8 ≥ 7 images not selected).
        assert_eq!(s.prefill(detected), 2);
        let filled = s.frame(6);
        assert_eq!(filled[3], Copied([6.0, 3.0], Some(0.15000000000000002)));
        assert_eq!(filled[5], Pending);
        assert_eq!(s.frame(2), complete(2.0));
        assert_eq!(s.frame(4), [Pending; JOINT_COUNT]);
        assert_eq!(s.progress(), Progress { complete: 1, half_done: 2 });
        s.save().unwrap();
        let text = std::fs::read_to_string(sidecar_path(&out)).unwrap();
        assert!(text.contains("\"confidence\": 0.15000000000000002"), "{text}");
        assert_eq!(Session::open(&f.images, &out, None, None).unwrap().frame(6), filled);
        // A confidence out of range is refused as the page would post it.
        let bad =
            format!("{{\"frame\": 0, \"joints\": [{}]}}", [r#"{"copied": [1, 2], "confidence": 1.5}"#; 12].join(","));
        assert!(Change::frame_from_json(bad.as_bytes()).unwrap_err().contains("confidence"));
    }

    #[test]
    fn fixed_depth_signs_are_saved_in_both_files_and_resumed_from_either() {
        let f = fixture();
        let out = f.dir.path().join("signs.pose2d.json");
        let mut s = Session::open(&f.images, &out, None, None).unwrap();
        s.set_frame(1, complete(1.0)).unwrap();
        s.set_frame(2, complete(2.0)).unwrap();
        let mut partial = [Pending; JOINT_COUNT];
        partial[0] = Clicked([3.0, 4.0]);
        s.set_frame(3, partial).unwrap();
        let thigh = Segment::RightThigh;
        let fix = |frame, segment: &str, sign: Option<&str>| {
            let body = serde_json::json!({ "frame": frame, "segment": segment, "sign": sign }).to_string();
            Change::depth_sign_from_json(body.as_bytes())
        };
        s.apply(fix(1, "right_thigh", Some("towards")).unwrap()).unwrap();
        s.apply(fix(2, "torso", Some("away")).unwrap()).unwrap();
        assert!(s.apply(fix(3, "torso", Some("away")).unwrap()).unwrap_err().contains("frame 3 does not have all 12"));
        assert!(s.apply(fix(4, "torso", Some("away")).unwrap()).is_err());
        assert!(s
            .apply(fix(1, "left_arm", Some("away")).unwrap())
            .unwrap_err()
            .contains("unknown segment \"left_arm\""));
        assert!(fix(1, "torso", Some("sideways")).unwrap_err().contains("unknown variant `sideways`"));
        s.save().unwrap();

        let doc = pose2d::Document::read(&out).unwrap();
        assert_eq!(doc.frames[0].depth_signs[thigh.index()], Some(DepthSign::Towards));
        assert_eq!(doc.frames[1].depth_signs[Segment::Torso.index()], Some(DepthSign::Away));
        assert_eq!(doc.frames.iter().map(|f| f.depth_signs.iter().flatten().count()).sum::<usize>(), 2);
        let back = Session::open(&f.images, &out, None, None).unwrap();
        assert_eq!(back.depth_signs().collect::<Vec<_>>(), s.depth_signs().collect::<Vec<_>>());
        std::fs::remove_file(sidecar_path(&out)).unwrap();
        let alone = Session::open(&f.images, &out, None, None).unwrap();
        assert_eq!(alone.to_pose2d(), s.to_pose2d());

        // Released, or the frame cleared: gone from both.
        s.apply(fix(1, "right_thigh", None).unwrap()).unwrap();
        s.set_frame(2, [Pending; JOINT_COUNT]).unwrap();
        assert_eq!(s.depth_signs().count(), 0);
        s.save().unwrap();
        assert!(!std::fs::read_to_string(&out).unwrap().contains("depth_signs"));
        assert!(!std::fs::read_to_string(sidecar_path(&out)).unwrap().contains("depth_signs"));

        // A sidecar naming a frame it does not hold is refused, naming the file.
        s.apply(fix(1, "hips", Some("away")).unwrap()).unwrap();
        s.save().unwrap();
        let sidecar = sidecar_path(&out);
        let text = std::fs::read_to_string(&sidecar).unwrap();
        std::fs::write(&sidecar, text.replace("\"frame\": 1,\n      \"signs\"", "\"frame\": 5,\n      \"signs\""))
            .unwrap();
        let e = Session::open(&f.images, &out, None, None).unwrap_err().to_string();
        assert!(e.contains("session.json") && e.contains("depth_signs: frame 5 is not one of the saved frames"), "{e}");
    }

    #[test]
    fn clearing_every_frame_removes_the_output() {
        let f = fixture();
        let out = f.dir.path().join("b.pose2d.json");
        let mut s = Session::open(&f.images, &out, None, None).unwrap();
        s.set_frame(1, complete(0.0)).unwrap();
        s.save().unwrap();
        assert!(out.exists());
        s.set_frame(1, [Pending; JOINT_COUNT]).unwrap();
        assert_eq!(s.touched().count(), 0);
        s.save().unwrap();
        assert!(!out.exists() && sidecar_path(&out).exists());
        assert_eq!(s.to_pose2d(), None);
    }

    #[test]
    fn an_image_folder_without_fps_is_written_at_the_default_and_a_later_fps_replaces_it() {
        let f = fixture();
        let out = f.dir.path().join("i.pose2d.json");
        let mut s = Session::open(&f.images, &out, None, None).unwrap();
        assert_eq!((s.selection().fps, s.fps_source()), (DEFAULT_ANNOTATION_FPS, FpsSource::Default));
        s.set_frame(0, complete(0.0)).unwrap();
        s.save().unwrap();
        assert_eq!(pose2d::Document::read(&out).unwrap().fps, Some(DEFAULT_ANNOTATION_FPS));
        // The images stay the frames they were: another rate is allowed, and saved.
        let again = Session::open(&f.images, &out, None, Some(25.0)).unwrap();
        assert_eq!((again.selection().fps, again.fps_source()), (25.0, FpsSource::Flag));
        again.save().unwrap();
        assert_eq!(pose2d::Document::read(&out).unwrap().fps, Some(25.0));
        // A session saved without a rate (an earlier build's) is resumed at the default.
        let text = std::fs::read_to_string(sidecar_path(&out)).unwrap().replace("\"fps\": 25.0", "\"fps\": null");
        std::fs::write(sidecar_path(&out), text).unwrap();
        let old = Session::open(&f.images, &out, None, None).unwrap();
        assert_eq!(
            (old.selection().fps, old.fps_source(), old.frame(0)),
            (DEFAULT_ANNOTATION_FPS, FpsSource::Default, complete(0.0))
        );
    }

    #[test]
    fn video_frames_come_from_the_page_at_the_chosen_fps() {
        let f = fixture();
        let out = f.dir.path().join("v.pose2d.json");
        let mut s = Session::open(&f.video, &out, Some(5), None).unwrap();
        assert_eq!((s.selection().fps, s.fps_source()), (DEFAULT_ANNOTATION_FPS, FpsSource::Default));
        assert!(s.frame_numbers().is_empty(), "unknown until the page reports the duration");
        assert!(s.set_media([640.0, 480.0], None).is_err());
        assert!(s.set_media([0.0, 480.0], Some(3)).is_err());
        s.set_media([640.0, 480.0], Some(12)).unwrap();
        assert_eq!(s.frame_numbers(), [0, 5, 10]);
        s.set_frame(10, complete(2.0)).unwrap();
        s.save().unwrap();
        assert_eq!(pose2d::Document::read(&out).unwrap().fps, Some(DEFAULT_ANNOTATION_FPS));
        let back = Session::open(&f.video, &out, None, Some(DEFAULT_ANNOTATION_FPS)).unwrap();
        assert_eq!(back, Session { fps_source: FpsSource::Flag, ..s.clone() });
        let e = Session::open(&f.video, &out, None, Some(25.0)).unwrap_err();
        assert!(
            e.path.as_ref().unwrap().ends_with("v.pose2d.json.session.json") && e.message.contains("--fps 10"),
            "{e}"
        );
        // A count that would leave out frame 10, which holds clicks, is refused and not kept.
        let mut s = back;
        let e = s.set_media([640.0, 480.0], Some(10)).unwrap_err();
        assert!(e.contains("frame_count 10 leaves out frame 10"), "{e}");
        assert_eq!(s.frame_count(), Some(12));
        // A session file edited so: refused on resume, naming it.
        let sidecar = sidecar_path(&out);
        let text = std::fs::read_to_string(&sidecar).unwrap();
        std::fs::write(&sidecar, text.replace("\"frame_count\": 12", "\"frame_count\": 5")).unwrap();
        let e = Session::open(&f.video, &out, None, None).unwrap_err();
        assert!(e.message.contains("holds frame 10, but") && e.message.contains("only 5 frames"), "{e}");
    }

    #[test]
    fn out_of_range_media_and_points_are_refused_and_never_saved() {
        let f = fixture();
        let out = f.dir.path().join("huge.pose2d.json");
        let mut s = Session::open(&f.video, &out, None, None).unwrap();
        // A frame count that would size every view's allocation: refused before it is kept.
        let e = s.set_media([640.0, 480.0], Some(10_000_000_000_000)).unwrap_err();
        assert!(e.contains("frame_count must be 1 to 1000000 frames"), "{e}");
        assert_eq!(s.frame_count(), None);
        assert!(s.set_media([1e308, 480.0], Some(10)).unwrap_err().contains("image_size width"));
        s.set_media([640.0, 480.0], Some(10)).unwrap();
        s.save().unwrap();
        // A session file edited (or saved by an older build) with such a count fails on resume,
        // naming the file, instead of aborting.
        let sidecar = sidecar_path(&out);
        let text = std::fs::read_to_string(&sidecar).unwrap();
        std::fs::write(&sidecar, text.replace("\"frame_count\": 10", "\"frame_count\": 10000000000000")).unwrap();
        let e = Session::open(&f.video, &out, None, None).unwrap_err();
        assert!(e.path.as_ref().unwrap().ends_with("huge.pose2d.json.session.json"), "{e}");
        assert!(e.message.contains("frame_count must be"), "{e}");
        // Points outside the pose2d reader's range, as the page might post them.
        for raw in ["[1e300, 5]", "{\"copied\": [5, -2e6]}"] {
            let e = serde_json::from_str::<JointState>(raw).unwrap_err().to_string();
            assert!(e.contains("must be within ±1000000 px"), "{raw}: {e}");
        }
        assert_eq!(serde_json::from_str::<JointState>("[3, 4]").unwrap(), JointState::Clicked([3.0, 4.0]));
    }

    #[test]
    fn bad_flags_and_bad_or_foreign_sessions_are_errors() {
        let f = fixture();
        let out = f.dir.path().join("c.pose2d.json");
        assert!(Session::open(&f.images, &out, Some(0), None).unwrap_err().message.contains("--every"));
        assert!(Session::open(&f.images, &out, None, Some(-1.0)).unwrap_err().message.contains("--fps"));
        let nowhere = f.dir.path().join("missing/c.pose2d.json");
        assert!(Session::open(&f.images, &nowhere, None, None).unwrap_err().message.contains("folder does not exist"));
        assert!(Session::open(&f.images, Path::new("relative.pose2d.json"), None, None).is_ok());
        let mut s = Session::open(&f.images, &out, None, None).unwrap();
        let mut partial = [Pending; JOINT_COUNT];
        partial[2] = Hidden;
        s.set_frame(3, partial).unwrap();
        s.set_frame(6, complete(0.0)).unwrap();
        s.save().unwrap();
        // Another source on the same output.
        let e = Session::open(&f.video, &out, None, None).unwrap_err();
        assert!(e.message.contains("is a session on") && e.message.contains("frames"), "{e}");
        // Fewer images than the saved frames need.
        std::fs::remove_file(f.images.image(6).unwrap().0).unwrap();
        let fewer = Source::open(f.images.path()).unwrap();
        assert!(Session::open(&fewer, &out, None, None).unwrap_err().message.contains("holds frame 6"));

        let sidecar = sidecar_path(&out);
        let good = std::fs::read_to_string(&sidecar).unwrap();
        let cases = [
            (good.replace("\"version\": 1", "\"version\": 9"), "session version 9", Version),
            (good.replacen("\"pending\"", "\"maybe\"", 1), "\"maybe\"", Syntax),
            (good.replace("\"left_knee\"", "\"left_toe\""), "joints must be", Syntax),
            (good.replace("\"every\": 1", "\"every\": 0"), "every must be at least 1", Value),
            (good[..good.len() / 2].to_string(), "line", Syntax),
        ];
        for (bad, needle, kind) in cases {
            assert_ne!(bad, good, "{needle}");
            std::fs::write(&sidecar, &bad).unwrap();
            let e = Session::open(&fewer, &out, None, None).unwrap_err();
            assert!(e.path.as_ref() == Some(&sidecar) && e.message.contains(needle), "{e}");
            assert_eq!(e.kind(), kind, "{e}");
        }
        std::fs::remove_file(&sidecar).unwrap();
        std::fs::write(&out, "{\"version\": 1}").unwrap();
        let e = Session::open(&fewer, &out, None, None).unwrap_err();
        assert!(e.path == Some(out) && e.message.contains("line 1"), "{e}");
        assert_eq!(e.kind(), Syntax);
        assert_eq!(Session::open(&f.images, &nowhere, None, None).unwrap_err().kind(), Parameter);
    }
}
