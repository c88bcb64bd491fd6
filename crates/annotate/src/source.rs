//! What is annotated: a video file that the browser decodes itself, or a folder of still images.

use crate::AnnotateError;
use rustix::fs::{openat, Mode, OFlags};
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Containers that Chromium and Firefox play with a `<video>` element (H.264/VP8/VP9/AV1/Theora).
const PLAYABLE_VIDEO: [(&str, &str); 4] =
    [("mp4", "video/mp4"), ("m4v", "video/mp4"), ("webm", "video/webm"), ("ogv", "video/ogg")];

/// Still images an `<img>` element shows.
const IMAGE: [(&str, &str); 3] = [("png", "image/png"), ("jpg", "image/jpeg"), ("jpeg", "image/jpeg")];

/// The frames to annotate.
#[derive(Clone, Debug)]
pub enum Source {
    /// A video served as it is, with HTTP Range support so that the page can seek.
    Video {
        /// The video file.
        path: PathBuf,
        /// Its MIME type, from the extension.
        mime: &'static str,
    },
    /// The images of a folder in file-name order; frame n is `files[n]`. `folder` is the folder
    /// as opened at the start: images are opened by name inside it, never through a link.
    Images {
        /// The folder, as named.
        dir: PathBuf,
        /// The images' paths, in file-name order.
        files: Vec<PathBuf>,
        /// The folder as opened at the start.
        folder: Arc<File>,
    },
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
         then annotate the folder with\n  reconstruct annotate frames/ --fps 10 -o clicks.pose2d.json",
        video.display()
    )
}

impl Source {
    /// A folder of png/jpg/jpeg files (other files and hidden ones are ignored), or a video file
    /// whose extension browsers play; anything else is an error (with the ffmpeg hint for videos).
    /// An image that is a symbolic link is an error: the server serves only the folder's own files.
    pub fn open(path: &Path) -> Result<Source, AnnotateError> {
        let unread = |e: std::io::Error| AnnotateError::read(&e).in_file(path, None);
        let meta = std::fs::metadata(path).map_err(unread)?;
        if meta.is_dir() {
            let folder = File::open(path).map_err(unread)?;
            let mut files = Vec::new();
            for entry in std::fs::read_dir(path).map_err(unread)? {
                let entry = entry.map_err(unread)?;
                let file = entry.path();
                let hidden = entry.file_name().to_string_lossy().starts_with('.');
                if hidden || mime_of(&file, &IMAGE).is_none() {
                    continue;
                }
                let kind = entry.file_type().map_err(|e| AnnotateError::read(&e).in_file(&file, None))?;
                if kind.is_symlink() {
                    let target = std::fs::read_link(&file).map(|t| format!(" to {}", t.display())).unwrap_or_default();
                    let m = format!(
                        "is a symbolic link{target}; only the folder's own files are served: copy the images in"
                    );
                    return Err(AnnotateError::value(m).in_file(&file, None));
                }
                if kind.is_file() {
                    files.push(file);
                }
            }
            if files.is_empty() {
                return Err(AnnotateError::value("the folder holds no .png, .jpg or .jpeg image").in_file(path, None));
            }
            files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
            return Ok(Source::Images { dir: path.to_path_buf(), files, folder: Arc::new(folder) });
        }
        let json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
        match mime_of(path, &PLAYABLE_VIDEO) {
            Some(mime) => Ok(Source::Video { path: path.to_path_buf(), mime }),
            None if mime_of(path, &IMAGE).is_some() => {
                let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
                Err(AnnotateError::parameter(format!(
                    "is one image; annotate takes a folder of images (frame n is the n-th in name order) or a video: give the folder, {}",
                    folder.display()
                ))
                .in_file(path, None))
            }
            None if json => Err(AnnotateError::parameter(
                "is a JSON file, not a video or an image folder: clicks (pose2d) are reconstructed with `reconstruct FILE -o poses.pose3d.json`, and a detector's output is converted with `reconstruct import`",
            )
            .in_file(path, None)),
            None => Err(AnnotateError::parameter(format!(
                "not an image folder nor a video type browsers play (.mp4, .m4v, .webm, .ogv): {}",
                conversion_hint(path)
            ))
            .in_file(path, None)),
        }
    }

