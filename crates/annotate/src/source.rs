//! What is annotated: a video file that the browser decodes itself, or a folder of still images.

use crate::AnnotateError;
use std::path::{Path, PathBuf};

/// Containers that Chromium and Firefox play with a `<video>` element (H.264/VP8/VP9/AV1/Theora).
const PLAYABLE_VIDEO: [(&str, &str); 4] =
    [("mp4", "video/mp4"), ("m4v", "video/mp4"), ("webm", "video/webm"), ("ogv", "video/ogg")];

/// Still images an `<img>` element shows.
const IMAGE: [(&str, &str); 3] = [("png", "image/png"), ("jpg", "image/jpeg"), ("jpeg", "image/jpeg")];

/// The frames to annotate.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// A video served as it is, with HTTP Range support so that the page can seek.
    Video { path: PathBuf, mime: &'static str },
    /// The images of a folder in file-name order; frame n is `files[n]`.
    Images { dir: PathBuf, files: Vec<PathBuf> },
}

fn mime_of(path: &Path, table: &[(&str, &'static str)]) -> Option<&'static str> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    table.iter().find(|(e, _)| *e == ext).map(|(_, m)| *m)
}

/// What to tell the user when the browser cannot decode a video: extract frames with ffmpeg and
/// annotate the folder instead.
pub fn conversion_hint(video: &Path) -> String {
    format!(
        "browsers cannot play this video. Extract its frames with\n  ffmpeg -i {} -vf fps=10 frames/%05d.png\n\
         then annotate the folder with\n  reconstruct annotate frames/ --fps 10",
        video.display()
    )
}

impl Source {
    /// A folder of png/jpg/jpeg files (other files and hidden ones are ignored), or a video file
    /// whose extension browsers play; anything else is an error (with the ffmpeg hint for videos).
    pub fn open(path: &Path) -> Result<Source, AnnotateError> {
        let err = |m: String| AnnotateError::new(path, m);
        let meta = std::fs::metadata(path).map_err(|e| err(e.to_string()))?;
        if meta.is_dir() {
            let mut files = Vec::new();
            for entry in std::fs::read_dir(path).map_err(|e| err(e.to_string()))? {
                let entry = entry.map_err(|e| err(e.to_string()))?;
                let file = entry.path();
                let hidden = entry.file_name().to_string_lossy().starts_with('.');
                if !hidden && mime_of(&file, &IMAGE).is_some() && file.is_file() {
                    files.push(file);
                }
            }
            if files.is_empty() {
                return Err(err("the folder holds no .png, .jpg or .jpeg image".into()));
            }
            files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
            return Ok(Source::Images { dir: path.to_path_buf(), files });
        }
        match mime_of(path, &PLAYABLE_VIDEO) {
            Some(mime) => Ok(Source::Video { path: path.to_path_buf(), mime }),
            None => Err(err(format!(
                "not an image folder nor a video type browsers play (.mp4, .m4v, .webm, .ogv): {}",
                conversion_hint(path)
            ))),
        }
    }

    /// The path given on the command line.
    pub fn path(&self) -> &Path {
        match self {
            Source::Video { path, .. } => path,
            Source::Images { dir, .. } => dir,
        }
    }

    pub fn is_video(&self) -> bool {
        matches!(self, Source::Video { .. })
    }

    /// Frames in the source when known without decoding (the number of images).
    pub fn frame_count(&self) -> Option<u64> {
        match self {
            Source::Video { .. } => None,
            Source::Images { files, .. } => Some(files.len() as u64),
        }
    }

    /// The image file of frame `index` and its content type; `None` past the end or for a video.
    pub fn image(&self, index: u64) -> Option<(&Path, &'static str)> {
        let Source::Images { files, .. } = self else { return None };
        let file = files.get(usize::try_from(index).ok()?)?;
        Some((file, mime_of(file, &IMAGE)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_images_in_name_order_and_classifies_videos() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["b.PNG", "a.jpg", "c.jpeg", "notes.txt", ".hidden.png", "d.gif"] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        std::fs::create_dir(dir.path().join("sub.png")).unwrap();
        let source = Source::open(dir.path()).unwrap();
        let Source::Images { files, .. } = &source else { panic!("{source:?}") };
        let names: Vec<_> = files.iter().map(|f| f.file_name().unwrap().to_str().unwrap()).collect();
        assert_eq!(names, ["a.jpg", "b.PNG", "c.jpeg"]);
        assert_eq!(source.frame_count(), Some(3));
        assert_eq!(source.image(1), Some((files[1].as_path(), "image/png")));
        assert_eq!(source.image(0).unwrap().1, "image/jpeg");
        assert_eq!(source.image(3), None);

        let clip = dir.path().join("clip.WebM");
        std::fs::write(&clip, b"x").unwrap();
        assert_eq!(Source::open(&clip).unwrap(), Source::Video { path: clip.clone(), mime: "video/webm" });
        assert_eq!(Source::open(&clip).unwrap().image(0), None);
        for name in ["clip.avi", "clip.mkv", "clip.mov", "clip"] {
            let path = dir.path().join(name);
            std::fs::write(&path, b"x").unwrap();
            let e = Source::open(&path).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains("ffmpeg -i") && e.contains("reconstruct annotate frames/"), "{e}");
        }
    }

    #[test]
    fn empty_folders_and_missing_paths_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let e = Source::open(dir.path()).unwrap_err();
        assert!(e.message.contains("no .png"), "{e}");
        let missing = dir.path().join("nope.mp4");
        assert_eq!(Source::open(&missing).unwrap_err().path, missing);
    }
}
