//! The canonical skeleton of pointlight: 12 joints, 11 segments, poses in metres.
//!
//! Every file format of the project names joints and segments with the strings
//! defined here, in this order. Nothing in this crate knows about parsers,
//! priors or cameras.
#![warn(missing_docs)]

pub mod error;
mod joints;
pub mod json;
mod pose;
pub mod pose2d;
pub mod pose3d;
pub mod ranges;

pub use error::{InputError, InputErrorKind};
pub use joints::{Endpoint, Joint, Segment, JOINT_COUNT, SEGMENT_COUNT};
pub use pointlight_maths::Point3;
pub use pose::{Pose, Sequence};
