//! The learned baseline's files: `eval export` writes its training and test pairs, and its
//! predictions are read back and scored (`eval score-predictions`, and `eval run --mlp-dir`).

use crate::data::Clip;
use crate::exchange::{read_predictions, write_pairs};
use crate::harness::{make_views, score_predictions, CameraKind, View};
use crate::protocol::{io, test_views, EvalError, Protocol, NOISE_PX, TEST_SUBJECT};
use crate::table::Row;
use pointlight_fileio::write_atomic;
use std::path::{Path, PathBuf};

/// The learned baselines: the prefix of their predictions files and the name of their rows.
pub const MLP_BASELINES: [(&str, &str); 2] = [
    ("pred-", "learned MLP, single frame (Martinez 2×1024)"),
    ("pred-temporal-", "learned MLP, 9 frames (Martinez 2×1024)"),
];
/// The baselines' training summary, quoted in the report (epochs, validation curve, time).
pub const MLP_TRAINING: &str = "mlp-training.md";

/// Rows of the learned baseline for every condition whose predictions file is in `dir`, and the
/// files that are missing.
pub fn score_baseline(protocol: &Protocol, clips: &[Clip], dir: &Path) -> Result<(Vec<Row>, Vec<String>), EvalError> {
    let (mut rows, mut missing) = (Vec::new(), Vec::new());
    for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
        for noise in NOISE_PX {
            let views = test_views(protocol, clips, camera, noise);
            let frames: usize = views.iter().map(|v| v.truth.len()).sum();
            for (prefix, name) in MLP_BASELINES {
                let path = dir.join(format!("{prefix}{}", pairs_name(camera, noise)));
                if !path.exists() {
                    missing.push(path.display().to_string());
                    continue;
                }
                let score = score_predictions(&views, &read_predictions(&path, frames)?);
                rows.push(Row {
                    camera,
                    noise_px: noise,
                    method: name.into(),
                    lengths: "—".into(),
                    scale: "—".into(),
                    score,
                });
            }
        }
    }
    Ok((rows, missing))
}

/// Random cameras of each kind per training clip: more views of the same poses for the baseline.
pub const TRAIN_CAMERAS: u64 = 2;

/// Writes the baseline's training pairs (every frame of the training subjects through
/// [`TRAIN_CAMERAS`] random cameras of each kind, without click noise: the baseline adds its own
/// noise each epoch) and the test pairs of every condition.
pub fn export(protocol: &Protocol, out: &Path) -> Result<Vec<PathBuf>, EvalError> {
    std::fs::create_dir_all(out).map_err(io(out))?;
    let mut train_views = Vec::new();
    for subject in protocol.train_subjects() {
        let clips = protocol.all_frames_of(subject)?;
        for k in 0..TRAIN_CAMERAS {
            // Other seeds than the test views', so that training cameras are not test cameras.
            let seed = protocol.seed.wrapping_add(1 + k);
            train_views.extend(make_views(&clips, CameraKind::Orthographic, 0.0, seed));
            train_views.extend(make_views(&clips, CameraKind::Pinhole, 0.0, seed));
        }
    }
    let mut written = vec![write_pairs_file(&out.join("train.csv"), &train_views)?];
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
        for noise in NOISE_PX {
            let views = test_views(protocol, &clips, camera, noise);
            written.push(write_pairs_file(&out.join(pairs_name(camera, noise)), &views)?);
        }
    }
    Ok(written)
}

fn write_pairs_file(path: &Path, views: &[View]) -> Result<PathBuf, EvalError> {
    write_atomic(path, |w| write_pairs(views, w)).map_err(io(path))?;
    Ok(path.to_owned())
}

fn pairs_name(camera: CameraKind, noise: f64) -> String {
    format!("test-{}-{noise}px.csv", camera.name())
}
