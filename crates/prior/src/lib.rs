//! The pose prior of pointlight: log p(pose) = upper + lower + coupling.
//!
//! - [`features`]: body-frame features, invariant to rotating the whole pose.
//! - [`Prior`]: the three GMMs and the bone-length statistics, with per-term scoring.
//! - [`train`](mod@train): from mocap sequences to a [`Prior`], deterministic for a given seed.
//! - [`signs`]: the depth-sign network, from a few frames' 2D joints to each segment's odds of
//!   pointing towards the camera, trained on the same takes through random cameras ([`camera`]).
//! - `info`: what a model records of how it was made (training parameters, data, likelihoods).
//! - `format`: the versioned, checksummed model file (the only module that knows its bytes, through
//!   stored structs of its own).
#![warn(missing_docs)]

mod bones;
pub mod camera;
pub mod data;
pub mod features;
mod format;
mod info;
mod model;
pub mod proportions;
pub mod signs;
pub mod train;

pub use bones::BoneLengthStats;
pub use features::{
    coupling_features, feature_fingerprint, lower_features, upper_features, COUPLING_DIM, FEATURE_SET_ID,
    FEATURE_VERSION, LOWER_DIM, UPPER_DIM,
};
pub use format::{checksum_hex, ModelError, ModelErrorKind, FORMAT_VERSION, MAGIC};
pub use info::{
    DataOrigin, DataSummary, HeldOut, ModelInfo, SignFit, SignTraining, SourceSummary, TermLikelihoods, TrainParams,
    Weighting, MAX_SIGN_EPOCHS,
};
pub use model::Prior;
pub use signs::SignModel;
pub use train::{evaluate, train, Take, Term, TermFit, TrainError, TrainEvent, TrainReport, Trained};
