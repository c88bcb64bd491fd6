//! The leave-one-subject-out protocol behind `eval run`, `eval tune`, `eval export` and
//! `eval make-example`: which subjects train, which validate, which test, and what is reported.

use crate::camera::{Camera, IMAGE_SIZE};
use crate::data::{clips, Clip, DataError, Subjects, CLIP_FPS, CLIP_FRAMES};
use crate::exchange::{read_predictions, write_pairs, ExchangeError};
use crate::harness::{
    evaluate, make_views, score_predictions, CameraKind, LengthSource, Method, ScaleSource, Score, Settings, View,
};
use crate::report::{markdown, Row};
use pointlight_lift::sequence::TravelNorm;
use pointlight_lift::{LiftError, ScaleMode, ScaleOptions, ScaleSegments, Search, TrackOptions, DEFAULT_SCALE_WINDOW};
use pointlight_mocap::{FrameRates, PathGlobs};
use pointlight_prior::{train, Prior, TrainError, TrainParams, Weighting};
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{pose3d, write_atomic, Sequence};
use rand::SeedableRng;
use std::fmt::Write as _;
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

/// Values searched on the validation subjects, one setting at a time (see [`tune`]). α weighs
/// nats against metres of travel, or against m² with the squared norm (hence its smaller grid).
pub const ALPHA_GRID: [f64; 6] = [0.005, 0.01, 0.02, 0.05, 0.1, 0.2];
/// α searched with the squared travel norm.
pub const SQUARED_ALPHA_GRID: [f64; 6] = [0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01];
/// Travel norms searched.
pub const TRAVEL_GRID: [TravelNorm; 2] = [TravelNorm::Distance, TravelNorm::SquaredDistance];
/// Scale quantiles searched.
pub const QUANTILE_GRID: [f64; 9] = [0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 1.0];
/// Windows of the smooth scale mode, frames.
pub const WINDOW_GRID: [usize; 3] = [15, 31, 61];
/// Scale modes searched.
pub const MODE_GRID: [ScaleMode; 3] = [ScaleMode::Sequence, ScaleMode::Smooth, ScaleMode::Frame];
/// Scale segment sets searched.
pub const SEGMENTS_GRID: [ScaleSegments; 3] = [ScaleSegments::All, ScaleSegments::Rigid, ScaleSegments::Limbs];
/// σ of the track smoothing, frames at 30 fps.
pub const SMOOTHING_GRID: [f64; 6] = [0.0, 1.0, 2.0, 3.0, 4.0, 6.0];
/// Weights of the acceleration in the path's refinement (lift's `steadiness`).
pub const STEADINESS_GRID: [f64; 6] = [0.0, 0.5, 1.0, 2.0, 4.0, 8.0];

