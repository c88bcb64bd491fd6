//! Any UTF-8 text through the joint-map reader: an error is the expected answer to bad input,
//! never a panic; a map it accepts names 12 different source joints.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pointlight_mocap::JointMap;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(map) = JointMap::from_json_str(text, Path::new("map.json")) else { return };
    let mut names = map.names.to_vec();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 12, "two joints name one source joint");
});
