//! Any bytes as a openpose file through `reconstruct import`'s reader and the shared mapping to the
//! 12 joints: an error is the expected answer to bad input, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pointlight_import::Format;

#[path = "import_common.rs"]
mod import_common;

fuzz_target!(|data: &[u8]| import_common::run(Format::OpenPose(None), "frame_000000000000_keypoints.json", data));
