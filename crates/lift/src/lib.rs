//! From 2D annotations to 3D poses.
//!
//! Each of the 11 segments has a known length, so under scaled orthographic projection its depth
//! change is known up to sign: 2048 candidate poses per frame. A factored pose prior picks the
//! likely ones ([`FrameScores`], 136 partial evaluations per frame), and for video a dynamic
//! programme over frames trades prior against joint travel ([`sequence::best_path`]).
//!
//! The pipeline: [`pose2d::Document`] → [`input_tracks`] (smoothed and gap-bridged in sequence
//! search) → [`estimate_scales`] → joints still unknown placed by the prior
//! ([`missing::infer_missing`]) → [`FrameCandidates`] per frame → [`FrameScores`] → best
//! configuration (single frame) or best path (sequence) → [`Reconstruction`], written as a pose3d
//! document ([`Reconstruction::to_pose3d`]) or CSV. Every joint that was `null` in the
//! annotations is flagged in the output ([`FrameResult::inferred`]); see [`missing`] for how such
//! joints are reconstructed and which frames know too little.
//!
//! Output coordinates are camera coordinates in metres (x right, y up, z towards the camera),
//! shifted along z so that each frame's mid-hip has z = 0. x and y are measured from the
//! principal point's ray (image centre, else the clicks' centroid).
//!
//! [`Request`] is the entry point that `reconstruct`, annotate's "reconstruct now" and the
//! evaluation share: it holds the policy (where the lengths come from, what a single frame
//! gets) and gives an [`Outcome`] that the pose3d is written from.
//!
//! ```
//! use pointlight_lift::{Lengths, Options, Request};
//! use pointlight_prior::Prior;
//! use pointlight_skeleton::pose2d;
//! use std::path::Path;
//!
//! let clicks = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/walk.pose2d.json"));
//! let annotations = pose2d::Document::read(clicks)?;
//! // The person's lengths measured on the clip, as `reconstruct` does by default.
//! let request = Request { annotations: &annotations, lengths: Lengths::Estimated { height: None }, options: Options::default() };
//! let outcome = request.run(&Prior::released())?;
//! assert_eq!(outcome.reconstruction.frames.len(), annotations.frames.len());
//! let mut json = Vec::new();
//! outcome.to_pose3d().write_json(&mut json)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

mod bones;
mod geometry;
pub mod missing;
mod pattern;
mod prepared;
mod prior;
mod proportions;
mod request;
mod scale;
pub mod sequence;
mod single;
mod smooth;
pub mod steady;
pub mod swaps;

pub use bones::{BoneLengths, BONE_LENGTH, HEIGHT};
pub use geometry::{expected_half_chord, Camera, FrameCandidates, Points2, Projection};
pub use pattern::{FixedSigns, SignPattern, SIGN_PATTERNS};
/// Bad input to lifting (an annotation file, a bone-length file, a value): the shared input error.
pub use pointlight_skeleton::InputError as LiftError;
pub use prepared::{PreparedClip, Solution};
pub use prior::{FactoredPrior, UniformPrior};
pub use proportions::{
    cost_at_lengths, estimate_lengths, refine_lengths, LiftedPath, MeasuredLengths, LENGTH_QUANTILE,
    LENGTH_REFINE_ROUNDS, LENGTH_ROUNDS, LENGTH_SPREAD, REFINE_FRAMES, SHOWN_SHARE, WIDTH_FLOOR,
};
pub use request::{segment_names, Lengths, LengthsUsed, Outcome, Request};
pub use scale::{
    estimate_scales, ScaleMode, ScaleOptions, ScaleSegments, DEFAULT_SCALE_QUANTILE, DEFAULT_SCALE_WINDOW,
    SCALE_QUANTILE, SCALE_WINDOW,
};
pub use single::{frame_scores, sign_evidence, FrameScores, PARTIAL_EVALUATIONS};
pub use smooth::{smooth_robust, smooth_seen, smooth_tracks, smooth_weighted, RobustFit, Robustness, Weights};

use pointlight_skeleton::ranges::Bounds;
use pointlight_skeleton::{pose2d, pose3d, Joint, Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};
use serde_json::{json, Map, Value};
use std::io::Write;

/// Weight of −log-prior (nats) against travel (with the default norm: squared metres summed over
/// the 12 joints) in the sequence cost: 0.01 lets 10 nats of prior outweigh 0.1 m², e.g. 12
/// joints each moving 9 cm. Chosen by `eval tune` on the validation subjects, each held out in
/// turn (docs/eval.md).
pub const DEFAULT_ALPHA: f64 = 0.01;

