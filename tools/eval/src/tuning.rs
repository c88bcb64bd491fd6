//! `eval tune`: the settings of lift chosen on the validation subjects, one setting at a time,
//! and the names the reports give them.

use crate::harness::{evaluate, make_views, CameraKind, LengthSource, Method, ScaleSource, Score, Settings, View};
use crate::protocol::{EvalError, Protocol, TUNING_NOISE_PX, VALIDATION_SUBJECTS};
use pointlight_lift::sequence::TravelNorm;
use pointlight_lift::{ScaleMode, ScaleOptions, ScaleSegments, Search, TrackOptions, DEFAULT_SCALE_WINDOW};
use pointlight_prior::Prior;
use std::fmt::Write as _;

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

/// Weights of the prior's sign model (lift's `sign_weight`).
pub const SIGN_WEIGHT_GRID: [f64; 6] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0];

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
    sign_weight: 0.0,
    proportion_weight: 0.0,
    tracks: TrackOptions::DEFAULT,
};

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
/// again with the others fixed, then the steadiness (a full grid would be 300+ runs). One subject alone is a noisy
/// judge: the subjects' motions differ (playground, dance, basketball), and so do their best α.
pub fn tune(protocol: &Protocol) -> Result<Tuning, EvalError> {
    let mut validation = Validation::new(protocol)?;
    let mut chosen = validation.step("1 smoothing", smoothing_candidates(&START))?.0;
    chosen = validation.step("2 scale", scale_candidates(&chosen))?.0;
    // Each travel norm with its own α; the better pair goes on, the other is kept for the ablation.
    let mut per_travel = Vec::new();
    for travel in TRAVEL_GRID {
        let grid: &[f64] = if travel == TravelNorm::Distance { &ALPHA_GRID } else { &SQUARED_ALPHA_GRID };
        let candidates = grid.iter().map(|&alpha| Settings { alpha, travel, ..chosen }).collect();
        per_travel.push(validation.step("3 travel, α", candidates)?);
    }
    chosen = per_travel.iter().min_by(|a, b| a.1.total_cmp(&b.1)).expect("two norms").0;
    chosen = validation.step("4 smoothing", smoothing_candidates(&chosen))?.0;
    let steadiness = STEADINESS_GRID.iter().map(|&steadiness| Settings { steadiness, ..chosen }).collect();
    chosen = validation.step("5 steadiness", steadiness)?.0;
    let signs = SIGN_WEIGHT_GRID.iter().map(|&sign_weight| Settings { sign_weight, ..chosen }).collect();
    chosen = validation.step("6 sign model", signs)?.0;
    let other_travel = per_travel
        .iter()
        .filter(|(s, _)| s.travel != chosen.travel)
        .map(|(s, _)| Settings { travel: s.travel, alpha: s.alpha, ..chosen })
        .collect();
    Ok(Tuning { settings: chosen, table: validation.table, other_travel })
}

fn smoothing_candidates(chosen: &Settings) -> Vec<Settings> {
    SMOOTHING_GRID.iter().map(|&smoothing| Settings { smoothing, ..*chosen }).collect()
}

/// Every scale setting (segments × mode × quantile, and window for the smooth mode).
fn scale_candidates(chosen: &Settings) -> Vec<Settings> {
    let mut scales = Vec::new();
    for segments in SEGMENTS_GRID {
        for mode in MODE_GRID {
            // The per-frame mode takes each frame's maximum: it has no quantile; only the smooth
            // mode has a window.
            let quantiles: &[f64] = if mode == ScaleMode::Frame { &[1.0] } else { &QUANTILE_GRID };
            let windows: &[usize] = if mode == ScaleMode::Smooth { &WINDOW_GRID } else { &[DEFAULT_SCALE_WINDOW] };
            for &quantile in quantiles {
                for &window in windows {
                    scales.push(Settings { scale: ScaleOptions { mode, quantile, window, segments }, ..*chosen });
                }
            }
        }
    }
    scales
}

