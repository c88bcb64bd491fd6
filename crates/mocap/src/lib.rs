//! Motion-capture ingestion: BVH and ASF/AMC files to 12-joint sequences in metres, y up.
//!
//! Each parser produces [`NamedTracks`]: world positions of every joint of the source rig.
//! Profiles then pick the 12 canonical joints by name, and normalisation converts units
//! and the up axis. The parsers know nothing of GMMs.
#![warn(missing_docs)]

pub mod acclaim;
mod archive;
pub mod bvh;
mod extract;
mod frame_rates;
mod normalize;
mod path_globs;
pub mod profile;
mod tracks;

pub use archive::{is_zip, MAX_MEMBER_BYTES};
pub use extract::{extract_tree, find_asf, read_motion_file, ExtractedFile, TreeReport};
pub use frame_rates::{parse_fps, FrameRateRule, FrameRates};
pub use normalize::{detect_metres_per_unit, detect_up, parse_units, to_sequence, Axis, ExtractOptions, CMU_UNIT};
pub use path_globs::PathGlobs;
/// A motion file that does not read: the shared input error, placed by file, zip member and line.
pub use pointlight_skeleton::InputError as MocapError;
pub use profile::JointMap;
pub use tracks::{Anchor, NamedTracks};