    /// The path given on the command line.
    pub fn path(&self) -> &Path {
        match self {
            Source::Video { path, .. } => path,
            Source::Images { dir, .. } => dir,
        }
    }

    /// Whether the frames come from a video (decoded by the browser).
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

    /// Opens the image of frame `index` by its name in the folder opened at the start, as a
    /// regular file: a name that has since become a symbolic link, a folder or a device is refused
    /// (`PermissionDenied`), so that no link can lead a request out of the folder.
    pub fn open_image(&self, index: u64) -> Option<io::Result<File>> {
        let Source::Images { folder, .. } = self else { return None };
        let name = self.image(index)?.0.file_name()?;
        let refused = |what: &str| io::Error::new(io::ErrorKind::PermissionDenied, format!("{what}: not served"));
        let flags = OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::CLOEXEC | OFlags::NONBLOCK;
        Some(match openat(&**folder, name, flags, Mode::empty()) {
            Ok(fd) => {
                let file = File::from(fd);
                match file.metadata() {
                    Ok(meta) if meta.is_file() => Ok(file),
                    Ok(_) => Err(refused("not a regular file")),
                    Err(e) => Err(e),
                }
            }
            Err(rustix::io::Errno::LOOP) => Err(refused("a symbolic link")),
            Err(e) => Err(e.into()),
        })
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
        let video = Source::open(&clip).unwrap();
        assert!(matches!(&video, Source::Video { path, mime: "video/webm" } if *path == clip), "{video:?}");
        assert_eq!(video.image(0), None);
        assert!(video.open_image(0).is_none());
        for name in ["clip.avi", "clip.mkv", "clip.mov", "clip"] {
            let path = dir.path().join(name);
            std::fs::write(&path, b"x").unwrap();
            let e = Source::open(&path).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains("ffmpeg -i") && e.contains("reconstruct annotate frames/"), "{e}");
        }
    }

    /// A link among the images stops the start; one made after the start is not followed.
    #[test]
    fn symbolic_links_are_refused_at_the_start_and_when_serving() {
        let dir = tempfile::tempdir().unwrap();
        let frames = dir.path().join("frames");
        std::fs::create_dir(&frames).unwrap();
        std::fs::write(dir.path().join("secret.txt"), b"secret").unwrap();
        std::fs::write(frames.join("00000.png"), b"png 0").unwrap();
        std::fs::write(frames.join("00001.png"), b"png 1").unwrap();
        std::os::unix::fs::symlink(dir.path().join("secret.txt"), frames.join("00002.png")).unwrap();
        let e = Source::open(&frames).unwrap_err();
        assert!(e.path.as_ref().unwrap().ends_with("00002.png") && e.message.contains("symbolic link to"), "{e}");

        std::fs::remove_file(frames.join("00002.png")).unwrap();
        let source = Source::open(&frames).unwrap();
        let read = |i| std::io::read_to_string(source.open_image(i).unwrap()?);
        assert_eq!(read(1).unwrap(), "png 1");
        std::fs::remove_file(frames.join("00001.png")).unwrap();
        std::os::unix::fs::symlink(dir.path().join("secret.txt"), frames.join("00001.png")).unwrap();
        let e = read(1).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::PermissionDenied, "{e}");
        std::fs::remove_file(frames.join("00000.png")).unwrap();
        std::fs::create_dir(frames.join("00000.png")).unwrap();
        assert_eq!(read(0).unwrap_err().kind(), std::io::ErrorKind::PermissionDenied);
        assert!(source.open_image(2).is_none());
    }

    #[test]
    fn empty_folders_and_missing_paths_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let e = Source::open(dir.path()).unwrap_err();
        assert!(e.message.contains("no .png"), "{e}");
        let missing = dir.path().join("nope.mp4");
        let e = Source::open(&missing).unwrap_err();
        assert_eq!((e.kind(), e.path), (pointlight_skeleton::InputErrorKind::Io, Some(missing)));
    }
}