/// The validation folds (a prior and the views of both cameras per held-out subject) and the
/// table of every setting scored on them.
struct Validation {
    folds: Vec<(Prior, [Vec<View>; 2])>,
    table: String,
}

impl Validation {
    fn new(protocol: &Protocol) -> Result<Validation, EvalError> {
        let mut folds = Vec::new();
        for subject in VALIDATION_SUBJECTS {
            let clips = protocol.clips_of(subject)?;
            let prior = protocol.prior_without(subject)?;
            let views = [CameraKind::Orthographic, CameraKind::Pinhole]
                .map(|camera| make_views(&clips, camera, TUNING_NOISE_PX, protocol.seed));
            folds.push((prior, views));
        }
        let table = String::from(
            "| step | smoothing σ (frames) | scale segments | scale mode | quantile | window | travel | α | steadiness | sign model weight | MPJPE root (mm) | sign accuracy | orthographic MPJPE | pinhole MPJPE |\n\
             |---|---:|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        Ok(Validation { folds, table })
    }

    /// Scores each candidate on every fold, writes its row, and returns the best and its MPJPE
    /// (the first of equals).
    fn step(&mut self, name: &str, candidates: Vec<Settings>) -> Result<(Settings, f64), EvalError> {
        let mut best: Option<(f64, Settings)> = None;
        for settings in candidates {
            let [ortho, pinhole] = self.score(&settings)?;
            let mut s = ortho;
            s.merge(&pinhole);
            let _ = writeln!(
                self.table,
                "| {name} | {} | {:.1} | {:.1}% | {:.1} | {:.1} |",
                setting_values(&settings).join(" | "),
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
    }

    /// The orthographic and the pinhole score of `settings`, pooled over the folds.
    fn score(&self, settings: &Settings) -> Result<[Score; 2], EvalError> {
        let (mut ortho, mut pinhole) = (Score::default(), Score::default());
        for (prior, views) in &self.folds {
            let [o, p] =
                [&views[0], &views[1]].map(|v| score_true_lengths(v, Method::Lift(Search::Sequence), prior, settings));
            ortho.merge(&o?);
            pinhole.merge(&p?);
        }
        Ok([ortho, pinhole])
    }
}

/// The condition the tuning, the ablations and the coverage folds score: the subject's own bone
/// lengths, the scale estimated from the clicks.
pub(crate) fn score_true_lengths(
    views: &[View],
    method: Method,
    prior: &Prior,
    settings: &Settings,
) -> Result<Score, EvalError> {
    let mean = prior.bone_lengths().mean;
    Ok(evaluate(views, method, LengthSource::True, ScaleSource::Estimated, &mean, prior, settings)?)
}

/// The tuned values as the reports write them, in the validation table's order: smoothing σ,
/// scale segments, scale mode, scale quantile, scale window, travel norm, α, steadiness, sign model weight.
pub(crate) fn setting_values(settings: &Settings) -> [String; 9] {
    [
        settings.smoothing.to_string(),
        segments_name(settings.scale.segments).to_string(),
        mode_name(settings.scale.mode).to_string(),
        settings.scale.quantile.to_string(),
        settings.scale.window.to_string(),
        travel_name(settings.travel).to_string(),
        settings.alpha.to_string(),
        settings.steadiness.to_string(),
        settings.sign_weight.to_string(),
    ]
}

/// A travel norm's name in the reports.
pub fn travel_name(travel: TravelNorm) -> &'static str {
    match travel {
        TravelNorm::Distance => "distance",
        TravelNorm::SquaredDistance => "squared",
    }
}

/// A scale segment set's name in the reports.
pub fn segments_name(segments: ScaleSegments) -> &'static str {
    match segments {
        ScaleSegments::All => "all",
        ScaleSegments::Rigid => "limbs + hips",
        ScaleSegments::Limbs => "limbs",
    }
}

/// A scale mode's name in the reports.
pub fn mode_name(mode: ScaleMode) -> &'static str {
    match mode {
        ScaleMode::Sequence => "sequence",
        ScaleMode::Frame => "frame",
        ScaleMode::Smooth => "smooth",
    }
}
