//! Any UTF-8 text through `train-prior gmm`'s CSV reader: an error is the expected answer to bad
//! input, never a panic; what it accepts is a rectangle of bounded values.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pointlight_gmm::csv::{parse_vectors, MAX_ABS_VALUE, MAX_DIM};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok((values, dim)) = parse_vectors(text, Path::new("v.csv")) else { return };
    assert!((1..=MAX_DIM).contains(&dim) && values.len() % dim == 0);
    assert!(values.iter().all(|v| v.abs() <= MAX_ABS_VALUE));
});
