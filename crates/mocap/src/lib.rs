//! Motion-capture ingestion: BVH and ASF/AMC files to 12-joint sequences in metres, y up.
//!
//! Each parser produces [`NamedTracks`]: world positions of every joint of the source rig.
//! Profiles then pick the 12 canonical joints by name, and normalisation converts units
//! and the up axis. The parsers know nothing of GMMs.

pub mod acclaim;
pub mod bvh;
mod error;
mod tracks;

pub use error::MocapError;
pub use tracks::NamedTracks;
