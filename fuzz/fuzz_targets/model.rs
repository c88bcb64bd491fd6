//! Any bytes as a model file's payload, framed as the file format frames it (the released model's
//! magic and version, the length, the payload, its SHA-256), so that the fuzzer reaches the
//! decoder and the checks behind the checksum: an error is the expected answer, never a panic or
//! an allocation sized from a count in the payload (`-rss_limit_mb` catches those).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sha2::{Digest, Sha256};

const RELEASED: &[u8] = include_bytes!("../../models/prior-v1.bin");

fuzz_target!(|payload: &[u8]| {
    let mut file = RELEASED[..12].to_vec();
    file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    file.extend_from_slice(payload);
    let sum = Sha256::digest(&file);
    file.extend_from_slice(&sum);
    let _ = pointlight_prior::Prior::from_bytes(&file, "fuzz.bin");
});
