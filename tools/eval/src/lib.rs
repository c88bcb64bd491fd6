//! Held-out evaluation of pointlight.
//!
//! Real motion of a subject the prior never saw is projected through synthetic cameras with
//! click noise, lifted back to 3D by `pointlight-lift`, and compared with the truth. Every
//! number of `docs/eval.md` comes from the metrics of this crate, including those of the
//! external learned baseline (whose predictions are read back and scored here).
#![warn(missing_docs)]

pub use pointlight_prior::camera;
pub mod data;
pub mod detector;
pub mod example;
pub mod exchange;
pub mod export;
pub mod harness;
pub mod lengths;
pub mod metrics;
pub mod missing;
pub mod motion;
pub mod protocol;
pub mod report;
pub mod signs;
pub mod studios;
pub mod table;
pub mod tuning;
pub mod unlike;
pub mod video;
