//! Any bytes as an annotate session sidecar (`<output>.session.json`), resumed on an image folder
//! (first byte even) or a video; `@SOURCE@` in the input stands for the source's path, so that
//! seeds can name it. An error is the expected answer, never a panic or an allocation sized from
//! the file; a session that resumes saves and resumes again unchanged, and its pose2d reads back.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pointlight_annotate::{sidecar_path, Session, Source};
use pointlight_skeleton::pose2d::Document;

#[path = "common/annotate.rs"]
mod common;

struct Place {
    sources: [Source; 2],
    output: PathBuf,
}

/// A four-image folder and a video file, made once in a kept temporary folder.
fn place() -> &'static Place {
    static PLACE: OnceLock<Place> = OnceLock::new();
    PLACE.get_or_init(|| {
        let (dir, images, video) = common::sources();
        let sources = [images, video];
        Place { sources, output: dir.join("out.pose2d.json") }
    })
}

fn replace(data: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len());
    let mut rest = data;
    while let Some(at) = rest.windows(from.len()).position(|w| w == from) {
        out.extend_from_slice(&rest[..at]);
        out.extend_from_slice(to);
        rest = &rest[at + from.len()..];
    }
    out.extend_from_slice(rest);
    out
}

fuzz_target!(|data: &[u8]| {
    let Some((&kind, text)) = data.split_first() else { return };
    let place = place();
    let source = &place.sources[usize::from(kind & 1)];
    let canonical = std::fs::canonicalize(source.path()).unwrap();
    let sidecar = sidecar_path(&place.output);
    let _ = std::fs::remove_file(&place.output);
    std::fs::write(&sidecar, replace(text, b"@SOURCE@", canonical.to_str().unwrap().as_bytes())).unwrap();
    let Ok(session) = Session::open(source, &place.output, None, None) else { return };
    session.save().expect("a resumed session saves");
    let again = Session::open(source, &place.output, None, None).expect("a saved session resumes");
    assert_eq!(again, session);
    if let Some(doc) = session.to_pose2d() {
        let read = Document::read(&place.output).expect("the saved pose2d reads back");
        assert_eq!(read, doc);
    }
});