/// The α that [`Options::alpha`] and `--alpha` take: 0 (travel alone) to far past any tuned value,
/// short of what would overflow the programme's f32 costs.
pub const ALPHA: Bounds = Bounds { min: 0.0, max: 1e3, unit: "" };

/// Focal lengths of a pinhole camera, pixels (`--focal`): a fisheye on a small image to a long
/// telephoto lens on the largest.
pub const FOCAL: Bounds = Bounds { min: 1.0, max: 1e6, unit: "px" };

/// Detector confidences, and [`TrackOptions::min_confidence`] (`--min-confidence`).
pub use pointlight_skeleton::ranges::CONFIDENCE;

/// σ of [`Options::smoothing`], frames (`--smoothing`): 0 (none) to more than a clip wants.
pub const SMOOTHING: Bounds = Bounds { min: 0.0, max: 100.0, unit: "frames" };

/// Default of [`Options::smoothing`]: σ = 3 frames (100 ms at 30 fps), chosen by `eval tune` on
/// the validation subjects at 2 px click noise (docs/eval.md).
pub const DEFAULT_SMOOTHING: f64 = 3.0;

/// Default of [`Options::travel`], chosen with α on the validation subjects (docs/eval.md).
pub const DEFAULT_TRAVEL: sequence::TravelNorm = sequence::TravelNorm::SquaredDistance;

/// Range of [`Options::steadiness`].
pub const STEADINESS: Bounds = Bounds { min: 0.0, max: 1e3, unit: "" };

/// Default [`Options::steadiness`]: none. Held out by capture source (docs/eval-studios.md), any
/// steadiness made the CMU Daz walks and runs worse, which is what a default may not do.
pub const DEFAULT_STEADINESS: f64 = 0.0;

/// Range of [`Options::sign_weight`].
pub const SIGN_WEIGHT: Bounds = Bounds { min: 0.0, max: 100.0, unit: "" };

/// Default [`Options::sign_weight`], chosen on the sources held out in turn (docs/eval-studios.md):
/// the best pooled weight at which the network makes no source worse than the GMMs alone.
pub const DEFAULT_SIGN_WEIGHT: f64 = 0.15;

/// Range of [`Options::proportion_weight`].
pub const PROPORTION_WEIGHT: Bounds = Bounds { min: 0.0, max: 1e3, unit: "" };

/// Default [`Options::proportion_weight`].
pub const DEFAULT_PROPORTION_WEIGHT: f64 = 0.0;

/// Frame rate written to the output when the annotations carry none.
pub const DEFAULT_FPS: f64 = 30.0;

/// Whether frames are solved together or each alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Search {
    /// Dynamic programming over the whole sequence (a lone frame is searched alone).
    Sequence,
    /// Each frame its own most likely configuration.
    Single,
}

/// Everything the pipeline needs besides the annotations, the prior and the bone lengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Projection of the annotations' camera.
    pub camera: Camera,
    /// How the image scale is estimated from the clicks and the bone lengths.
    pub scale: ScaleOptions,
    /// Weight of −log-prior against joint travel in the sequence cost ([`DEFAULT_ALPHA`]).
    pub alpha: f64,
    /// How joint travel is charged in the sequence cost.
    pub travel: sequence::TravelNorm,
    /// Weight of the joints' squared acceleration (m² per frame⁴) that refines the sequence
    /// path ([`steady`]); 0 leaves the DP's path as it is.
    pub steadiness: f64,
    /// Weight of the prior's sign model (its log-probability of each configuration's depth
    /// signs, added to the log-prior); 0, or a prior without one, scores by the GMMs alone.
    pub sign_weight: f64,
    /// Weight of the prior's body proportions (minus their log-density) in the cost the
    /// lengths' refinement minimises when no lengths are given; 0: the clip's evidence alone.
    pub proportion_weight: f64,
    /// Whether frames are solved together or each alone.
    pub search: Search,
    /// Standard deviation in frames of the temporal smoothing of the clicks ([`smooth_tracks`])
    /// in sequence search; 0 = none. Single-frame search treats frames as unrelated images.
    pub smoothing: f64,
    /// Candidates listed per frame, most likely first (0: none).
    pub top_k: usize,
    /// How detector errors in the tracks are handled.
    pub tracks: TrackOptions,
}