/// Where the search starts: the settings the previous evaluation chose (α = 0.02, per-frame scale
/// from all segments, raw clicks).
pub const START: Settings = Settings {
    alpha: 0.02,
    scale: ScaleOptions {
        mode: ScaleMode::Frame,
        quantile: 1.0,
        window: DEFAULT_SCALE_WINDOW,
        segments: ScaleSegments::All,
    },
    smoothing: 0.0,
    travel: TravelNorm::Distance,
    steadiness: 0.0,
    tracks: TrackOptions::DEFAULT,
};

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

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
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

    /// The full-length clips of one subject (evenly thinned to a few with `--quick`).
    pub fn clips_of(&self, subject: &str) -> Result<Vec<Clip>, EvalError> {
        Ok(self.thin(clips(self.subjects.trials_of(subject)?, CLIP_FRAMES)))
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

/// The settings chosen on the validation subjects, with the table of what was tried.
pub struct Tuning {
    /// The settings chosen.
    pub settings: Settings,
    /// The Markdown table of every setting tried.
    pub table: String,
    /// For each travel norm not chosen, its best settings (α chosen for it): an ablation row.
    pub other_travel: Vec<Settings>,
}

/// Chooses the settings on the training subjects, each held out in turn ([`VALIDATION_SUBJECTS`]:
/// a prior trained on the other training subjects, scored on the held-out one), pooled; the test
/// subject is never looked at. Sequence mode, true lengths, 2 px noise, both cameras pooled; the
/// criterion is root-aligned MPJPE. One setting at a time from [`START`], in the order of expected
/// gain: track smoothing, then the scale (segments × mode × quantile), then α, then the smoothing
/// again with the others fixed (a full grid would be 300+ runs). One subject alone is a noisy
/// judge: the subjects' motions differ (playground, dance, basketball), and so do their best α.
pub fn tune(protocol: &Protocol) -> Result<Tuning, EvalError> {
    let mut folds = Vec::new();
    for subject in VALIDATION_SUBJECTS {
        let clips = protocol.clips_of(subject)?;
        let train_ids: Vec<&str> = protocol.train_subjects().into_iter().filter(|s| *s != subject).collect();
        let prior = protocol.train_prior(&train_ids)?;
        let views = [CameraKind::Orthographic, CameraKind::Pinhole]
            .map(|camera| make_views(&clips, camera, TUNING_NOISE_PX, protocol.seed));
        folds.push((prior, views));
    }
    let mut table = String::from(
        "| step | smoothing σ (frames) | scale segments | scale mode | quantile | window | travel | α | steadiness | MPJPE root (mm) | sign accuracy | orthographic MPJPE | pinhole MPJPE |\n\
         |---|---:|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut chosen = START;
    // Returns the best settings of the step and their MPJPE.
    let mut step = |name: &str, candidates: Vec<Settings>| -> Result<(Settings, f64), EvalError> {
        let mut best: Option<(f64, Settings)> = None;
        for settings in candidates {
            let (mut ortho, mut pinhole) = (Score::default(), Score::default());
            for (prior, views) in &folds {
                let mean = prior.bone_lengths().mean;
                let [o, p] = [&views[0], &views[1]].map(|v| {
                    evaluate(
                        v,
                        Method::Lift(Search::Sequence),
                        LengthSource::True,
                        ScaleSource::Estimated,
                        &mean,
                        prior,
                        &settings,
                    )
                });
                ortho.merge(&o?);
                pinhole.merge(&p?);
            }
            let mut s = ortho;
            s.merge(&pinhole);
            let _ = writeln!(
                table,
                "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1}% | {:.1} | {:.1} |",
                settings.smoothing,
                segments_name(settings.scale.segments),
                mode_name(settings.scale.mode),
                settings.scale.quantile,
                settings.scale.window,
                travel_name(settings.travel),
                settings.alpha,
                settings.steadiness,
                s.mean_mpjpe_root(),
                100.0 * s.signs.accuracy(),
                ortho.mean_mpjpe_root(),
                pinhole.mean_mpjpe_root()
            );
            if best.as_ref().is_none_or(|(m, _)| s.mean_mpjpe_root() < *m) {
                best = Some((s.mean_mpjpe_root(), settings));
            }
        }
        let (mpjpe, settings) = best.expect("every step has candidates");
        Ok((settings, mpjpe))
    };
    let smoothing =
        |c: &Settings| SMOOTHING_GRID.iter().map(|&smoothing| Settings { smoothing, ..*c }).collect::<Vec<_>>();
    chosen = step("1 smoothing", smoothing(&chosen))?.0;
    let mut scales = Vec::new();
    for segments in SEGMENTS_GRID {
        for mode in MODE_GRID {
            // The per-frame mode takes each frame's maximum: it has no quantile; only the smooth
            // mode has a window.
            let quantiles: &[f64] = if mode == ScaleMode::Frame { &[1.0] } else { &QUANTILE_GRID };
            let windows: &[usize] = if mode == ScaleMode::Smooth { &WINDOW_GRID } else { &[DEFAULT_SCALE_WINDOW] };
            for &quantile in quantiles {
                for &window in windows {
                    scales.push(Settings { scale: ScaleOptions { mode, quantile, window, segments }, ..chosen });
                }
            }
        }
    }
    chosen = step("2 scale", scales)?.0;
    // Each travel norm with its own α; the better pair goes on, the other is kept for the ablation.
    let mut per_travel = Vec::new();
    for travel in TRAVEL_GRID {
        let grid: &[f64] = if travel == TravelNorm::Distance { &ALPHA_GRID } else { &SQUARED_ALPHA_GRID };
        per_travel.push(step("3 travel, α", grid.iter().map(|&alpha| Settings { alpha, travel, ..chosen }).collect())?);
    }
    chosen = per_travel.iter().min_by(|a, b| a.1.total_cmp(&b.1)).expect("two norms").0;
    chosen = step("4 smoothing", smoothing(&chosen))?.0;
    let steadiness = STEADINESS_GRID.iter().map(|&steadiness| Settings { steadiness, ..chosen }).collect();
    chosen = step("5 steadiness", steadiness)?.0;
    let other_travel = per_travel
        .iter()
        .filter(|(s, _)| s.travel != chosen.travel)
        .map(|(s, _)| Settings { travel: s.travel, alpha: s.alpha, ..chosen })
        .collect();
    Ok(Tuning { settings: chosen, table, other_travel })
}

/// Name of a travel norm in tables.
pub fn travel_name(travel: TravelNorm) -> &'static str {
    match travel {
        TravelNorm::Distance => "distance",
        TravelNorm::SquaredDistance => "squared",
    }
}

/// Name of a scale segment set in tables.
pub fn segments_name(segments: ScaleSegments) -> &'static str {
    match segments {
        ScaleSegments::All => "all",
        ScaleSegments::Rigid => "limbs + hips",
        ScaleSegments::Limbs => "limbs",
    }
}

