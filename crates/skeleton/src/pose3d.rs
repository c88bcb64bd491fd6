//! The pose3d file: a JSON sequence of 12-joint 3D poses.
//!
//! `{"version": 1, "units": "m", "joints": [12 names], "fps": 60.0,
//!   "frames": [{"frame": 0, "points": [[x, y, z], ...]}, ...]}`
//!
//! Readers accept the joints in any order and reorder them canonically, and refuse an fps or a
//! coordinate outside [`FPS`] or [`METRES`]. The document and its
//! frames may carry extra fields (written by `reconstruct`: the bone lengths used; per frame the
//! signs, log-prior, scale); they are kept verbatim.

use crate::error::InputError;
use crate::error::InputErrorKind::{Syntax, Value, Version};
use crate::joints::{Joint, JOINT_COUNT};
use crate::pose::{Pose, Sequence};
use crate::ranges::{FPS, METRES};
use pointlight_fileio::input::{read_text, Content};
use pointlight_maths::Point3;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// The only format version this build reads and writes.
pub const VERSION: u32 = 1;

/// One frame of a pose3d document.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame number, as written.
    pub frame: u64,
    /// The 12 joints, metres.
    pub pose: Pose,
    /// Fields beyond `frame` and `points`, kept in order.
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// A whole pose3d document.
#[derive(Clone, Debug, PartialEq)]
pub struct Document {
    /// Frames per second.
    pub fps: f64,
    /// The frames, in file order.
    pub frames: Vec<Frame>,
    /// Top-level fields beyond the format's own, kept in order and written after `fps`.
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// A floor: the points `p` with `up · p = height`, `up` a unit vector; in a pose3d the one
/// `reconstruct` found under the feet (its `floor`), in the file's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor {
    /// The floor's unit normal, pointing up (into the half-space the body stands in).
    pub up: Point3,
    /// Its offset along `up`, metres.
    pub height: f64,
}

impl Floor {
    /// How far `p` is above the floor.
    pub fn height_of(&self, p: Point3) -> f64 {
        pointlight_maths::vec3::dot(self.up, p) - self.height
    }
}

/// The feet a frame's `contacts` names, `[left, right]`.
pub const FEET: [&str; 2] = ["left", "right"];

impl Frame {
    /// The frame's `contacts` as `[left, right]` on the ground; `None` without the field. A
    /// `contacts` that is not a list of `"left"` and `"right"` is an error showing it.
    pub fn contacts(&self) -> Result<Option<[bool; 2]>, String> {
        let Some(value) = self.extra.get("contacts") else { return Ok(None) };
        let bad = || format!("contacts must be a list of \"left\" and \"right\", each at most once, got {value}");
        let mut down = [false; 2];
        for foot in value.as_array().ok_or_else(bad)? {
            let side = FEET.iter().position(|f| foot.as_str() == Some(*f)).ok_or_else(bad)?;
            if std::mem::replace(&mut down[side], true) {
                return Err(bad());
            }
        }
        Ok(Some(down))
    }

    /// Writes `down` (`[left, right]` on the ground) as the frame's `contacts`.
    pub fn set_contacts(&mut self, down: [bool; 2]) {
        let feet: Vec<&str> = FEET.into_iter().zip(down).filter(|(_, d)| *d).map(|(f, _)| f).collect();
        self.extra.insert("contacts".into(), feet.into());
    }
}

impl Document {
    /// Writes `floor` as the document's `floor` ([`Document::floor`] reads it back).
    pub fn set_floor(&mut self, floor: &Floor) {
        self.extra.insert("floor".into(), serde_json::json!({ "up": floor.up, "height": floor.height }));
    }

