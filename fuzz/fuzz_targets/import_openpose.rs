//! Any UTF-8 text as openpose output through `reconstruct import`'s reader and the shared mapping to
//! the 12 joints (`import_text`, the file reader's path without the file): an error is the
//! expected answer to bad input, never a panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pointlight_import::{import_text, Format, Options};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = import_text(Format::OpenPose(None), text, Path::new("frame_000000000000_keypoints.json"), &Options::default());
    }
});