/// Name of a scale mode in tables.
pub fn mode_name(mode: ScaleMode) -> &'static str {
    match mode {
        ScaleMode::Sequence => "sequence",
        ScaleMode::Frame => "frame",
        ScaleMode::Smooth => "smooth",
    }
}

/// The (method, lengths, scale) rows of every condition, in table order.
const ROWS: [(Method, LengthSource, ScaleSource); 12] = [
    (Method::Oracle { smoothed: false }, LengthSource::True, ScaleSource::Estimated),
    (Method::Oracle { smoothed: true }, LengthSource::True, ScaleSource::Estimated),
    (Method::Lift(Search::Sequence), LengthSource::True, ScaleSource::Estimated),
    (Method::Lift(Search::Single), LengthSource::True, ScaleSource::Estimated),
    (Method::Oracle { smoothed: true }, LengthSource::Height, ScaleSource::Estimated),
    (Method::Lift(Search::Sequence), LengthSource::Height, ScaleSource::Estimated),
    (Method::Lift(Search::Single), LengthSource::Height, ScaleSource::Estimated),
    (Method::Lift(Search::Sequence), LengthSource::Mean, ScaleSource::Estimated),
    (Method::Oracle { smoothed: false }, LengthSource::True, ScaleSource::True),
    (Method::Oracle { smoothed: true }, LengthSource::True, ScaleSource::True),
    (Method::Lift(Search::Sequence), LengthSource::True, ScaleSource::True),
    (Method::ZeroDepth, LengthSource::True, ScaleSource::Estimated),
];

/// The learned baselines: the prefix of their predictions files and the name of their rows.
pub const MLP_BASELINES: [(&str, &str); 2] = [
    ("pred-", "learned MLP, single frame (Martinez 2×1024)"),
    ("pred-temporal-", "learned MLP, 9 frames (Martinez 2×1024)"),
];
/// The baselines' training summary, quoted in the report (epochs, validation curve, time).
pub const MLP_TRAINING: &str = "mlp-training.md";

/// The test views of one condition (the same for `run` and `export`).
fn test_views(protocol: &Protocol, clips: &[Clip], camera: CameraKind, noise: f64) -> Vec<View> {
    make_views(clips, camera, noise, protocol.seed)
}

fn pairs_name(camera: CameraKind, noise: f64) -> String {
    format!("test-{}-{noise}px.csv", camera.name())
}

