//! Automatic 2D detections to pose2d annotations: OpenPose per-frame JSON (BODY_25 or COCO-18),
//! COCO keypoint JSON (results lists and dataset files) and MediaPipe Pose landmarks (JSON or CSV).
//!
//! Each reader maps its keypoints to our 12 joints and keeps every detected person with a box
//! around its keypoints ([`Detections`]); the shared part then picks one person per frame
//! ([`Person`]: by index, or the largest one tracked by box overlap), drops joints below the
//! confidence threshold and builds the [`pose2d::Document`](pointlight_skeleton::pose2d::Document).
#![warn(missing_docs)]

pub mod coco;
mod detections;
mod json;
pub mod mediapipe;
pub mod openpose;

pub use detections::{build, BoundingBox, DetectedFrame, Detection, Detections, Imported, Options, Person};
pub use openpose::OpenPoseModel;
/// Bad detector output (or a bad option): the shared input error.
pub use pointlight_skeleton::InputError as ImportError;

use std::path::Path;

/// The detector that wrote the input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A folder of `*_keypoints.json` files or one such file; the model is found from the
    /// keypoint count unless given.
    OpenPose(Option<OpenPoseModel>),
    /// A COCO keypoint file (results or dataset).
    Coco,
    /// MediaPipe Pose landmarks (JSON, long or wide CSV).
    MediaPipe,
}

impl Format {
    /// The confidence threshold when none is given. OpenPose reports faint part-affinity
    /// matches with confidences near 0 that are usually wrong; COCO visibilities and MediaPipe
    /// visibilities are kept as they are.
    pub fn default_min_confidence(self) -> f64 {
        match self {
            Format::OpenPose(_) => 0.1,
            Format::Coco | Format::MediaPipe => 0.0,
        }
    }
}

/// Reads `input` as `format` and builds the pose2d document under `options`.
pub fn import(format: Format, input: &Path, options: &Options) -> Result<Imported, ImportError> {
    // Before reading: MediaPipe's reader scales by the image size.
    options.validate()?;
    let detections = match format {
        Format::OpenPose(model) => openpose::read(input, model)?,
        Format::Coco => coco::read(input)?,
        Format::MediaPipe => mediapipe::read(input, options.image_size)?,
    };
    build(input, detections, options, format.default_min_confidence())
}

/// [`import`] of one file's text already in memory (for OpenPose, one frame file: frame 0);
/// `path` names it in errors.
pub fn import_text(format: Format, text: &str, path: &Path, options: &Options) -> Result<Imported, ImportError> {
    options.validate()?;
    let detections = match format {
        Format::OpenPose(model) => openpose::parse_frame(text, path, model)?,
        Format::Coco => coco::parse(text, path)?,
        Format::MediaPipe => mediapipe::parse(text, path, options.image_size)?,
    };
    build(path, detections, options, format.default_min_confidence())
}
