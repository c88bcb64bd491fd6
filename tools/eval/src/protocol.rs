//! The leave-one-subject-out protocol that every command shares: which subjects train, which
//! validate, which test, and how a prior and the clips are made from them.

use crate::data::{clips, Clip, DataError, Subjects, CLIP_FRAMES};
use crate::exchange::ExchangeError;
use crate::harness::{make_views, CameraKind, View};
use pointlight_lift::LiftError;
use pointlight_mocap::{FrameRates, PathGlobs};
use pointlight_prior::{train, Prior, TrainError, TrainParams, Weighting};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The project's held-out subject.
pub const TEST_SUBJECT: &str = "002";
/// Validation (for choosing α, the scale and the smoothing): each held out in turn from the
/// other training subjects (every subject but the test subject's).
pub const VALIDATION_SUBJECTS: [&str; 3] = ["001", "005", "006"];
/// Click noise levels, pixels.
pub const NOISE_PX: [f64; 3] = [0.0, 2.0, 5.0];
/// Noise level of the tuning and of the headline comparison.
pub const TUNING_NOISE_PX: f64 = 2.0;
/// Seed of every random stream unless `--seed` says otherwise.
pub const DEFAULT_SEED: u64 = 2026;
/// `--quick`: at most this many clips per evaluated subject.
const QUICK_CLIPS: usize = 6;

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The mocap folder.
    #[error(transparent)]
    Data(#[from] DataError),
    /// Training a prior.
    #[error("training the prior: {0}")]
    Train(#[from] TrainError),
    /// Lifting.
    #[error(transparent)]
    Lift(#[from] LiftError),
    /// A predictions file.
    #[error(transparent)]
    Exchange(#[from] ExchangeError),
    /// Writing an output.
    #[error("{}: {source}", path.display())]
    Io {
        /// The output.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
}

impl EvalError {
    /// Bad input (data folder, predictions file) rather than an internal fault.
    pub fn is_input(&self) -> bool {
        matches!(self, EvalError::Data(_) | EvalError::Exchange(_))
    }
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io { path: path.to_owned(), source }
}

/// What every command shares: the mocap, the seed, quick or full size.
pub struct Protocol {
    /// Every subject's trials.
    pub subjects: Subjects,
    /// Seed of the random streams.
    pub seed: u64,
    /// Fewer clips per subject, for a quick run.
    pub quick: bool,
    /// Components of the upper and lower GMMs instead of the released default (to compare K on
    /// reconstruction, not only on likelihood).
    pub components: Option<usize>,
    /// Weighting of takes and subjects instead of the released default (to compare weightings).
    pub weighting: Option<Weighting>,
    /// The files whose poses make the bone-length statistics (`train-prior fit --lengths-from`).
    pub lengths_from: PathGlobs,
}

impl Protocol {
    /// Reads the mocap folder.
    pub fn load(mocap: &Path, frame_rates: &FrameRates, seed: u64, quick: bool) -> Result<Protocol, EvalError> {
        let subjects = Subjects::load(mocap, frame_rates, &mut |path, reason| {
            eprintln!("eval: skipped {}: {reason}", path.display())
        })?;
        Ok(Protocol { subjects, seed, quick, components: None, weighting: None, lengths_from: PathGlobs::default() })
    }

    /// Training parameters: the released model's, or a small fast model for `--quick`; the
    /// components as overridden.
    pub fn train_params(&self) -> TrainParams {
        let base = TrainParams { seed: self.seed, ..TrainParams::default() };
        let params =
            if self.quick { TrainParams { components: 10, max_iter: 40, sample_hz: 15.0, ..base } } else { base };
        TrainParams {
            components: self.components.unwrap_or(params.components),
            weighting: self.weighting.unwrap_or(params.weighting),
            ..params
        }
    }

    /// Every subject but the test subject: the training data of the test.
    pub fn train_subjects(&self) -> Vec<&str> {
        self.subjects.trials.keys().map(String::as_str).filter(|s| *s != TEST_SUBJECT).collect()
    }

    /// The prior trained on `subjects` only, through `pointlight_prior::train`.
    pub fn train_prior(&self, subjects: &[&str]) -> Result<Prior, EvalError> {
        let ids: Vec<String> = subjects.iter().map(|s| s.to_string()).collect();
        let takes = self.subjects.takes_of(&ids, &self.lengths_from)?;
        let start = Instant::now();
        let trained = train(&takes, &self.train_params(), &mut |_| {})?;
        eprintln!(
            "eval: prior trained on {} ({} poses) in {:.1} s",
            ids.join(", "),
            trained.report.poses,
            start.elapsed().as_secs_f64()
        );
        Ok(trained.prior)
    }

    /// The prior trained on every training subject but `held_out` (a validation fold).
    pub fn prior_without(&self, held_out: &str) -> Result<Prior, EvalError> {
        let train_on: Vec<&str> = self.train_subjects().into_iter().filter(|s| *s != held_out).collect();
        self.train_prior(&train_on)
    }

    /// The full-length clips of one subject (evenly thinned to a few with `--quick`).
    pub fn clips_of(&self, subject: &str) -> Result<Vec<Clip>, EvalError> {
        Ok(self.thin(clips(self.subjects.trials_of(subject)?, CLIP_FRAMES)))
    }

    /// A subject's clips, and each trial's tail of at least `min_frames` (evenly thinned with `--quick`).
    pub fn clips_of_at_least(&self, subject: &str, min_frames: usize) -> Result<Vec<Clip>, EvalError> {
        Ok(self.thin(clips(self.subjects.trials_of(subject)?, min_frames)))
    }

    /// Every frame of a subject as clips, short tails included (training pairs for the baseline).
    pub fn all_frames_of(&self, subject: &str) -> Result<Vec<Clip>, EvalError> {
        Ok(self.thin(clips(self.subjects.trials_of(subject)?, 1)))
    }

    fn thin(&self, all: Vec<Clip>) -> Vec<Clip> {
        if !self.quick || all.len() <= QUICK_CLIPS {
            return all;
        }
        let step = all.len().div_ceil(QUICK_CLIPS);
        all.into_iter().step_by(step).collect()
    }
}

/// The test views of one condition (the same for `run`, `export` and the baseline's scores).
pub(crate) fn test_views(protocol: &Protocol, clips: &[Clip], camera: CameraKind, noise: f64) -> Vec<View> {
    make_views(clips, camera, noise, protocol.seed)
}