/// How the numbers below are made (the head of `docs/eval.md`).
const INTRO: &str = "# Held-out evaluation\n\n\
Generated by `make eval` (`bash scripts/eval.sh`; `--quick` for a smoke test). Do not edit by hand \
above the notes marker at the end: `eval run` rewrites everything before it and keeps what follows.\n\n\
- Prior trained with `pointlight_prior::train` on subjects 001, 003, 005, 006; tested on subject 002, \
  cut into 4 s clips at 30 fps.\n\
- Each clip is seen through a random orthographic camera (any yaw, pitch −10°…30°, roll ±5°, \
  200–500 px/m) and a fixed pinhole camera 3–6 m away (f = 1000 px, 1920 × 1080), with 0, 2 or 5 px \
  of Gaussian click noise. `reconstruct` is told the camera model (and the focal length).\n\
- MPJPE root: mean joint error after moving both mid-hips to the origin. PA-MPJPE: after the best \
  similarity transform (rotation, uniform scale, translation; no reflection). Sign accuracy: share of \
  segments with true |Δz| > 0.3 L whose predicted Δz has the right sign. Accel error: mean norm of the \
  difference of second differences (root-relative), mm/frame² at 30 fps.\n\
- Bone lengths: `true` = the subject's own; `mean × height` = the model's mean lengths scaled to the \
  subject's height (what `--mean-lengths --height` gives); `mean` = the model's mean lengths unscaled \
  (`--mean-lengths`; without lengths `reconstruct` estimates them on the clip, see eval-lengths.md).\n\
- Oracle: the best of lift's 2048 candidates for the truth (same scale estimate), a lower bound for \
  any sign choice. `oracle (best of 2048)` lifts the same (temporally smoothed) tracks as the sequence \
  mode: the goal is measured against it; `oracle, raw clicks` lifts the clicks as given (what single-frame \
  search sees). All depths zero: the same candidates flattened to z = 0.\n\
- Learned MLPs: `scripts/mlp_baseline.py` (numpy), the recipe of Martinez et al. 2017: 2D normalised \
  per frame, linear to 1024, two residual blocks of two (linear 1024, batch norm, ReLU, dropout 0.5), \
  Adam with a decaying rate, stopped on a validation slice of the training clips. Trained on every frame \
  of the training subjects through 2 random cameras of each kind, with 0, 2 or 5 px of click noise \
  drawn anew each epoch. `single frame` lifts each frame alone; `9 frames` sees the frame and its 4 \
  neighbours on each side (the same trunk). Their predictions are scored here.\n\n";

