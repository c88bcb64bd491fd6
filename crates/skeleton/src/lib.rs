//! The canonical skeleton of pointlight: 12 joints, 11 segments, poses in metres.
//!
//! Every file format of the project names joints and segments with the strings
//! defined here, in this order. Nothing in this crate knows about parsers,
//! priors or cameras.
#![warn(missing_docs)]

pub mod error;
mod fsutil;
pub mod input;
mod joints;
pub mod json;
pub mod mat3;
mod pose;
pub mod pose2d;
pub mod pose3d;
pub mod ranges;
pub mod simd;
pub mod vec3;

pub use error::{InputError, InputErrorKind};
pub use fsutil::{
    before_signal_exit, remove_output, remove_temp_files_on_signals, write_atomic, write_folder_atomic, STDOUT,
};
pub use joints::{Endpoint, Joint, Segment, JOINT_COUNT, SEGMENT_COUNT};
pub use pose::{Point3, Pose, Sequence};
