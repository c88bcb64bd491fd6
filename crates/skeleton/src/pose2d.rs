//! The pose2d file: 2D joint clicks per frame, in pixels.
//!
//! `{"version": 1, "joints": [12 names, any order], "image_size": [w, h] (optional),
//!   "fps": 30.0 (optional), "frames": [{"frame": 0, "points": [[u, v], [u, v, c], null, ...],
//!   "depth_signs": {"right_upper_arm": "away"} (optional)}, ...]}`
//!
//! u runs right and v down, from the image's top-left corner. Frame numbers must increase strictly
//! (gaps are allowed). One frame is a single image. A point is `[u, v]`, or `[u, v, c]` with a
//! detector's confidence c in [0, 1]; `null` is a joint that was not seen (occluded, not clicked,
//! or below an importer's confidence threshold).
//!
//! `depth_signs` fixes segments' depth signs in that frame, as a user who saw a limb point the
//! wrong way decided them: `"towards"` (the segment's end is nearer the camera than its start) or
//! `"away"`, by segment name as `reconstruct` names them in its output. The reconstruction keeps
//! them and chooses the rest.

use crate::error::InputError;
use crate::error::InputErrorKind::{Syntax, Value};
use crate::joints::{Joint, Segment, JOINT_COUNT, SEGMENT_COUNT};
use crate::pose3d::{joint_order, parse_versioned, read_json};
use crate::ranges::{FPS, IMAGE_SIZE, PIXELS};
use serde::de::{SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// Image points of one frame, canonical joint order, pixels.
pub type Points2 = [[f64; 2]; JOINT_COUNT];

/// The only pose2d format version this build reads and writes.
pub const VERSION: u32 = 1;

/// One observed joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Pixels, u right, v down.
    pub uv: [f64; 2],
    /// A detector's confidence in [0, 1]; `None` for a click.
    pub confidence: Option<f64>,
}

/// Which way a segment points along the camera's axis, from its start to its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DepthSign {
    /// Its end is nearer the camera than its start.
    Towards,
    /// Its end is farther from the camera than its start.
    Away,
}

impl DepthSign {
    /// The other way.
    pub fn flipped(self) -> DepthSign {
        match self {
            DepthSign::Towards => DepthSign::Away,
            DepthSign::Away => DepthSign::Towards,
        }
    }
}

/// Depth signs fixed by hand, in canonical segment order; `None` where the reconstruction chooses.
pub type DepthSigns = [Option<DepthSign>; SEGMENT_COUNT];

/// One annotated frame: the 12 joints in canonical joint order, `None` where a joint was not seen.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame number, as written.
    pub frame: u64,
    /// Pixel positions (y down); `None` where not seen.
    pub points: [Option<Point>; JOINT_COUNT],
    /// Segments whose depth sign the user fixed in this frame.
    pub depth_signs: DepthSigns,
}

impl Frame {
    /// A frame of `points`, no depth sign fixed.
    pub fn new(frame: u64, points: [Option<Point>; JOINT_COUNT]) -> Frame {
        Frame { frame, points, depth_signs: [None; SEGMENT_COUNT] }
    }

    /// A frame with every joint clicked.
    pub fn clicked(frame: u64, points: &Points2) -> Frame {
        Frame::new(frame, points.map(|uv| Some(Point { uv, confidence: None })))
    }

    /// The joints that were seen.
    pub fn observed(&self) -> [bool; JOINT_COUNT] {
        self.points.map(|p| p.is_some())
    }

    /// The pixel positions when all 12 joints were seen.
    pub fn complete(&self) -> Option<Points2> {
        let mut out = [[0.0; 2]; JOINT_COUNT];
        for (o, p) in out.iter_mut().zip(&self.points) {
            *o = p.as_ref()?.uv;
        }
        Some(out)
    }
}

/// A whole pose2d document.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// Width and height in pixels, when known (it fixes the principal point at the image centre).
    pub image_size: Option<[f64; 2]>,
    /// Frames per second, when known.
    pub fps: Option<f64>,
    /// The annotated frames, in file order.
    pub frames: Vec<Frame>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDocument {
    version: u32,
    joints: Vec<String>,
    #[serde(default)]
    image_size: Option<[f64; 2]>,
    #[serde(default)]
    fps: Option<f64>,
    frames: RawFrames,
}

/// The document's fields but its frames, for writing.
#[derive(Serialize)]
struct Header {
    version: u32,
    joints: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    image_size: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fps: Option<f64>,
    frames: [(); 0],
}

