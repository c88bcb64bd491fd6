//! The shared mocap, split by subject and cut into fixed-length clips at the evaluation rate.

use pointlight_mocap::{extract_tree, ExtractOptions, FrameRates, PathGlobs};
use pointlight_prior::data::subject_of;
use pointlight_prior::Take;
use pointlight_skeleton::{Pose, Sequence};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Frame rate of every evaluation clip (video-like; the mocap is 60 fps).
pub const CLIP_FPS: f64 = 30.0;
/// Frames per clip: 4 s at 30 fps.
pub const CLIP_FRAMES: usize = 120;

/// Every trial of the mocap folder, grouped by subject ([`subject_of`]: the CMU subject number,
/// else the file's folder, e.g. `salsa`).
#[derive(Clone, Debug)]
pub struct Subjects {
    /// Each subject's trials, by subject id.
    pub trials: BTreeMap<String, Vec<Trial>>,
}

/// One mocap file: where it came from and its poses at the file's own rate.
#[derive(Clone, Debug)]
pub struct Trial {
    /// The file.
    pub path: PathBuf,
    /// `path` relative to the mocap folder, `/`-separated (what `--lengths-from` globs match).
    pub relative: String,
    /// Its poses at the file's own frame rate.
    pub sequence: Sequence,
}

/// A window of [`CLIP_FRAMES`] consecutive poses at [`CLIP_FPS`], world coordinates.
#[derive(Clone, Debug)]
pub struct Clip {
    /// `file stem @ first source frame`, for tables and debugging.
    pub label: String,
    /// The poses, world coordinates.
    pub frames: Vec<Pose>,
}

/// Why the mocap folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// No such folder.
    #[error("{}: no mocap folder here", .0.display())]
    Missing(PathBuf),
    /// A file without a subject id.
    #[error("{}: no subject id in the file name (`SSS_...`) or folder", .0.display())]
    Unnamed(PathBuf),
    /// A file that does not read.
    #[error("{0}")]
    Input(String),
    /// A subject asked for is not there (the subject, the ones found).
    #[error("subject {0} is not in the mocap folder (found: {1})")]
    UnknownSubject(String, String),
}

impl Subjects {
    /// Reads every motion file under `mocap` with the standard extractor and `frame_rates` (as
    /// training does); files it skips stay out (reported through `on_skip`).
    pub fn load(
        mocap: &Path,
        frame_rates: &FrameRates,
        on_skip: &mut dyn FnMut(&Path, &str),
    ) -> Result<Subjects, DataError> {
        if !mocap.is_dir() {
            return Err(DataError::Missing(mocap.to_owned()));
        }
        let report = extract_tree(mocap, &ExtractOptions::default(), frame_rates, &|_| {});
        for error in &report.skipped {
            on_skip(error.path.as_deref().unwrap_or(mocap), &error.to_string());
        }
        let mut trials: BTreeMap<String, Vec<Trial>> = BTreeMap::new();
        for file in report.extracted {
            let subject = subject_of(file.named()).ok_or_else(|| DataError::Unnamed(file.named().to_owned()))?;
            let (path, relative, sequence) = (file.path, file.relative, file.sequence);
            trials.entry(subject).or_default().push(Trial { path, relative, sequence });
        }
        Ok(Subjects { trials })
    }

    /// The trials of `subject`, or an error listing the subjects present.
    pub fn trials_of(&self, subject: &str) -> Result<&[Trial], DataError> {
        self.trials.get(subject).map(Vec::as_slice).ok_or_else(|| {
            DataError::UnknownSubject(subject.to_owned(), self.trials.keys().cloned().collect::<Vec<_>>().join(", "))
        })
    }

    /// The takes of several subjects, in subject then file order (a training set); those in
    /// `lengths_from` count towards the bone-length statistics.
    pub fn takes_of<'a>(
        &'a self,
        subjects: &'a [String],
        lengths_from: &PathGlobs,
    ) -> Result<Vec<Take<'a>>, DataError> {
        let mut out = Vec::new();
        for s in subjects {
            out.extend(self.trials_of(s)?.iter().map(|t| Take {
                subject: s,
                sequence: &t.sequence,
                lengths: lengths_from.contains(&t.relative),
            }));
        }
        Ok(out)
    }
}

/// Non-overlapping clips of [`CLIP_FRAMES`] frames after subsampling to [`CLIP_FPS`] (every
/// `round(fps / 30)`-th frame). A trial's shorter tail is kept as a clip when it has at least
/// `min_frames` frames (the test uses full clips only; training pairs use every frame).
pub fn clips(trials: &[Trial], min_frames: usize) -> Vec<Clip> {
    let mut out = Vec::new();
    for trial in trials {
        let step = (trial.sequence.fps / CLIP_FPS).round().max(1.0) as usize;
        let frames: Vec<Pose> = trial.sequence.frames.iter().step_by(step).copied().collect();
        let stem = trial.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        for (i, window) in frames.chunks(CLIP_FRAMES).enumerate() {
            if window.len() >= min_frames.max(1) {
                out.push(Clip { label: format!("{stem}@{}", i * CLIP_FRAMES * step), frames: window.to_vec() });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_subsample_and_drop_the_short_tail() {
        let pose = |i: usize| Pose::new([[i as f64, 0.0, 0.0]; 12]);
        let sequence = Sequence { fps: 60.0, frames: (0..2 * CLIP_FRAMES * 2 + 50).map(pose).collect() };
        let trials = [Trial { path: PathBuf::from("001_01.bvh"), relative: "001_01.bvh".into(), sequence }];
        let out = clips(&trials, CLIP_FRAMES);
        assert_eq!(out.len(), 2);
        let with_tail = clips(&trials, 2);
        assert_eq!(with_tail.len(), 3);
        assert_eq!(with_tail[2].frames.len(), 25);
        assert_eq!(out[1].label, format!("001_01@{}", 2 * CLIP_FRAMES));
        assert_eq!(out[1].frames[0].points[0][0], (2 * CLIP_FRAMES) as f64);
        assert_eq!(out[1].frames[1].points[0][0], (2 * CLIP_FRAMES + 2) as f64);
    }

    #[test]
    fn a_zip_members_subject_comes_from_its_name_as_in_training() {
        use std::io::Write;
        let bvh =
            std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/bvh/mb_cm_yup.bvh")).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut zip = zip::ZipWriter::new(std::fs::File::create(dir.path().join("dump.zip")).unwrap());
        for name in ["08/08_01.bvh", "salsa/salsa-01.bvh"] {
            zip.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
            zip.write_all(&bvh).unwrap();
        }
        zip.finish().unwrap();
        let subjects =
            Subjects::load(dir.path(), &FrameRates::default(), &mut |p, why| panic!("{p:?}: {why}")).unwrap();
        assert_eq!(subjects.trials.keys().collect::<Vec<_>>(), ["08", "salsa"]);
    }
}
