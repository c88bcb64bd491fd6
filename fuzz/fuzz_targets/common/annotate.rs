//! What the annotate targets share: a kept temporary folder with a four-image folder and a video
//! file (its bytes are never decoded), opened as sources.
use std::path::PathBuf;

use pointlight_annotate::Source;

/// The folder, the image folder's source and the video's.
pub fn sources() -> (PathBuf, Source, Source) {
    let dir = tempfile::tempdir().expect("a temporary folder").keep();
    std::fs::create_dir(dir.join("images")).unwrap();
    for name in ["a.png", "b.png", "c.png", "d.png"] {
        std::fs::write(dir.join("images").join(name), b"not decoded").unwrap();
    }
    std::fs::write(dir.join("video.mp4"), b"not decoded").unwrap();
    let images = Source::open(&dir.join("images")).unwrap();
    let video = Source::open(&dir.join("video.mp4")).unwrap();
    (dir, images, video)
}