/// A frame as written: `[u, v]` or `[u, v, confidence]` per joint.
#[derive(Serialize)]
struct FrameOut {
    frame: u64,
    points: Vec<Option<Vec<f64>>>,
    #[serde(skip_serializing_if = "SignsByName::is_empty")]
    depth_signs: SignsByName,
}

/// Fixed depth signs as written: a map from segment name to `"towards"` or `"away"`, in
/// canonical order; read refusing an unknown or repeated name. The annotate session keeps them so.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SignsByName(pub DepthSigns);

impl SignsByName {
    /// Whether no sign is fixed.
    pub fn is_empty(&self) -> bool {
        self.0.iter().all(Option::is_none)
    }
}

impl Serialize for SignsByName {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let fixed = Segment::ALL.iter().zip(&self.0).filter_map(|(s, d)| Some((s.name(), (*d)?)));
        serializer.collect_map(fixed)
    }
}

impl<'de> Deserialize<'de> for SignsByName {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<SignsByName, D::Error> {
        struct Map;
        impl<'de> Visitor<'de> for Map {
            type Value = SignsByName;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("depth_signs: a map from segment name to \"towards\" or \"away\"")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<SignsByName, A::Error> {
                let mut signs: DepthSigns = [None; SEGMENT_COUNT];
                while let Some(name) = map.next_key::<std::borrow::Cow<'de, str>>()? {
                    let Some(segment) = Segment::from_name(&name) else {
                        let m =
                            format!("depth_signs: unknown segment {name:?} (segments: {})", Segment::NAMES.join(", "));
                        return Err(serde::de::Error::custom(m));
                    };
                    if signs[segment.index()].replace(map.next_value()?).is_some() {
                        return Err(serde::de::Error::custom(format!("depth_signs: {name} is listed twice")));
                    }
                }
                Ok(SignsByName(signs))
            }
        }
        deserializer.deserialize_map(Map)
    }
}

/// What makes a frame malformed, found while reading and reported with the frame's number once
/// the joint order is known.
enum Problem {
    Decreasing { previous: u64 },
    PointCount(usize),
    PointLength { position: usize, numbers: usize },
}

/// The frames, each converted as it is read (points in the file's joint order), so that the
/// reader never holds a second copy of them; reading stops keeping frames at the first problem.
struct RawFrames {
    frames: Vec<Frame>,
    problem: Option<(u64, Problem)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    frame: u64,
    points: RawPoints,
    #[serde(default)]
    depth_signs: SignsByName,
}

/// The first 12 points of a frame, and how many it has.
struct RawPoints {
    points: [Option<RawPoint>; JOINT_COUNT],
    count: usize,
}

/// The first 3 numbers of a point, and how many it has.
#[derive(Clone, Copy)]
struct RawPoint {
    numbers: [f64; 3],
    count: usize,
}

/// A list's first `N` elements (the rest `T::default()`) and how many it has: the reader refuses
/// a wrong count afterwards, with the frame's number, and never stores more than `N`.
struct FirstOf<T, const N: usize> {
    expecting: &'static str,
    element: std::marker::PhantomData<T>,
}

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Visitor<'de> for FirstOf<T, N> {
    type Value = ([T; N], usize);
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.expecting)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<([T; N], usize), A::Error> {
        let mut first = [T::default(); N];
        let mut count = 0;
        while count < N {
            let Some(element) = seq.next_element::<T>()? else { return Ok((first, count)) };
            first[count] = element;
            count += 1;
        }
        while seq.next_element::<T>()?.is_some() {
            count += 1;
        }
        Ok((first, count))
    }
}

fn first_of<'de, D: serde::Deserializer<'de>, T: Deserialize<'de> + Copy + Default, const N: usize>(
    deserializer: D,
    expecting: &'static str,
) -> Result<([T; N], usize), D::Error> {
    deserializer.deserialize_seq(FirstOf { expecting, element: std::marker::PhantomData })
}

impl<'de> Deserialize<'de> for RawPoint {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<RawPoint, D::Error> {
        let (numbers, count) = first_of(deserializer, "a point [u, v] or [u, v, confidence]")?;
        Ok(RawPoint { numbers, count })
    }
}

impl<'de> Deserialize<'de> for RawPoints {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<RawPoints, D::Error> {
        let (points, count) = first_of(deserializer, "a list of 12 points")?;
        Ok(RawPoints { points, count })
    }
}