/// How the tracks are cleaned of a detector's errors before lifting ([`input_tracks`]); the
/// defaults were chosen on the validation subjects (docs/eval-detector.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackOptions {
    /// Undo left/right label swaps found on the tracks ([`swaps`]), in sequence search.
    pub relabel: bool,
    /// Weigh points far off their track down in the smoothing ([`smooth_robust`]).
    pub robust: bool,
    /// A point's weight in the smoothing is its detector confidence to this power (0: all alike;
    /// clicks without a confidence weigh 1).
    pub confidence_power: f64,
    /// Points with a detector confidence below this are treated as not seen (0: none).
    pub min_confidence: f64,
}

impl TrackOptions {
    /// The settings chosen on the validation subjects.
    pub const DEFAULT: TrackOptions =
        TrackOptions { relabel: true, robust: true, confidence_power: 2.0, min_confidence: 0.0 };
}

impl Default for TrackOptions {
    fn default() -> TrackOptions {
        TrackOptions::DEFAULT
    }
}

impl Options {
    /// Refuses any option out of its range, with an error of kind `Parameter`. Every entry point
    /// taking options runs it first, so that an option's fault is found before any frame's.
    pub fn validate(&self) -> Result<(), LiftError> {
        ALPHA.check(self.alpha).map_err(|m| LiftError::parameter(format!("alpha {m}")))?;
        STEADINESS.check(self.steadiness).map_err(|m| LiftError::parameter(format!("steadiness {m}")))?;
        SIGN_WEIGHT.check(self.sign_weight).map_err(|m| LiftError::parameter(format!("the sign weight {m}")))?;
        PROPORTION_WEIGHT
            .check(self.proportion_weight)
            .map_err(|m| LiftError::parameter(format!("the proportion weight {m}")))?;
        if let Camera::Pinhole { focal } = self.camera {
            FOCAL.check(focal).map_err(|m| LiftError::parameter(format!("the focal length {m}")))?;
        }
        let track = &self.tracks;
        CONFIDENCE
            .check(track.min_confidence)
            .map_err(|m| LiftError::parameter(format!("the minimum confidence {m}")))?;
        if !(track.confidence_power.is_finite() && track.confidence_power >= 0.0) {
            return Err(LiftError::parameter(format!(
                "confidence power must be a non-negative number, got {}",
                track.confidence_power
            )));
        }
        smooth::check_sigma(self.smoothing)?;
        self.scale.validate()?;
        if self.top_k > pattern::SIGN_PATTERNS {
            let message = format!("top_k must be at most {}, got {}", pattern::SIGN_PATTERNS, self.top_k);
            return Err(LiftError::parameter(message));
        }
        Ok(())
    }
}

impl Default for Options {
    fn default() -> Options {
        Options {
            camera: Camera::Orthographic,
            scale: ScaleOptions::default(),
            alpha: DEFAULT_ALPHA,
            travel: DEFAULT_TRAVEL,
            steadiness: DEFAULT_STEADINESS,
            sign_weight: DEFAULT_SIGN_WEIGHT,
            proportion_weight: DEFAULT_PROPORTION_WEIGHT,
            search: Search::Sequence,
            smoothing: DEFAULT_SMOOTHING,
            top_k: 0,
            tracks: TrackOptions::DEFAULT,
        }
    }
}

/// One of a frame's ranked configurations.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// The segments' depth signs.
    pub config: SignPattern,
    /// The prior's log-density of the pose, nats.
    pub log_prior: f64,
    /// Camera coordinates, mid-hip at z = 0.
    pub pose: Pose,
}

/// The chosen pose of one frame and how it was obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameResult {
    /// The frame number from the annotations.
    pub frame: u64,
    /// The configuration the search picked.
    pub chosen: Candidate,
    /// Pixels per metre.
    pub scale: f64,
    /// Segments of the chosen pose longer in the image than their bone allows.
    pub clamped: usize,
    /// The `top_k` best configurations by the frame's own score (the prior's log-density, plus
    /// the sign network's weighted evidence), best first.
    pub candidates: Vec<Candidate>,
    /// Joints not seen in this frame (`null` in the annotations), canonical order: their 2D
    /// position was bridged from neighbouring frames or inferred from the prior.
    pub inferred: [bool; JOINT_COUNT],
    /// Joints whose left/right label was exchanged with their mirror's ([`swaps`]).
    pub relabelled: [bool; JOINT_COUNT],
    /// Segments whose depth sign the annotations fixed in this frame.
    pub fixed: [bool; SEGMENT_COUNT],
}