    /// The document's `floor`, when it has one. A `floor` that is not `{"up": [x, y, z] (unit),
    /// "height": h}` with finite numbers within [`METRES`] is an error naming the field.
    pub fn floor(&self) -> Result<Option<Floor>, String> {
        let Some(floor) = self.extra.get("floor") else { return Ok(None) };
        let number = |v: Option<&serde_json::Value>| v.and_then(serde_json::Value::as_f64).filter(|x| x.is_finite());
        let up = floor.get("up").and_then(|u| u.as_array()).filter(|u| u.len() == 3);
        let up = up.and_then(|u| Some([number(u.first())?, number(u.get(1))?, number(u.get(2))?]));
        let height = number(floor.get("height")).filter(|h| METRES.contains(*h));
        match (up, height) {
            (Some(up), Some(height)) if (pointlight_maths::vec3::norm(up) - 1.0).abs() < 1e-6 => {
                Ok(Some(Floor { up, height }))
            }
            _ => Err(format!(
                "floor must be {{\"up\": [x, y, z] (a unit vector), \"height\": metres within ±{} m}}, got {floor}",
                METRES.max
            )),
        }
    }

    /// Numbers frames 0, 1, 2, ... with no extra fields.
    pub fn from_sequence(sequence: &Sequence) -> Document {
        Document {
            fps: sequence.fps,
            frames: sequence
                .frames
                .iter()
                .enumerate()
                .map(|(i, pose)| Frame { frame: i as u64, pose: *pose, extra: Default::default() })
                .collect(),
            extra: Default::default(),
        }
    }

    /// The poses as a sequence (extra fields dropped). Frames numbered every k-th (annotate
    /// `--every k`) are a sequence at fps / k; frames unevenly spaced are refused, naming the
    /// first uneven step, since speeds and a BVH's frame time need one spacing.
    pub fn to_sequence(&self) -> Result<Sequence, String> {
        let step = match self.frames.as_slice() {
            [first, second, ..] => second.frame.saturating_sub(first.frame),
            _ => 1,
        };
        for pair in self.frames.windows(2) {
            if pair[1].frame.checked_sub(pair[0].frame) != Some(step) || step == 0 {
                return Err(format!(
                    "frames {} and {} are {} apart, but frames {} and {} are {step}: the motion needs evenly \
                     spaced frames (reconstruct every frame, or every k-th throughout)",
                    pair[0].frame,
                    pair[1].frame,
                    pair[1].frame as i128 - pair[0].frame as i128,
                    self.frames[0].frame,
                    self.frames[1].frame,
                ));
            }
        }
        let fps = self.fps / step as f64;
        if !FPS.contains(fps) {
            return Err(format!(
                "frames {} and {} are {step} apart: at {} fps that is {fps:.3e} frames a second, and a motion \
                 needs {} to {} {}",
                self.frames[0].frame, self.frames[1].frame, self.fps, FPS.min, FPS.max, FPS.unit,
            ));
        }
        Ok(Sequence { fps, frames: self.frames.iter().map(|f| f.pose).collect() })
    }

    /// Writes compact JSON, one frame a line. Fails on non-finite coordinates rather than writing `null`.
    pub fn write_json(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let invalid = |msg: String| std::io::Error::new(std::io::ErrorKind::InvalidData, msg);
        if !self.fps.is_finite() || self.fps <= 0.0 {
            return Err(invalid(format!("fps must be positive and finite, got {}", self.fps)));
        }
        let names: Vec<&str> = Joint::ALL.iter().map(|j| j.name()).collect();
        write!(
            out,
            "{{\"version\":{VERSION},\"units\":\"m\",\"joints\":{},\"fps\":{},",
            serde_json::to_string(&names)?,
            serde_json::to_string(&self.fps)?
        )?;
        for (key, value) in &self.extra {
            if RESERVED.contains(&key.as_str()) {
                return Err(invalid(format!("extra field {key:?} would replace the format's own")));
            }
            write!(out, "{}:{},", serde_json::to_string(key)?, serde_json::to_string(value)?)?;
        }
        out.write_all(b"\"frames\":[")?;
        for (i, frame) in self.frames.iter().enumerate() {
            if !frame.pose.is_finite() {
                return Err(invalid(format!("frame {} has a non-finite coordinate", frame.frame)));
            }
            let raw = FrameOut { frame: frame.frame, points: &frame.pose.points, extra: &frame.extra };
            out.write_all(if i == 0 { b"\n" } else { b",\n" })?;
            serde_json::to_writer(&mut *out, &raw)?;
        }
        out.write_all(b"\n]}\n")
    }

