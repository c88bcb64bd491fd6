//! An ASF and an AMC text, split at the first NUL byte, through the Acclaim
//! reader: it may return an error, never panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some(split) = data.iter().position(|&b| b == 0) else { return };
    let (Ok(asf), Ok(amc)) = (std::str::from_utf8(&data[..split]), std::str::from_utf8(&data[split + 1..])) else {
        return;
    };
    let _ = pointlight_mocap::acclaim::read_asf_amc(asf, Path::new("fuzz.asf"), amc, Path::new("fuzz.amc"));
});