/// The whole held-out evaluation as markdown: tuning on the validation subjects (unless `fixed`
/// settings are given), then every method on the test subject, then one-change ablations.
/// `mlp_dir` holds the baseline's predictions for the files `export` wrote (rows skipped if absent).
pub fn run(protocol: &Protocol, fixed: Option<Settings>, mlp_dir: Option<&Path>) -> Result<String, EvalError> {
    let start = Instant::now();
    let mut doc = String::from(INTRO);
    let (settings, tuning_table, other_travel) = match fixed {
        Some(s) => (s, None, Vec::new()),
        None => {
            let t = tune(protocol)?;
            (t.settings, Some(t.table), t.other_travel)
        }
    };
    let prior = protocol.train_prior(&protocol.train_subjects())?;
    let mean = prior.bone_lengths().mean;
    let clips = protocol.clips_of(TEST_SUBJECT)?;
    let mut rows = Vec::new();
    for camera in [CameraKind::Orthographic, CameraKind::Pinhole] {
        for noise in NOISE_PX {
            let views = test_views(protocol, &clips, camera, noise);
            for (method, lengths, scale) in ROWS {
                let score = evaluate(&views, method, lengths, scale, &mean, &prior, &settings)?;
                rows.push(Row {
                    camera,
                    noise_px: noise,
                    method: method.name().into(),
                    lengths: lengths.name().into(),
                    scale: scale.name().into(),
                    score,
                });
            }
        }
    }
    let mut missing_mlp = Vec::new();
    if let Some(dir) = mlp_dir {
        let (mlp_rows, missing) = score_baseline(protocol, &clips, dir)?;
        rows.extend(mlp_rows);
        missing_mlp = missing;
        // Each baseline row next to the other rows of its condition.
        rows.sort_by(|a, b| a.camera.cmp(&b.camera).then(a.noise_px.total_cmp(&b.noise_px)));
    }
    let headline: Vec<Row> = rows.iter().filter(|r| r.noise_px == TUNING_NOISE_PX).cloned().collect();
    let _ = writeln!(doc, "## Headline: {TUNING_NOISE_PX} px click noise\n\n{}", markdown(&headline));
    let _ = writeln!(doc, "## All conditions\n\n{}", markdown(&rows));
    if !missing_mlp.is_empty() {
        let _ = writeln!(doc, "Learned baseline rows missing (no predictions file): {}\n", missing_mlp.join(", "));
    }
    if let Some(dir) = mlp_dir {
        let path = dir.join(MLP_TRAINING);
        if path.exists() {
            let summary = std::fs::read_to_string(&path).map_err(io(&path))?;
            let _ = writeln!(doc, "## Learned baselines: training\n\n{}", summary.trim_end());
            doc.push('\n');
        }
    }
    let _ = writeln!(
        doc,
        "## One change at a time (test subject, orthographic, {TUNING_NOISE_PX} px, sequence mode, true lengths)\n"
    );
    doc.push_str(&ablations(protocol, &clips, &prior, &settings, &other_travel)?);
    let _ = writeln!(doc, "\n## Where the gap to the oracle comes from (orthographic, {TUNING_NOISE_PX} px, sequence mode, true lengths)\n");
    doc.push_str(&coverage(protocol, &settings)?);
    let _ = writeln!(
        doc,
        "\n## Settings\n\nChosen on subjects {} (each held out in turn from a prior trained on the other training subjects; 003's trials are shorter than a clip): track smoothing σ = {} frames, \
         scale from {} segments, scale mode = {}, scale quantile = {}, scale window = {}, travel = {}, α = {}, steadiness = {}.\n",
        VALIDATION_SUBJECTS.join(", "),
        settings.smoothing,
        segments_name(settings.scale.segments),
        mode_name(settings.scale.mode),
        settings.scale.quantile,
        settings.scale.window,
        travel_name(settings.travel),
        settings.alpha,
        settings.steadiness
    );
    if let Some(t) = tuning_table {
        let _ = writeln!(doc, "<details><summary>Validation grid</summary>\n\n{t}\n</details>\n");
    }
    let _ = writeln!(
        doc,
        "Test subject {TEST_SUBJECT}: {} clips of {} frames at {CLIP_FPS} fps; seed {}; prior K = {}; {}; run time {:.0} s.",
        clips.len(),
        crate::data::CLIP_FRAMES,
        protocol.seed,
        protocol.train_params().components,
        if protocol.quick { "QUICK run (few clips, small prior)" } else { "full run" },
        start.elapsed().as_secs_f64()
    );
    Ok(doc)
}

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

