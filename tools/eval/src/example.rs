//! The shipped example (`eval make-example`) and the scoring of a reconstruction against its
//! truth (`eval compare`).

use crate::camera::{add_noise, SyntheticCamera, IMAGE_SIZE};
use crate::data::{DataError, Subjects, CLIP_FPS};
use crate::harness::Score;
use crate::protocol::{io, EvalError, TEST_SUBJECT};
use pointlight_fileio::write_atomic;
use pointlight_skeleton::{pose2d, pose3d, Sequence};
use rand::SeedableRng;
use std::path::{Path, PathBuf};

/// Trial of the example: subject 002's first walk.
pub const EXAMPLE_TRIAL: &str = "002_01";
/// Click noise of the example, pixels.
pub const EXAMPLE_NOISE_PX: f64 = 2.0;

/// Writes `walk.pose2d.json` (the trial at 30 fps through a random orthographic camera, 2 px
/// click noise) and `walk.truth.pose3d.json` (the truth in that camera's frame, root-relative).
pub fn make_example(subjects: &Subjects, seed: u64, out: &Path) -> Result<[PathBuf; 2], EvalError> {
    let (frames, camera, mut rng) = example_clip(subjects, seed)?;
    let clicks = frames
        .iter()
        .map(|p| {
            let mut c = camera.project(p);
            add_noise(&mut c, EXAMPLE_NOISE_PX, &mut rng);
            c
        })
        .collect::<Vec<_>>();
    let annotations = pose2d::Document {
        image_size: Some(IMAGE_SIZE),
        fps: Some(CLIP_FPS),
        frames: clicks.iter().enumerate().map(|(i, p)| pose2d::Frame::clicked(i as u64, p)).collect(),
    };
    let truth = Sequence { fps: CLIP_FPS, frames: frames.iter().map(|p| camera.truth(p)).collect() };
    std::fs::create_dir_all(out).map_err(io(out))?;
    let (a, b) = (out.join("walk.pose2d.json"), out.join("walk.truth.pose3d.json"));
    write_atomic(&a, |w| annotations.write_json(w)).map_err(io(&a))?;
    write_atomic(&b, |w| pose3d::Document::from_sequence(&truth).write_json(w)).map_err(io(&b))?;
    Ok([a, b])
}

/// Writes `walk.webm`: the example's motion through its camera, rendered as `eval video` renders
/// (`scripts/render_figure.py` at half size, 960 × 540) and encoded as VP8 by
/// `scripts/frames-to-webm.py`, so that `reconstruct detect` and `annotate` have a video to start from.
pub fn make_video(
    subjects: &Subjects,
    seed: u64,
    out: &Path,
    tools: &crate::video::Tools,
) -> Result<PathBuf, EvalError> {
    let (frames, camera, _) = example_clip(subjects, seed)?;
    let view = crate::harness::View {
        label: EXAMPLE_TRIAL.into(),
        camera: crate::harness::CameraKind::Orthographic,
        noise_px: 0.0,
        truth: frames.iter().map(|p| camera.truth(p)).collect(),
        truth_in_scene: frames
            .iter()
            .map(|p| pointlight_skeleton::Pose::new(p.points.map(|q| camera.to_camera(q))))
            .collect(),
        up: pointlight_maths::mat3::apply(&camera.rotation, [0.0, 1.0, 0.0]),
        clicks: frames.iter().map(|p| camera.project(p)).collect(),
        true_scales: frames.iter().map(|p| camera.scale_at(p)).collect(),
    };
    let work = tempfile::tempdir().map_err(|source| EvalError::Io { path: std::env::temp_dir(), source })?;
    crate::video::render(&view, work.path(), tools)?;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let video = out.join("walk.webm");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/frames-to-webm.py");
    let status = std::process::Command::new(&tools.python)
        .arg(&script)
        .arg(work.path().join("frames"))
        .arg(CLIP_FPS.to_string())
        .arg(&video)
        .status()
        .map_err(io(&tools.python))?;
    if !status.success() {
        return Err(EvalError::Io {
            path: video,
            source: std::io::Error::other(format!("{} failed", script.display())),
        });
    }
    Ok(video)
}

/// The example's frames at 30 fps, its camera, and the random stream after the camera's draw.
fn example_clip(
    subjects: &Subjects,
    seed: u64,
) -> Result<(Vec<pointlight_skeleton::Pose>, SyntheticCamera, rand_chacha::ChaCha8Rng), EvalError> {
    let trial = subjects
        .trials_of(TEST_SUBJECT)?
        .iter()
        .find(|t| t.path.file_stem().is_some_and(|s| s == EXAMPLE_TRIAL))
        .ok_or_else(|| DataError::UnknownSubject(EXAMPLE_TRIAL.into(), "trial missing from subject 002".into()))?;
    let step = (trial.sequence.fps / CLIP_FPS).round().max(1.0) as usize;
    let frames: Vec<_> = trial.sequence.frames.iter().step_by(step).copied().collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let camera = SyntheticCamera::random_orthographic(&mut rng, &frames);
    Ok((frames, camera, rng))
}

/// Scores a reconstruction against a truth file (both pose3d, same frames), e.g. the shipped example.
pub fn compare(truth: &Path, reconstruction: &Path) -> Result<Score, EvalError> {
    let read = |p: &Path| pose3d::Document::read(p).map_err(|e| DataError::Input(e.to_string()));
    let (t, r) = (read(truth)?, read(reconstruction)?);
    let frames = |d: &pose3d::Document| d.frames.iter().map(|f| f.frame).collect::<Vec<_>>();
    let (in_truth, in_reconstruction) = (frames(&t), frames(&r));
    if in_truth != in_reconstruction {
        // The first place they part: a frame number each holds there, or the end of one.
        let at = in_truth.iter().zip(&in_reconstruction).take_while(|(a, b)| a == b).count();
        let shown = |frames: &[u64]| frames.get(at).map_or("its end".to_string(), |f| format!("frame {f}"));
        return Err(DataError::Input(format!(
            "{} and {} do not hold the same frame numbers (after {at} alike: {} against {})",
            truth.display(),
            reconstruction.display(),
            shown(&in_truth),
            shown(&in_reconstruction)
        ))
        .into());
    }
    let poses = |d: &pose3d::Document| d.frames.iter().map(|f| f.pose).collect::<Vec<_>>();
    Ok(Score::of_clip(&poses(&r), &poses(&t)))
}
