//! Zip archives walked like folders: members sorted, AMC paired with ASF in the same zip folder,
//! errors naming archive, member and line, and no trust in a member's declared size.

use pointlight_mocap::{extract_tree, read_motion_file, ExtractOptions, FrameRates, TreeReport, MAX_MEMBER_BYTES};
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures");

fn fixture(name: &str) -> PathBuf {
    Path::new(FIXTURES).join(name)
}

/// A zip of `members` (name, bytes), deflated, or stored when `stored` (so bytes can be corrupted in place).
fn zip_bytes(members: &[(&str, &[u8])], stored: bool) -> Vec<u8> {
    let method = if stored { CompressionMethod::Stored } else { CompressionMethod::Deflated };
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, bytes) in members {
        writer.start_file(*name, SimpleFileOptions::default().compression_method(method)).unwrap();
        writer.write_all(bytes).unwrap();
    }
    writer.finish().unwrap().into_inner()
}

fn walk(root: &Path, rates: &FrameRates) -> TreeReport {
    extract_tree(root, &ExtractOptions::default(), rates, &|_| {})
}

#[test]
fn a_zip_is_walked_like_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    let bvh = std::fs::read(fixture("bvh/mb_cm_yup.bvh")).unwrap();
    let asf = std::fs::read(fixture("asf-amc/cmu-walk.asf")).unwrap();
    let amc = std::fs::read(fixture("asf-amc/cmu-walk_01.amc")).unwrap();
    let zip = dir.path().join("sub/dump.zip");
    std::fs::create_dir_all(zip.parent().unwrap()).unwrap();
    let members: [(&str, &[u8]); 6] = [
        ("walk/cmu-walk_01.amc", &amc),
        ("08/08_01.bvh", &bvh),
        ("walk/cmu-walk.asf", &asf),
        ("08/broken.bvh", b"HIERARCHY\nROOT\n"),
        ("walk/other.asf", b"not this one"),
        ("notes.txt", b"not motion"),
    ];
    std::fs::write(&zip, zip_bytes(&members, false)).unwrap();

    let report = walk(&zip, &FrameRates::default());
    let names: Vec<(&str, Option<&str>)> =
        report.extracted.iter().map(|f| (f.relative.as_str(), f.member.as_deref())).collect();
    assert_eq!(names, [("08/08_01.bvh", Some("08/08_01.bvh")), ("walk/cmu-walk_01.amc", Some("walk/cmu-walk_01.amc"))]);
    assert!(report.extracted.iter().all(|f| f.path == zip));
    // The same sequences as the files on disk, and the bytes' digests of the motion file and its ASF.
    assert_eq!(
        report.extracted[0].sequence,
        read_motion_file(&fixture("bvh/mb_cm_yup.bvh"), None, &ExtractOptions::default()).unwrap()
    );
    assert_eq!(
        report.extracted[1].sequence,
        read_motion_file(&fixture("asf-amc/cmu-walk_01.amc"), None, &ExtractOptions::default()).unwrap()
    );
    assert_eq!(report.extracted[1].sequence.frames.len(), 3);
    let inputs: Vec<&str> = report.extracted[1].inputs.iter().map(|(name, _)| name.as_str()).collect();
    assert_eq!(inputs, ["walk/cmu-walk_01.amc", "walk/cmu-walk.asf"]);
    use sha2::Digest;
    assert_eq!(report.extracted[1].inputs[1].1, <[u8; 32]>::from(sha2::Sha256::digest(&asf)));
    assert_eq!(report.skipped.len(), 1, "{:?}", report.skipped);
    let shown = report.skipped[0].to_string();
    assert!(shown.starts_with(&format!("{}:08/broken.bvh:2: ROOT without a name", zip.display())), "{shown}");

    // Inside a folder, the zip is a folder named after it; rules match through it.
    std::fs::copy(fixture("bvh/max_in_zup.bvh"), dir.path().join("a.bvh")).unwrap();
    let rates = FrameRates::parse("sub/dump.zip/08/*.bvh 50\n", Path::new("r.txt")).unwrap();
    let report = walk(dir.path(), &rates);
    let names: Vec<&str> = report.extracted.iter().map(|f| f.relative.as_str()).collect();
    assert_eq!(names, ["a.bvh", "sub/dump.zip/08/08_01.bvh", "sub/dump.zip/walk/cmu-walk_01.amc"]);
    let fps: Vec<(f64, bool)> = report.extracted.iter().map(|f| (f.sequence.fps, f.fps_overridden)).collect();
    assert_eq!(fps, [(30.0, false), (50.0, true), (120.0, false)]);
    // --fps overrides every file.
    let options = ExtractOptions { fps: Some(24.0), ..ExtractOptions::default() };
    let report = extract_tree(&zip, &options, &FrameRates::default(), &|_| {});
    assert!(report.extracted.iter().all(|f| f.sequence.fps == 24.0 && f.fps_overridden));
}

/// Sets the uncompressed size of the only member, in its local header and in the central directory.
fn forge_size(bytes: &mut [u8], size: u32) {
    for (signature, offset) in [(b"PK\x03\x04", 22), (b"PK\x01\x02", 24)] {
        let at = bytes.windows(4).position(|w| w == signature).unwrap();
        bytes[at + offset..at + offset + 4].copy_from_slice(&size.to_le_bytes());
    }
}

#[test]
fn corrupt_truncated_forged_and_escaping_members_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bvh = std::fs::read(fixture("bvh/mb_cm_yup.bvh")).unwrap();
    let error_of = |name: &str, bytes: &[u8]| {
        let zip = dir.path().join(name);
        std::fs::write(&zip, bytes).unwrap();
        let report = walk(&zip, &FrameRates::default());
        assert!(report.extracted.is_empty());
        assert_eq!(report.skipped.len(), 1, "{:?}", report.skipped);
        let shown = report.skipped[0].to_string();
        assert!(shown.starts_with(&zip.display().to_string()), "{shown}");
        shown
    };

    // A flipped byte in a stored member fails its CRC.
    let mut bytes = zip_bytes(&[("d/x.bvh", &bvh)], true);
    let at = bytes.windows(6).position(|w| w == b"Frames").unwrap();
    bytes[at] = b'f';
    let e = error_of("crc.zip", &bytes);
    assert!(e.contains(":d/x.bvh: ") && e.to_lowercase().contains("checksum"), "{e}");

    // A cut archive has no central directory.
    let bytes = zip_bytes(&[("d/x.bvh", &bvh)], false);
    let e = error_of("cut.zip", &bytes[..bytes.len() / 2]);
    assert!(e.contains("not a readable zip archive"), "{e}");

    // A member claiming 4 GiB is refused before any read (no 4 GiB buffer).
    let mut bytes = zip_bytes(&[("d/x.bvh", &bvh)], false);
    forge_size(&mut bytes, u32::MAX);
    let e = error_of("bomb.zip", &bytes);
    assert!(
        e.contains(":d/x.bvh: declares 4294967295 bytes") && e.contains(&format!("{} MiB", MAX_MEMBER_BYTES >> 20)),
        "{e}"
    );

    // A stored member holding more than it declares is refused, not read on.
    let mut bytes = zip_bytes(&[("d/x.bvh", &bvh)], true);
    forge_size(&mut bytes, 100);
    let e = error_of("short.zip", &bytes);
    assert!(e.contains(":d/x.bvh: holds more than the 100 bytes it declares"), "{e}");

    let e = error_of("escape.zip", &zip_bytes(&[("../x.bvh", &bvh)], false));
    assert!(e.contains(":../x.bvh: unsafe member name"), "{e}");
}