/// Sequence-mode MPJPE when one setting departs from the chosen ones (the gain of each choice),
/// and the search's starting point (the previous evaluation's settings).
fn ablations(
    protocol: &Protocol,
    clips: &[Clip],
    prior: &Prior,
    chosen: &Settings,
    other_travel: &[Settings],
) -> Result<String, EvalError> {
    let views = test_views(protocol, clips, CameraKind::Orthographic, TUNING_NOISE_PX);
    let mean = prior.bone_lengths().mean;
    let mut variants: Vec<(String, Settings)> = vec![("chosen".into(), *chosen)];
    if *chosen != START {
        variants.push(("start of the search (previous settings)".into(), START));
    }
    for smoothing in [0.0, chosen.smoothing / 2.0, chosen.smoothing * 2.0] {
        if smoothing != chosen.smoothing && (smoothing != 0.0 || chosen.smoothing != 0.0) {
            variants.push((format!("smoothing σ = {smoothing}"), Settings { smoothing, ..*chosen }));
        }
    }
    for segments in SEGMENTS_GRID {
        if segments != chosen.scale.segments {
            variants.push((
                format!("scale from {} segments", segments_name(segments)),
                Settings { scale: ScaleOptions { segments, ..chosen.scale }, ..*chosen },
            ));
        }
    }
    for mode in MODE_GRID {
        if mode != chosen.scale.mode {
            variants.push((
                format!("scale mode {}", mode_name(mode)),
                Settings { scale: ScaleOptions { mode, ..chosen.scale }, ..*chosen },
            ));
        }
    }
    // The per-frame mode takes each frame's maximum: it has no quantile to vary.
    for quantile in [0.9, 1.0] {
        if quantile != chosen.scale.quantile && chosen.scale.mode != ScaleMode::Frame {
            variants.push((
                format!("scale quantile {quantile}"),
                Settings { scale: ScaleOptions { quantile, ..chosen.scale }, ..*chosen },
            ));
        }
    }
    for alpha in [0.0, chosen.alpha * 0.2, chosen.alpha * 5.0] {
        if alpha != chosen.alpha {
            variants.push((format!("α = {alpha}"), Settings { alpha, ..*chosen }));
        }
    }
    for steadiness in [0.0, chosen.steadiness * 0.25, chosen.steadiness * 4.0] {
        if steadiness != chosen.steadiness {
            variants.push((format!("steadiness {steadiness}"), Settings { steadiness, ..*chosen }));
        }
    }
    for other in other_travel {
        variants.push((
            format!("travel {}, α = {} (its best on validation)", travel_name(other.travel), other.alpha),
            *other,
        ));
    }
    let mut out = String::from("| variant | MPJPE root (mm) | PA-MPJPE (mm) | sign accuracy | accel error (mm/frame²) |\n|---|---:|---:|---:|---:|\n");
    for (name, settings) in variants {
        let s = evaluate(
            &views,
            Method::Lift(Search::Sequence),
            LengthSource::True,
            ScaleSource::Estimated,
            &mean,
            prior,
            &settings,
        )?;
        let _ = writeln!(
            out,
            "| {name} | {:.1} | {:.1} | {:.1}% | {:.2} |",
            s.mean_mpjpe_root(),
            s.mean_mpjpe_procrustes(),
            100.0 * s.signs.accuracy(),
            s.mean_accel()
        );
    }
    Ok(out)
}

