//! OpenPose `--write_json` output: one `*_keypoints.json` file per frame,
//! `{"version": 1.3, "people": [{"pose_keypoints_2d": [x0, y0, c0, x1, y1, c1, ...], ...}]}`.
//!
//! Coordinates are taken as pixels (OpenPose's default `--keypoint_scale 0`). An undetected
//! keypoint is written as (0, 0, 0): any keypoint with confidence 0 is missing.

use crate::detections::{check_confidence, check_keypoint, number_frames};
use crate::json::{self, numbers};
use crate::{DetectedFrame, Detection, Detections, ImportError};
use pointlight_fileio::input::Content;
use pointlight_skeleton::pose2d::Point;
use pointlight_skeleton::ranges::PIXELS;
use pointlight_skeleton::InputErrorKind::{Syntax, Value};
use pointlight_skeleton::JOINT_COUNT;
use std::path::{Path, PathBuf};

/// The keypoint layouts of OpenPose's body models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpenPoseModel {
    /// 25 keypoints: 0 Nose, 1 Neck, 2 RShoulder, 3 RElbow, 4 RWrist, 5 LShoulder, 6 LElbow,
    /// 7 LWrist, 8 MidHip, 9 RHip, 10 RKnee, 11 RAnkle, 12 LHip, 13 LKnee, 14 LAnkle, 15-24 eyes,
    /// ears and feet.
    Body25,
    /// 18 keypoints: as BODY_25 up to 7 LWrist, then 8 RHip, 9 RKnee, 10 RAnkle, 11 LHip,
    /// 12 LKnee, 13 LAnkle, 14-17 eyes and ears.
    Coco18,
}

impl OpenPoseModel {
    /// Keypoints per person in this model's output.
    pub fn keypoint_count(self) -> usize {
        match self {
            OpenPoseModel::Body25 => 25,
            OpenPoseModel::Coco18 => 18,
        }
    }

    /// The model's name, as in `--openpose-model`.
    pub fn name(self) -> &'static str {
        match self {
            OpenPoseModel::Body25 => "BODY_25",
            OpenPoseModel::Coco18 => "COCO-18",
        }
    }

    /// The keypoint index of each of our joints, in canonical joint order.
    pub fn source_indices(self) -> [usize; JOINT_COUNT] {
        match self {
            OpenPoseModel::Body25 => [5, 2, 6, 3, 7, 4, 12, 9, 13, 10, 14, 11],
            OpenPoseModel::Coco18 => [5, 2, 6, 3, 7, 4, 11, 8, 12, 9, 13, 10],
        }
    }

    fn from_count(numbers: usize) -> Option<OpenPoseModel> {
        [OpenPoseModel::Body25, OpenPoseModel::Coco18].into_iter().find(|m| 3 * m.keypoint_count() == numbers)
    }
}

const SUFFIX: &str = "_keypoints.json";

/// The frame files: `input` itself, or every `*_keypoints.json` in the folder `input`.
fn frame_files(input: &Path) -> Result<Vec<PathBuf>, ImportError> {
    if !input.is_dir() {
        return Ok(vec![input.to_path_buf()]);
    }
    let io = |e: std::io::Error| ImportError::read(&e).at_place(input, None);
    let mut files = Vec::new();
    for entry in std::fs::read_dir(input).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(SUFFIX)) {
            // A FIFO or a device would block the read or never end.
            if !path.is_file() {
                return Err(ImportError::value("is not a regular file").at_place(&path, None));
            }
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(ImportError::value(format!("the folder holds no *{SUFFIX} files")).at_place(input, None));
    }
    Ok(files)
}

/// Reads one frame file: every person, mapped to our joints.
fn read_frame(path: &Path, model: Option<OpenPoseModel>) -> Result<Vec<Detection>, ImportError> {
    frame_people(&json::read_text(path, Content::Json)?, path, model)
}

/// One frame file's text as a clip of one frame (numbered 0); `path` names it in errors.
pub fn parse_frame(text: &str, path: &Path, model: Option<OpenPoseModel>) -> Result<Detections, ImportError> {
    let people = frame_people(text, path, model)?;
    Ok(Detections { frames: vec![DetectedFrame { frame: 0, people }], image_size: None, fps: None })
}

/// Every person of one frame file's text, mapped to our joints.
fn frame_people(text: &str, path: &Path, model: Option<OpenPoseModel>) -> Result<Vec<Detection>, ImportError> {
    let value = json::parse(text, path)?;
    let err = |kind, place: Option<String>, m: String| ImportError::new(kind, m).at_place(path, place);
    let people = value.get("people").and_then(|p| p.as_array()).ok_or_else(|| {
        err(Syntax, None, "expected an object with a \"people\" list (OpenPose --write_json output)".into())
    })?;
    people
        .iter()
        .enumerate()
        .map(|(p, person)| {
            let place = || Some(format!("person {p}"));
            let field = person.get("pose_keypoints_2d").ok_or_else(|| err(Syntax, place(), "no pose_keypoints_2d".into()))?;
            let values = numbers(field, "pose_keypoints_2d").map_err(|m| err(Syntax, place(), m))?;
            let found = OpenPoseModel::from_count(values.len());
            let model = match (model, found) {
                (Some(m), _) if 3 * m.keypoint_count() == values.len() => m,
                (None, Some(m)) => m,
                (Some(m), _) => {
                    let m = format!("pose_keypoints_2d has {} numbers, {} needs {}", values.len(), m.name(), 3 * m.keypoint_count());
                    return Err(err(Syntax, place(), m));
                }
                (None, None) => {
                    let m = format!(
                        "pose_keypoints_2d has {} numbers: expected 75 (BODY_25) or 54 (COCO-18), x, y, confidence per keypoint",
                        values.len()
                    );
                    return Err(err(Syntax, place(), m));
                }
            };
            let keypoints = values
                .chunks_exact(3)
                .enumerate()
                .map(|(k, xyc)| {
                    let c = check_confidence(xyc[2], &format!("the confidence of keypoint {k}")).map_err(|m| err(Value, place(), m))?;
                    let uv = check_keypoint([xyc[0], xyc[1]], PIXELS, &format!("keypoint {k}")).map_err(|m| err(Value, place(), m))?;
                    Ok((c > 0.0).then_some(Point { uv, confidence: Some(c) }))
                })
                .collect::<Result<Vec<_>, ImportError>>()?;
            Ok(Detection::from_keypoints(&keypoints, &model.source_indices(), None))
        })
        .collect()
}

/// Reads a folder of frame files (or one file). The frame number is the integer before
/// `_keypoints.json` when every file has a distinct one, else the position in name order.
pub fn read(input: &Path, model: Option<OpenPoseModel>) -> Result<Detections, ImportError> {
    let named = frame_files(input)?
        .into_iter()
        .map(|path| {
            let stem = path.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            (stem.strip_suffix("_keypoints").unwrap_or(&stem).to_string(), path)
        })
        .collect();
    let frames = number_frames(named)
        .into_iter()
        .map(|(frame, path)| Ok(DetectedFrame { frame, people: read_frame(&path, model)? }))
        .collect::<Result<_, ImportError>>()?;
    Ok(Detections { frames, image_size: None, fps: None })
}