    /// Parses pose3d JSON, checking every value's range and the fields its readers use (`floor`,
    /// each frame's `contacts`); `path` names it in errors.
    pub fn from_json_str(text: &str, path: &Path) -> Result<Document, InputError> {
        let err = |kind, frame: Option<u64>, message: String| InputError::new(kind, message).in_file(path, frame);
        KEPT_BYTES.with(|kept| kept.set(0));
        let raw: RawDocument = parse_versioned(text, path, VERSION, |raw: &RawDocument| raw.version)?;
        if raw.units != "m" {
            return Err(err(Value, None, format!("units must be \"m\", got {:?}", raw.units)));
        }
        FPS.check(raw.fps).map_err(|m| err(Value, None, format!("fps {m}")))?;
        let order = joint_order(&raw.joints).map_err(|m| err(Syntax, None, m))?;
        let mut frames = Vec::with_capacity(raw.frames.len());
        for f in raw.frames {
            if f.points.len() != JOINT_COUNT {
                return Err(err(
                    Value,
                    Some(f.frame),
                    format!("expected {JOINT_COUNT} points, got {}", f.points.len()),
                ));
            }
            let mut points = [[0.0; 3]; JOINT_COUNT];
            for (slot, p) in order.iter().zip(&f.points) {
                METRES
                    .check_each(&["x", "y", "z"], *p)
                    .map_err(|m| err(Value, Some(f.frame), format!("joint {}: {m}", Joint::ALL[*slot].name())))?;
                points[*slot] = *p;
            }
            let frame = Frame { frame: f.frame, pose: Pose::new(points), extra: f.extra };
            frame.contacts().map_err(|m| err(Value, Some(frame.frame), m))?;
            frames.push(frame);
        }
        let document = Document { fps: raw.fps, frames, extra: raw.extra };
        document.floor().map_err(|m| err(Value, None, m))?;
        Ok(document)
    }

    /// Reads a pose3d file ([`Document::from_json_str`]).
    pub fn read(path: &Path) -> Result<Document, InputError> {
        Document::from_json_str(&read_json(path)?, path)
    }
}

/// A JSON input file's text, read through [`pointlight_fileio::input`], its errors naming the file.
pub(crate) fn read_json(path: &Path) -> Result<String, InputError> {
    read_text(path, Content::Json).map_err(|e| InputError::read(&e).in_file(path, None))
}

/// The opening the pose2d and pose3d readers share: the document parsed (errors name the line and
/// column), and a format version other than this build's `supported` one refused.
pub(crate) fn parse_versioned<T: DeserializeOwned>(
    text: &str,
    path: &Path,
    supported: u32,
    version: impl Fn(&T) -> u32,
) -> Result<T, InputError> {
    let err = |kind, message: String| InputError::new(kind, message).in_file(path, None);
    let raw: T = serde_json::from_str(text).map_err(|e| err(Syntax, crate::json::placed(&e)))?;
    if version(&raw) != supported {
        return Err(err(
            Version,
            format!("format version {} is not supported (this build reads version {supported})", version(&raw)),
        ));
    }
    Ok(raw)
}

/// Maps each listed joint name to its canonical slot; rejects unknown, duplicate or missing names.
pub fn joint_order(names: &[String]) -> Result<Vec<usize>, String> {
    let mut seen = [false; JOINT_COUNT];
    let mut order = Vec::with_capacity(names.len());
    for name in names {
        let joint = Joint::from_name(name).ok_or_else(|| format!("unknown joint name {name:?}"))?;
        if std::mem::replace(&mut seen[joint.index()], true) {
            return Err(format!("joint {name:?} is listed twice"));
        }
        order.push(joint.index());
    }
    let missing: Vec<&str> = Joint::ALL.iter().filter(|j| !seen[j.index()]).map(|j| j.name()).collect();
    if !missing.is_empty() {
        return Err(format!("missing joints: {}", missing.join(", ")));
    }
    Ok(order)
}