/// The sequence mode against the oracle when each validation subject is held out in turn (prior
/// trained on the other training subjects; the test subject is not used), and on the test subject
/// with a prior that has seen it. The last row is NOT a held-out result: it shows how much of the
/// gap is the prior not covering the held-out subject's kind of motion.
fn coverage(protocol: &Protocol, settings: &Settings) -> Result<String, EvalError> {
    let all: Vec<&str> = protocol.subjects.trials.keys().map(String::as_str).collect();
    let mut folds: Vec<(String, Vec<&str>, &str)> =
        vec![("held out (the tables above)".into(), protocol.train_subjects(), TEST_SUBJECT)];
    for v in VALIDATION_SUBJECTS {
        let rest: Vec<&str> = protocol.train_subjects().into_iter().filter(|s| *s != v).collect();
        folds.push(("held out (training subject)".into(), rest, v));
    }
    folds.push(("**in-sample**: the test subject is also in the training data".into(), all, TEST_SUBJECT));
    let mut out = String::from(
        "| prior | test subject | trained on | sequence MPJPE (mm) | oracle MPJPE (mm) | ratio | sequence sign accuracy | oracle sign accuracy |\n\
         |---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for (label, train_on, subject) in folds {
        let clips = protocol.clips_of(subject)?;
        if clips.is_empty() {
            continue;
        }
        let prior = protocol.train_prior(&train_on)?;
        let views = test_views(protocol, &clips, CameraKind::Orthographic, TUNING_NOISE_PX);
        let mean = prior.bone_lengths().mean;
        let [ours, oracle] = [Method::Lift(Search::Sequence), Method::Oracle { smoothed: true }]
            .map(|m| evaluate(&views, m, LengthSource::True, ScaleSource::Estimated, &mean, &prior, settings));
        let (ours, oracle) = (ours?, oracle?);
        let _ = writeln!(
            out,
            "| {label} | {subject} | {} | {:.1} | {:.1} | {:.2} | {:.1}% | {:.1}% |",
            train_on.join(", "),
            ours.mean_mpjpe_root(),
            oracle.mean_mpjpe_root(),
            ours.mean_mpjpe_root() / oracle.mean_mpjpe_root(),
            100.0 * ours.signs.accuracy(),
            100.0 * oracle.signs.accuracy()
        );
    }
    Ok(out)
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

/// Trial of the example: subject 002's first walk.
pub const EXAMPLE_TRIAL: &str = "002_01";
/// Click noise of the example, pixels.
pub const EXAMPLE_NOISE_PX: f64 = 2.0;

/// Writes `walk.pose2d.json` (the trial at 30 fps through a random orthographic camera, 2 px
/// click noise) and `walk.truth.pose3d.json` (the truth in that camera's frame, root-relative).
pub fn make_example(subjects: &Subjects, seed: u64, out: &Path) -> Result<[PathBuf; 2], EvalError> {
    let trial = subjects
        .trials_of(TEST_SUBJECT)?
        .iter()
        .find(|t| t.path.file_stem().is_some_and(|s| s == EXAMPLE_TRIAL))
        .ok_or_else(|| DataError::UnknownSubject(EXAMPLE_TRIAL.into(), "trial missing from subject 002".into()))?;
    let step = (trial.sequence.fps / CLIP_FPS).round().max(1.0) as usize;
    let frames: Vec<_> = trial.sequence.frames.iter().step_by(step).copied().collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let camera = Camera::random_orthographic(&mut rng, &frames);
    let clicks = frames
        .iter()
        .map(|p| {
            let mut c = camera.project(p);
            crate::camera::add_noise(&mut c, EXAMPLE_NOISE_PX, &mut rng);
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

/// Scores a reconstruction against a truth file (both pose3d, same frames), e.g. the shipped example.
pub fn compare(truth: &Path, reconstruction: &Path) -> Result<crate::harness::Score, EvalError> {
    let read = |p: &Path| pose3d::Document::read(p).map_err(|e| DataError::Input(e.to_string()));
    let (t, r) = (read(truth)?, read(reconstruction)?);
    let frames = |d: &pose3d::Document| d.frames.iter().map(|f| f.frame).collect::<Vec<_>>();
    if frames(&t) != frames(&r) {
        return Err(DataError::Input(format!(
            "{} and {} do not hold the same frame numbers",
            truth.display(),
            reconstruction.display()
        ))
        .into());
    }
    let poses = |d: &pose3d::Document| d.frames.iter().map(|f| f.pose).collect::<Vec<_>>();
    Ok(crate::harness::Score::of_clip(&poses(&r), &poses(&t)))
}

/// The line after which `docs/eval.md` holds hand-written notes that `eval run` keeps.
pub const NOTES_MARKER: &str = "<!-- notes: everything below is kept by `eval run` -->";

/// The new report followed by the notes of the previous one (the marker line and what follows it).
pub fn with_kept_notes(report: &str, previous: Option<&str>) -> String {
    let notes = previous.and_then(|p| p.find(NOTES_MARKER).map(|i| &p[i..])).unwrap_or(NOTES_MARKER);
    format!("{}\n\n{}\n", report.trim_end(), notes.trim_end())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_after_the_marker_survive_a_new_report() {
        let old = format!("# old table\n\n{NOTES_MARKER}\n\nWhy the scale matters.\n");
        let new = with_kept_notes("# new table\n", Some(&old));
        assert_eq!(new, format!("# new table\n\n{NOTES_MARKER}\n\nWhy the scale matters.\n"));
        assert_eq!(with_kept_notes("# t", None), format!("# t\n\n{NOTES_MARKER}\n"));
    }
}