/// A reconstructed sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Reconstruction {
    /// Frames per second, from the annotations or [`DEFAULT_FPS`].
    pub fps: f64,
    /// One result per annotated frame, in the annotations' order.
    pub frames: Vec<FrameResult>,
    /// Where the clip stands in the scene, once placed ([`Outcome::place`]).
    pub scene: Option<Scene>,
}

/// A clip placed in the scene ([`pointlight_motion::place`]): its floor, how its path along the
/// camera's axis was found, and each frame's feet on the ground.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The floor in the camera's frame.
    pub floor: pose3d::Floor,
    /// How the root's depth was found.
    pub path: pointlight_motion::PathSource,
    /// Each frame's `[left, right]` ankle on the ground.
    pub contacts: Vec<[bool; 2]>,
    /// The camera's pitch and roll relative to the floor, degrees.
    pub camera_pitch_roll: (f64, f64),
}

/// The 2D tracks the pipeline lifts, before the prior places what is still unknown.
#[derive(Clone, Debug, PartialEq)]
pub struct Tracks {
    /// Pixels per frame and joint; unknown points are NaN.
    pub points: Vec<Points2>,
    /// Points given in the annotations (not `null`).
    pub seen: Vec<[bool; JOINT_COUNT]>,
    /// Points seen or bridged from neighbouring frames ([`missing::bridge_gaps`]).
    pub known: Vec<[bool; JOINT_COUNT]>,
    /// Joints whose labels were exchanged back ([`swaps::find_swaps`]); points and masks above
    /// are in the corrected labels.
    pub relabelled: Vec<swaps::Relabelled>,
}

/// The clicks the pipeline lifts. Points below the minimum confidence count as unseen. In
/// sequence search, label swaps are undone ([`swaps::find_swaps`]), the tracks smoothed over time
/// with each point weighted by its confidence ([`smooth_weighted`], or [`smooth_robust`]) and
/// bridged over gaps (end gaps up to `max_end_hold` frames held, [`missing::bridge_gaps`]); as
/// given otherwise.
pub fn input_tracks(annotations: &pose2d::Document, options: &Options, max_end_hold: u64) -> Result<Tracks, LiftError> {
    options.validate()?;
    let track = &options.tracks;
    let kept = |p: &Option<pose2d::Point>| p.filter(|p| p.confidence.is_none_or(|c| c >= track.min_confidence));
    let mut seen: Vec<[bool; JOINT_COUNT]> = Vec::with_capacity(annotations.frames.len());
    let mut raw: Vec<Points2> = Vec::with_capacity(annotations.frames.len());
    let mut weights: Vec<Weights> = Vec::with_capacity(annotations.frames.len());
    for frame in &annotations.frames {
        let points = frame.points.map(|p| kept(&p));
        seen.push(points.map(|p| p.is_some()));
        raw.push(points.map(|p| p.map_or([f64::NAN; 2], |p| p.uv)));
        weights.push(points.map(|p| p.map_or(0.0, |p| p.confidence.map_or(1.0, |c| c.powf(track.confidence_power)))));
    }
    match options.search {
        Search::Sequence => {
            let numbers: Vec<u64> = annotations.frames.iter().map(|f| f.frame).collect();
            let relabelled = if track.relabel {
                swaps::find_swaps(&raw, &weights, &numbers)?
            } else {
                vec![[false; JOINT_COUNT]; raw.len()]
            };
            for (((raw, seen), weights), relabelled) in raw.iter_mut().zip(&mut seen).zip(&mut weights).zip(&relabelled)
            {
                swaps::undo_swaps(raw, relabelled);
                swaps::undo_swaps(seen, relabelled);
                swaps::undo_swaps(weights, relabelled);
            }
            let mut points = if track.robust {
                let mut fit = smooth_robust(&raw, &weights, &numbers, options.smoothing, Robustness::SMOOTHING)?.points;
                // Unseen points stay unknown here: the gap bridging below decides about them.
                for (fit, seen) in fit.iter_mut().zip(&seen) {
                    for (p, seen) in fit.iter_mut().zip(seen) {
                        if !seen {
                            *p = [f64::NAN; 2];
                        }
                    }
                }
                fit
            } else {
                smooth_weighted(&raw, &weights, &numbers, options.smoothing)?
            };
            let known = missing::bridge_gaps(&mut points, &seen, &numbers, max_end_hold);
            Ok(Tracks { points, seen, known, relabelled })
        }
        Search::Single => {
            let relabelled = vec![[false; JOINT_COUNT]; raw.len()];
            Ok(Tracks { points: raw, known: seen.clone(), seen, relabelled })
        }
    }
}

