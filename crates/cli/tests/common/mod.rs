//! Test zips, built in the test (shared by the extract and fit tests).

use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;

/// Writes a zip of `members` (name, bytes) to `path`, deflated, or stored when `stored` (so a
/// test can corrupt a member's bytes in place).
pub fn write_zip(path: &Path, members: &[(&str, &[u8])], stored: bool) {
    let method = if stored { zip::CompressionMethod::Stored } else { zip::CompressionMethod::Deflated };
    let mut writer = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, bytes) in members {
        writer.start_file(*name, SimpleFileOptions::default().compression_method(method)).unwrap();
        writer.write_all(bytes).unwrap();
    }
    writer.finish().unwrap();
}