impl RawFrame {
    fn into_frame(self) -> Result<Frame, Problem> {
        if self.points.count != JOINT_COUNT {
            return Err(Problem::PointCount(self.points.count));
        }
        let mut points = [None; JOINT_COUNT];
        for (position, (slot, raw)) in points.iter_mut().zip(&self.points.points).enumerate() {
            let Some(RawPoint { numbers: [u, v, c], count }) = *raw else { continue };
            *slot = Some(match count {
                2 => Point { uv: [u, v], confidence: None },
                3 => Point { uv: [u, v], confidence: Some(c) },
                numbers => return Err(Problem::PointLength { position, numbers }),
            });
        }
        Ok(Frame { frame: self.frame, points, depth_signs: self.depth_signs.0 })
    }
}

impl<'de> Deserialize<'de> for RawFrames {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<RawFrames, D::Error> {
        struct List;
        impl<'de> Visitor<'de> for List {
            type Value = RawFrames;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a list of frames")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawFrames, A::Error> {
                let mut frames: Vec<Frame> = Vec::new();
                let mut problem = None;
                while let Some(raw) = seq.next_element::<RawFrame>()? {
                    if problem.is_some() {
                        continue;
                    }
                    match frames.last() {
                        Some(prev) if raw.frame <= prev.frame => {
                            problem = Some((raw.frame, Problem::Decreasing { previous: prev.frame }))
                        }
                        _ => {
                            let number = raw.frame;
                            match raw.into_frame() {
                                Ok(frame) => frames.push(frame),
                                Err(p) => problem = Some((number, p)),
                            }
                        }
                    }
                }
                Ok(RawFrames { frames, problem })
            }
        }
        deserializer.deserialize_seq(List)
    }
}

impl Document {
    /// Parses pose2d JSON, checking every value's range; `path` names it in errors.
    pub fn from_json_str(text: &str, path: &Path) -> Result<Document, InputError> {
        let err = |kind, frame: Option<u64>, m: String| InputError::new(kind, m).in_file(path, frame);
        let raw: RawDocument = parse_versioned(text, path, VERSION, |raw: &RawDocument| raw.version)?;
        let order = joint_order(&raw.joints).map_err(|m| err(Syntax, None, m))?;
        let RawFrames { mut frames, problem } = raw.frames;
        if let Some((frame, problem)) = problem {
            let m = match problem {
                Problem::Decreasing { previous } => {
                    format!("frame numbers must increase, but frame {frame} follows frame {previous}")
                }
                Problem::PointCount(count) => format!("expected {JOINT_COUNT} points, got {count}"),
                Problem::PointLength { position, numbers } => format!(
                    "joint {}: a point is [u, v] or [u, v, confidence], got {numbers} numbers",
                    Joint::ALL[order[position]].name()
                ),
            };
            return Err(err(Value, Some(frame), m));
        }
        if frames.is_empty() {
            return Err(err(Value, None, "the frame list is empty".into()));
        }
        for f in &mut frames {
            let in_file = f.points;
            for (slot, p) in order.iter().zip(in_file) {
                f.points[*slot] = p;
            }
        }
        let document = Document { image_size: raw.image_size, fps: raw.fps, frames };
        document.check().map_err(|e| e.with_path(path))?;
        Ok(document)
    }

    /// Reads a pose2d file ([`Document::from_json_str`]).
    pub fn read(path: &Path) -> Result<Document, InputError> {
        Document::from_json_str(&read_json(path)?, path)
    }

    /// Checks every value against its range: each `u` and `v` within [`PIXELS`], `image_size`
    /// within [`IMAGE_SIZE`], `fps` within [`FPS`], a confidence in [0, 1]. The reader and the
    /// importers of detections share it; errors name the frame, the joint and the field.
    pub fn check(&self) -> Result<(), InputError> {
        if let Some(size) = self.image_size {
            IMAGE_SIZE
                .check_each(&["width", "height"], size)
                .map_err(|m| InputError::value(format!("image_size: the {m}")))?;
        }
        if let Some(fps) = self.fps {
            FPS.check(fps).map_err(|m| InputError::value(format!("fps {m}")))?;
        }
        for f in &self.frames {
            for (joint, p) in Joint::ALL.iter().zip(&f.points) {
                let Some(p) = p else { continue };
                let err = |m: String| InputError::value(format!("joint {}: {m}", joint.name())).at_frame(f.frame);
                PIXELS.check_each(&["u", "v"], p.uv).map_err(err)?;
                if let Some(c) = p.confidence.filter(|c| !(0.0..=1.0).contains(c)) {
                    return Err(err(format!("confidence must be in [0, 1], got {c:?}")));
                }
            }
        }
        Ok(())
    }

