//! Any UTF-8 text through the pose2d reader, and a document it accepts back through the writer
//! and reader: an error is the expected answer to bad input, never a panic, and a document that
//! was read must be written and read back unchanged.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pointlight_skeleton::pose2d::Document;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(doc) = Document::from_json_str(text, Path::new("fuzz.pose2d.json")) else { return };
    let mut out = Vec::new();
    doc.write_json(&mut out).expect("a document that was read can be written");
    let again = Document::from_json_str(std::str::from_utf8(&out).expect("UTF-8"), Path::new("again.json"))
        .expect("a written document reads back");
    assert_eq!(again, doc);
});
