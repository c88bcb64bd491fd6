//! Any UTF-8 text through the BVH reader: it may return an error, never panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = pointlight_mocap::bvh::read_bvh(text, Path::new("fuzz.bvh"));
    }
});