    /// Writes the document (canonical joint order, one frame a line); fails on non-finite values.
    pub fn write_json(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidData, m);
        let finite = |p: &Point| p.uv.iter().chain(&p.confidence).all(|v| v.is_finite());
        if let Some(f) = self.frames.iter().find(|f| !f.points.iter().flatten().all(finite)) {
            return Err(invalid(format!("frame {} has a non-finite coordinate", f.frame)));
        }
        if self.fps.is_some_and(|v| !v.is_finite()) || self.image_size.is_some_and(|s| !s.iter().all(|v| v.is_finite()))
        {
            return Err(invalid("fps and image_size must be finite".into()));
        }
        let raw = Header {
            version: VERSION,
            joints: Joint::ALL.iter().map(|j| j.name().to_string()).collect(),
            image_size: self.image_size,
            fps: self.fps,
            frames: [],
        };
        // Header through serde, frames one per line for diff-friendly files.
        let header = serde_json::to_string(&raw)?;
        let header = header.strip_suffix("]}").expect("frames is serialised last");
        out.write_all(header.as_bytes())?;
        for (i, f) in self.frames.iter().enumerate() {
            let points =
                f.points.iter().map(|p| p.map(|p| p.uv.iter().chain(&p.confidence).copied().collect())).collect();
            let frame = FrameOut { frame: f.frame, points, depth_signs: SignsByName(f.depth_signs) };
            out.write_all(if i == 0 { b"\n" } else { b",\n" })?;
            serde_json::to_writer(&mut *out, &frame)?;
        }
        out.write_all(b"\n]}\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn document() -> Document {
        let frames = (0..3)
            .map(|n| Frame::clicked(2 * n, &std::array::from_fn(|j| [10.5 * j as f64 + n as f64, 200.0 - j as f64])))
            .collect();
        Document { image_size: Some([640.0, 480.0]), fps: Some(25.0), frames }
    }

    fn text() -> String {
        let mut bytes = Vec::new();
        document().write_json(&mut bytes).unwrap();
        String::from_utf8(bytes).unwrap()
    }