/// A document as read: the format's fields, and the unknown top-level ones that are kept. Read
/// field by field rather than through serde's `flatten`, which would buffer the whole document
/// (its frames too) as an untyped tree first.
struct RawDocument {
    version: u32,
    units: String,
    joints: Vec<String>,
    fps: f64,
    frames: Vec<RawFrame>,
    extra: serde_json::Map<String, serde_json::Value>,
}

impl<'de> Deserialize<'de> for RawDocument {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<RawDocument, D::Error> {
        use serde::de::{Error, MapAccess, Visitor};
        struct Fields;
        impl<'de> Visitor<'de> for Fields {
            type Value = RawDocument;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a pose3d document {\"version\", \"units\", \"joints\", \"fps\", \"frames\", ...}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<RawDocument, A::Error> {
                let (mut version, mut units, mut joints, mut fps, mut frames) = (None, None, None, None, None);
                let mut extra = serde_json::Map::new();
                let mut seen = std::collections::BTreeSet::new();
                while let Some(key) = next_new_key(&mut access, &mut seen)? {
                    match key.as_str() {
                        "version" => version = Some(access.next_value()?),
                        "units" => units = Some(access.next_value()?),
                        "joints" => joints = Some(access.next_value()?),
                        "fps" => fps = Some(access.next_value()?),
                        "frames" => frames = Some(access.next_value()?),
                        _ => keep_unknown(&mut access, key, &mut extra)?,
                    }
                }
                Ok(RawDocument {
                    version: version.ok_or_else(|| A::Error::missing_field("version"))?,
                    units: units.ok_or_else(|| A::Error::missing_field("units"))?,
                    joints: joints.ok_or_else(|| A::Error::missing_field("joints"))?,
                    fps: fps.ok_or_else(|| A::Error::missing_field("fps"))?,
                    frames: frames.ok_or_else(|| A::Error::missing_field("frames"))?,
                    extra,
                })
            }
        }
        deserializer.deserialize_map(Fields)
    }
}

/// The top-level fields of the format itself.
const RESERVED: [&str; 5] = ["version", "units", "joints", "fps", "frames"];

/// A frame as written.
#[derive(Serialize)]
struct FrameOut<'a> {
    frame: u64,
    points: &'a [Point3; JOINT_COUNT],
    #[serde(flatten)]
    extra: &'a serde_json::Map<String, serde_json::Value>,
}

/// A frame as read: its number, its points, and the fields beyond them that are kept.
struct RawFrame {
    frame: u64,
    points: Vec<Point3>,
    extra: serde_json::Map<String, serde_json::Value>,
}

/// An unknown field longer than this (as JSON text) is read past, not kept: nothing in pointlight
/// reads such fields back, and a value tree costs many times its text (a 60 MB array took 1.9 GB).
pub const MAX_KEPT_FIELD_BYTES: usize = 64 << 10;
/// At most this much unknown-field text is kept of a whole document.
pub const MAX_KEPT_BYTES: usize = 8 << 20;