impl Reconstruction {
    /// Each frame's mid-hip depth along z seen by `camera`: through a pinhole −focal / scale (in
    /// front of the camera); `None` orthographically, where the image says nothing of depth.
    pub fn root_depths(&self, camera: Camera) -> Option<Vec<f64>> {
        match camera {
            Camera::Orthographic => None,
            Camera::Pinhole { focal } => Some(self.frames.iter().map(|f| -focal / f.scale).collect()),
        }
    }

    /// The pose3d document, with per-frame extras `signs` (11 × ±1 in segment order), `log_prior`,
    /// `scale` (pixels per metre), `clamped`, `inferred` (names of the joints not seen, omitted
    /// when every joint was seen, so complete input gives the same file as before) and, when
    /// requested, `candidates`.
    pub fn to_pose3d(&self) -> pose3d::Document {
        let frames = self
            .frames
            .iter()
            .enumerate()
            .map(|(n, f)| {
                let mut extra = Map::new();
                extra.insert("signs".into(), json!(f.chosen.config.signs()));
                extra.insert("log_prior".into(), json!(f.chosen.log_prior));
                extra.insert("scale".into(), json!(f.scale));
                extra.insert("clamped".into(), json!(f.clamped));
                if f.inferred.iter().any(|i| *i) {
                    let names: Vec<&str> =
                        Joint::ALL.iter().filter(|j| f.inferred[j.index()]).map(|j| j.name()).collect();
                    extra.insert("inferred".into(), json!(names));
                }
                if f.relabelled.iter().any(|r| *r) {
                    let names: Vec<&str> =
                        Joint::ALL.iter().filter(|j| f.relabelled[j.index()]).map(|j| j.name()).collect();
                    extra.insert("relabelled".into(), json!(names));
                }
                if f.fixed.iter().any(|f| *f) {
                    let names: Vec<&str> =
                        Segment::ALL.iter().filter(|s| f.fixed[s.index()]).map(|s| s.name()).collect();
                    extra.insert("depth_signs_fixed".into(), json!(names));
                }
                let mut frame = pose3d::Frame { frame: f.frame, pose: f.chosen.pose, extra };
                if let Some(scene) = &self.scene {
                    frame.set_contacts(scene.contacts[n]);
                }
                if !f.candidates.is_empty() {
                    let list: Vec<Value> = f
                        .candidates
                        .iter()
                        .map(|c| json!({"signs": c.config.signs(), "log_prior": c.log_prior, "points": c.pose.points}))
                        .collect();
                    frame.extra.insert("candidates".into(), Value::Array(list));
                }
                frame
            })
            .collect();
        let mut document = pose3d::Document { fps: self.fps, frames, extra: Map::new() };
        if let Some(scene) = &self.scene {
            document.extra.insert("root_path".into(), json!(scene.path.name()));
            document.set_floor(&scene.floor);
            let (pitch, roll) = scene.camera_pitch_roll;
            document.extra.insert("camera_pitch_roll_deg".into(), json!([pitch, roll]));
        }
        document
    }

    /// One row per frame and joint: `frame,joint,x_m,y_m,z_m,inferred,relabelled,contact` (metres,
    /// the pose3d coordinates, to the micrometre as analyze's tables; `inferred` 1 for a joint not
    /// seen in that frame, `relabelled` 1 for a joint whose left/right label was exchanged back,
    /// `contact` 1 for an ankle on the ground in a placed clip, else 0).
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "frame,joint,x_m,y_m,z_m,inferred,relabelled,contact")?;
        for (n, f) in self.frames.iter().enumerate() {
            let feet = self.scene.as_ref().map_or([false; 2], |s| s.contacts[n]);
            for joint in Joint::ALL {
                let [x, y, z] = f.chosen.pose.joint(joint);
                let (inferred, relabelled) =
                    (u8::from(f.inferred[joint.index()]), u8::from(f.relabelled[joint.index()]));
                let contact = match joint {
                    Joint::LeftAnkle => u8::from(feet[0]),
                    Joint::RightAnkle => u8::from(feet[1]),
                    _ => 0,
                };
                writeln!(out, "{},{},{x:.6},{y:.6},{z:.6},{inferred},{relabelled},{contact}", f.frame, joint.name())?;
            }
        }
        Ok(())
    }
}