    #[test]
    fn round_trips_and_reorders_joints() {
        let p = Path::new("a.pose2d.json");
        assert_eq!(Document::from_json_str(&text(), p).unwrap(), document());
        // Swap the first two joint names: their points swap slots.
        let swapped =
            text().replacen("\"left_shoulder\",\"right_shoulder\"", "\"right_shoulder\",\"left_shoulder\"", 1);
        let doc = Document::from_json_str(&swapped, p).unwrap();
        assert_eq!(doc.frames[0].points[Joint::RightShoulder.index()], document().frames[0].points[0]);
        // Missing joints and detector confidences survive a round trip.
        let mut partial = document();
        partial.frames[1].points[Joint::LeftWrist.index()] = None;
        partial.frames[2].points[Joint::RightKnee.index()].as_mut().unwrap().confidence = Some(0.25);
        let mut bytes = Vec::new();
        partial.write_json(&mut bytes).unwrap();
        let back = Document::from_json_str(std::str::from_utf8(&bytes).unwrap(), p).unwrap();
        assert_eq!(back, partial);
        assert_eq!(back.frames[1].complete(), None);
        assert!(!back.frames[1].observed()[Joint::LeftWrist.index()]);
        assert!(back.frames[2].complete().is_some());
        let mut fixed = document();
        fixed.frames[1].depth_signs[Segment::RightUpperArm.index()] = Some(DepthSign::Away);
        fixed.frames[1].depth_signs[Segment::Torso.index()] = Some(DepthSign::Towards);
        let mut bytes = Vec::new();
        fixed.write_json(&mut bytes).unwrap();
        let written = String::from_utf8(bytes).unwrap();
        assert!(written.contains(r#""depth_signs":{"right_upper_arm":"away","torso":"towards"}"#), "{written}");
        assert_eq!(written.matches("depth_signs").count(), 1, "{written}");
        assert_eq!(Document::from_json_str(&written, p).unwrap(), fixed);
        let minimal = r#"{"version":1,"joints":["left_shoulder","right_shoulder","left_elbow","right_elbow","left_wrist","right_wrist","left_hip","right_hip","left_knee","right_knee","left_ankle","right_ankle"],"frames":[{"frame":0,"points":[[1,2],[1,2],[1,2],[1,2],[1,2],[1,2],[1,2],[1,2],[1,2],[1,2],[1,2],[1,2]]}]}"#;
        let doc = Document::from_json_str(minimal, p).unwrap();
        assert_eq!((doc.fps, doc.image_size, doc.frames.len()), (None, None, 1));
    }

    #[test]
    fn bad_documents_name_file_frame_and_joint() {
        use crate::InputErrorKind::{Syntax, Value, Version};
        let t = text();
        let first = "[0.0,200.0]";
        assert!(t.contains(first));
        let cases = [
            (t.replace("\"version\":1", "\"version\":2"), "version 2", Version),
            (t.replace("\"left_knee\"", "\"left_toe\""), "unknown joint name \"left_toe\"", Syntax),
            (t.replace("\"left_knee\"", "\"left_hip\""), "listed twice", Syntax),
            (
                t.replacen(first, "[0.0]", 1),
                "frame 0: joint left_shoulder: a point is [u, v] or [u, v, confidence], got 1",
                Value,
            ),
            (
                t.replacen(first, "[0.0,200.0,1.5]", 1),
                "frame 0: joint left_shoulder: confidence must be in [0, 1]",
                Value,
            ),
            (t.replacen(&format!("{first},"), "", 1), "frame 0: expected 12 points, got 11", Value),
            (t.replacen("\"frame\":2", "\"frame\":0", 1), "frame 0: frame numbers must increase", Value),
            (t.replacen(first, "[1e999,2]", 1), "line", Syntax),
            (t.replace("\"fps\":25.0", "\"fps\":-1"), "fps must be 0.1 to 10000 fps, got -1.0", Value),
            (t.replace("\"fps\":25.0", "\"fps\":5e-324"), "fps must be 0.1 to 10000 fps, got 5e-324", Value),
            (t.replace("\"fps\":25.0", "\"fps\":1e308"), "fps must be 0.1 to 10000 fps, got 1e308", Value),
            (
                t.replacen(first, "[1e308,2]", 1),
                "frame 0: joint left_shoulder: u must be within ±1000000 px, got 1e308",
                Value,
            ),
            (t.replacen(first, "[0,-1000001]", 1), "frame 0: joint left_shoulder: v must be within ±1000000 px", Value),
            (
                t.replace("[640.0,480.0]", "[1e308,480]"),
                "image_size: the width must be 1 to 100000 px, got 1e308",
                Value,
            ),
            (t.replace("[640.0,480.0]", "[640,0]"), "image_size: the height must be 1 to 100000 px, got 0.0", Value),
            (
                t.replacen("]]}", r#"]],"depth_signs":{"left_arm":"away"}}"#, 1),
                "depth_signs: unknown segment \"left_arm\" (segments: shoulders, left_upper_arm",
                Syntax,
            ),
            (
                t.replacen("]]}", r#"]],"depth_signs":{"hips":"away","hips":"towards"}}"#, 1),
                "line 2, column 225: depth_signs: hips is listed twice",
                Syntax,
            ),
            (
                t.replacen("]]}", r#"]],"depth_signs":{"hips":"sideways"}}"#, 1),
                "unknown variant `sideways`, expected `towards` or `away`",
                Syntax,
            ),
            (
                t.replacen("]]}", r#"]],"depth_signs":["hips"]}"#, 1),
                "expected depth_signs: a map from segment name",
                Syntax,
            ),
        ];
        for (bad, needle, kind) in cases {
            let e = Document::from_json_str(&bad, Path::new("bad.pose2d.json")).unwrap_err();
            assert_eq!(e.kind(), kind, "{e}");
            let e = e.to_string();
            assert!(e.contains("bad.pose2d.json") && e.contains(needle), "{e}\n{bad}");
            assert!(!e.contains(" at line "), "the place is said once: {e}");
        }
        let empty = t.split("\"frames\":[").next().unwrap().to_string() + "\"frames\":[]}";
        let e = Document::from_json_str(&empty, Path::new("e.json")).unwrap_err();
        assert_eq!(e.kind(), Value);
        assert!(e.to_string().contains("frame list is empty"), "{e}");
    }
}
