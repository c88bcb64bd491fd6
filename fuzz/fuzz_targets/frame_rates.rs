//! Any UTF-8 text through the frame-rate rules reader: an error is the expected answer to bad
//! input, never a panic (globset's regex compiler once panicked on nested braces); the rules it
//! accepts match any path without panicking.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pointlight_mocap::FrameRates;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(rates) = FrameRates::parse(text, Path::new("rates.txt")) else { return };
    for rule in rates.rules() {
        assert!(rule.fps.is_finite() && rule.fps > 0.0);
    }
    let _ = rates.fps_for("cmu-daz-bvh/salsa/salsa-01.bvh");
});