thread_local! {
    /// Unknown-field text kept so far by the document being read.
    static KEPT_BYTES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The next key of an object, refused when the object gave it before.
fn next_new_key<'de, A: serde::de::MapAccess<'de>>(
    access: &mut A,
    seen: &mut std::collections::BTreeSet<String>,
) -> Result<Option<String>, A::Error> {
    let key = access.next_key::<String>()?;
    match key {
        Some(key) if !seen.insert(key.clone()) => Err(serde::de::Error::custom(format!("duplicate field `{key}`"))),
        key => Ok(key),
    }
}

/// Reads the value of the unknown field `key` as raw text and keeps it in `extra` where [`kept`]
/// allows.
fn keep_unknown<'de, A: serde::de::MapAccess<'de>>(
    access: &mut A,
    key: String,
    extra: &mut serde_json::Map<String, serde_json::Value>,
) -> Result<(), A::Error> {
    let raw: Box<serde_json::value::RawValue> = access.next_value()?;
    // A value kept but unreadable (a number beyond f64, 1e400) is refused, not dropped: a
    // dropped `floor` would read as no floor.
    let value = kept(&raw).map_err(|e| serde::de::Error::custom(format!("{key}: {}", crate::json::unplaced(&e))))?;
    if let Some(value) = value {
        extra.insert(key, value);
    }
    Ok(())
}

/// An unknown field's value, kept when it is short and the document's allowance holds.
fn kept(raw: &serde_json::value::RawValue) -> Result<Option<serde_json::Value>, serde_json::Error> {
    let len = raw.get().len();
    let room = KEPT_BYTES.with(|kept| {
        let fits = len <= MAX_KEPT_FIELD_BYTES && kept.get() + len <= MAX_KEPT_BYTES;
        if fits {
            kept.set(kept.get() + len);
        }
        fits
    });
    room.then(|| serde_json::from_str(raw.get())).transpose()
}

impl<'de> Deserialize<'de> for RawFrame {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<RawFrame, D::Error> {
        use serde::de::{Error, MapAccess, Visitor};
        struct Fields;
        impl<'de> Visitor<'de> for Fields {
            type Value = RawFrame;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a frame object {\"frame\", \"points\", ...}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut access: A) -> Result<RawFrame, A::Error> {
                let (mut frame, mut points) = (None, None);
                let mut extra = serde_json::Map::new();
                let mut seen = std::collections::BTreeSet::new();
                while let Some(key) = next_new_key(&mut access, &mut seen)? {
                    match key.as_str() {
                        "frame" => frame = Some(access.next_value()?),
                        "points" => points = Some(access.next_value()?),
                        _ => keep_unknown(&mut access, key, &mut extra)?,
                    }
                }
                let frame = frame.ok_or_else(|| A::Error::missing_field("frame"))?;
                let points = points.ok_or_else(|| A::Error::missing_field("points"))?;
                Ok(RawFrame { frame, points, extra })
            }
        }
        deserializer.deserialize_map(Fields)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_spaced_beyond_any_frame_rate_are_refused() {
        let mut doc = document();
        doc.frames.truncate(2);
        doc.frames[1].frame = 1_000_000_000_000_000;
        let e = doc.to_sequence().unwrap_err();
        assert!(e.contains("frames 0 and 1000000000000000 are 1000000000000000 apart") && e.contains("0.1"), "{e}");
        doc.frames[1].frame = 600;
        assert_eq!(doc.to_sequence().unwrap().fps, 0.1);
    }

    fn document() -> Document {
        let mut points = [[0.0; 3]; JOINT_COUNT];
        for (i, p) in points.iter_mut().enumerate() {
            *p = [i as f64 * 0.125, 1.0 - i as f64 * 0.0625, 0.1 + i as f64];
        }
        let mut doc = Document::from_sequence(&Sequence { fps: 60.0, frames: vec![Pose::new(points); 3] });
        doc.frames[1].extra.insert("log_prior".into(), serde_json::json!(-3.5));
        doc.extra.insert("bone_lengths".into(), serde_json::json!({"torso": 0.5}));
        doc.extra.insert("bone_lengths_source".into(), serde_json::json!("given"));
        doc
    }

    #[test]
    fn an_extra_field_cannot_replace_the_formats_own() {
        let mut doc = document();
        doc.extra.insert("fps".into(), serde_json::json!(1));
        let e = doc.write_json(&mut Vec::new()).unwrap_err();
        assert!(e.to_string().contains("\"fps\""), "{e}");
    }

    #[test]
    fn round_trips_with_extra_fields() {
        let doc = document();
        let mut bytes = Vec::new();
        doc.write_json(&mut bytes).unwrap();
        let back = Document::from_json_str(std::str::from_utf8(&bytes).unwrap(), Path::new("x.json")).unwrap();
        assert_eq!(back, doc);
    }

    #[test]
    fn long_unknown_fields_are_read_past_not_kept() {
        let mut doc = document();
        let long = serde_json::json!(vec![1.5; 20_000]);
        doc.extra.insert("samples".into(), long.clone());
        doc.frames[0].extra.insert("candidates".into(), long);
        let mut bytes = Vec::new();
        doc.write_json(&mut bytes).unwrap();
        let back = Document::from_json_str(std::str::from_utf8(&bytes).unwrap(), Path::new("x.json")).unwrap();
        // The short ones stay; the 60 KB-and-more ones, which a value tree inflates many times
        // (a 60 MB array took 1.9 GB), are not kept.
        assert!(!back.extra.contains_key("samples") && back.extra.contains_key("bone_lengths_source"));
        assert!(!back.frames[0].extra.contains_key("candidates"));
        assert_eq!(back.frames[1].extra["log_prior"], serde_json::json!(-3.5));
        assert_eq!(back.frames, document().frames);
        // Duplicate fields are still refused, at the top and in a frame.
        let text = std::str::from_utf8(&bytes).unwrap();
        for (twice, field) in [
            (text.replacen("\"units\":\"m\"", "\"units\":\"m\",\"fps\":3", 1), "fps"),
            (text.replacen("{\"frame\":0,", "{\"frame\":0,\"frame\":0,", 1), "frame"),
        ] {
            let e = Document::from_json_str(&twice, Path::new("x.json")).unwrap_err().to_string();
            assert!(e.contains(&format!("duplicate field `{field}`")), "{e}");
        }
    }

    #[test]
    fn reorders_joints_given_in_another_order() {
        let text = r#"{"version":1,"units":"m","fps":30,"joints":["right_shoulder","left_shoulder","left_elbow","right_elbow","left_wrist","right_wrist","left_hip","right_hip","left_knee","right_knee","left_ankle","right_ankle"],
          "frames":[{"frame":0,"points":[[1,0,0],[2,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]}]}"#;
        let doc = Document::from_json_str(text, Path::new("a.json")).unwrap();
        assert_eq!(doc.frames[0].pose.joint(Joint::RightShoulder), [1.0, 0.0, 0.0]);
        assert_eq!(doc.frames[0].pose.joint(Joint::LeftShoulder), [2.0, 0.0, 0.0]);
    }

    #[test]
    fn bad_documents_name_file_and_place() {
        let doc = document();
        let mut bytes = Vec::new();
        doc.write_json(&mut bytes).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let cases = [
            (text.replace("\"version\":1", "\"version\":2"), "version 2"),
            (text.replace("\"left_hip\"", "\"left_toe\""), "unknown joint"),
            (text.replace("\"left_hip\"", "\"left_shoulder\""), "listed twice"),
            (text[..text.len() / 2].to_string(), "line"),
            (text.replacen("[0.0,1.0,0.1],", "", 1), "expected 12 points"),
            (
                text.replacen("[0.0,1.0,0.1]", "[0.0,1e308,0.1]", 1),
                "frame 0: joint left_shoulder: y must be within ±10000 m, got 1e308",
            ),
            (text.replace("\"fps\":60.0", "\"fps\":5e-324"), "fps must be 0.1 to 10000 fps, got 5e-324"),
            (text.replace("\"fps\":60.0", "\"fps\":1e308"), "fps must be 0.1 to 10000 fps, got 1e308"),
            (
                text.replacen("{\"frame\":1,", "{\"frame\":1,\"contacts\":[\"left\",\"middle\"],", 1),
                "frame 1: contacts must be a list of \"left\" and \"right\"",
            ),
            (
                text.replacen("{\"frame\":2,", "{\"frame\":2,\"contacts\":[\"left\",\"left\"],", 1),
                "frame 2: contacts must be a list of \"left\" and \"right\", each at most once",
            ),
            (
                text.replacen("\"units\":\"m\",", "\"units\":\"m\",\"floor\":{\"up\":[0,2,0],\"height\":0},", 1),
                "floor must be {\"up\": [x, y, z] (a unit vector)",
            ),
            (
                text.replacen("\"units\":\"m\",", "\"units\":\"m\",\"floor\":{\"up\":[0,1,0],\"height\":1e400},", 1),
                "floor: number out of range",
            ),
        ];
        for (bad, needle) in cases {
            let e = Document::from_json_str(&bad, Path::new("bad.pose3d.json")).unwrap_err().to_string();
            assert!(e.contains("bad.pose3d.json") && e.contains(needle), "{e}");
        }
    }

    #[test]
    fn refuses_to_write_nan() {
        let mut doc = document();
        doc.frames[2].pose.points[4][1] = f64::NAN;
        assert!(doc.write_json(&mut Vec::new()).is_err());
    }
}
