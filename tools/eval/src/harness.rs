//! The evaluation protocol: clips → synthetic views → predictions of each method → scores.
//!
//! Everything is deterministic for a given seed: each clip's camera and each view's noise come
//! from their own ChaCha stream, so adding a noise level or a method changes no other number.

use crate::camera::{add_noise, Clicks, SyntheticCamera, FOCAL_PX, IMAGE_SIZE};
use crate::data::{Clip, CLIP_FPS};
use crate::metrics::{acceleration_error, mpjpe_procrustes, mpjpe_root, SignTally};
use pointlight_lift::sequence::TravelNorm;
use pointlight_lift::{
    BoneLengths, FactoredPrior, FrameCandidates, Lengths, LiftError, Options, PreparedClip, Request, ScaleOptions,
    Search, SignPattern, TrackOptions, SIGN_PATTERNS,
};
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{Point3, Pose, Segment, SEGMENT_COUNT};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Which synthetic camera made a view.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum CameraKind {
    /// Scaled orthographic, random scale.
    Orthographic,
    /// Pinhole at a random distance, focal length [`FOCAL_PX`].
    Pinhole,
}

impl CameraKind {
    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            CameraKind::Orthographic => "orthographic",
            CameraKind::Pinhole => "pinhole",
        }
    }

    /// The camera model `reconstruct` is told about (the pinhole's focal length is known).
    pub fn lift_camera(self) -> pointlight_lift::Camera {
        match self {
            CameraKind::Orthographic => pointlight_lift::Camera::Orthographic,
            CameraKind::Pinhole => pointlight_lift::Camera::Pinhole { focal: FOCAL_PX },
        }
    }
}

/// One clip seen through one camera with one noise level.
#[derive(Clone, Debug)]
pub struct View {
    /// The clip's label.
    pub label: String,
    /// Which camera made it.
    pub camera: CameraKind,
    /// Standard deviation of the click noise, pixels.
    pub noise_px: f64,
    /// Camera frame (x right, y up, z towards the camera), mid-hip at the origin.
    pub truth: Vec<Pose>,
    /// The same with the root's motion: the mocap's poses in the camera's frame.
    pub truth_in_scene: Vec<Pose>,
    /// The mocap's up (world +y) in the camera's frame.
    pub up: Point3,
    /// The noisy clicks of each frame.
    pub clicks: Vec<Clicks>,
    /// Pixels per metre at each frame's mid-hip (constant for orthographic views).
    pub true_scales: Vec<f64>,
}

impl View {
    /// The clip's own segment lengths (mean over its frames; mocap limbs are rigid).
    pub fn true_lengths(&self) -> [f64; SEGMENT_COUNT] {
        let mut out = [0.0; SEGMENT_COUNT];
        for pose in &self.truth {
            for s in Segment::ALL {
                out[s.index()] += pose.segment_length(s) / self.truth.len() as f64;
            }
        }
        out
    }

    /// The clicks as a pose2d document, frames numbered from 0.
    pub fn annotations(&self) -> pose2d::Document {
        pose2d::Document {
            image_size: Some(IMAGE_SIZE),
            fps: Some(CLIP_FPS),
            frames: self.clicks.iter().enumerate().map(|(i, p)| pose2d::Frame::clicked(i as u64, p)).collect(),
        }
    }
}

/// Views of every clip through `camera` with `noise_px` of click noise. The camera of clip `i`
/// depends only on (seed, camera kind, i); its noise also on the noise level.
pub fn make_views(clips: &[Clip], camera: CameraKind, noise_px: f64, seed: u64) -> Vec<View> {
    clips
        .iter()
        .enumerate()
        .map(|(i, clip)| {
            let mut camera_rng = ChaCha8Rng::seed_from_u64(seed);
            camera_rng.set_stream(2 * i as u64 + camera as u64);
            let cam = match camera {
                CameraKind::Orthographic => SyntheticCamera::random_orthographic(&mut camera_rng, &clip.frames),
                CameraKind::Pinhole => SyntheticCamera::random_pinhole(&mut camera_rng, &clip.frames),
            };
            let mut noise_rng = ChaCha8Rng::seed_from_u64(seed ^ noise_px.to_bits());
            noise_rng.set_stream(2 * i as u64 + camera as u64);
            let clicks = clip
                .frames
                .iter()
                .map(|pose| {
                    let mut c = cam.project(pose);
                    add_noise(&mut c, noise_px, &mut noise_rng);
                    c
                })
                .collect();
            View {
                label: clip.label.clone(),
                camera,
                noise_px,
                truth: clip.frames.iter().map(|p| cam.truth(p)).collect(),
                truth_in_scene: clip.frames.iter().map(|p| Pose::new(p.points.map(|q| cam.to_camera(q)))).collect(),
                up: pointlight_maths::mat3::apply(&cam.rotation, [0.0, 1.0, 0.0]),
                clicks,
                true_scales: clip.frames.iter().map(|p| cam.scale_at(p)).collect(),
            }
        })
        .collect()
}

/// Where a method's bone lengths come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LengthSource {
    /// The subject's own lengths, measured on the truth.
    True,
    /// The model's mean lengths scaled to the subject's height (what `--height` gives a user).
    Height,
    /// The model's mean lengths as they are (no information about the subject).
    Mean,
}

impl LengthSource {
    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            LengthSource::True => "true",
            LengthSource::Height => "mean × height",
            LengthSource::Mean => "mean",
        }
    }

    /// The lengths this source gives for `view`'s body.
    pub fn lengths(self, view: &View, model_mean: &[f64; SEGMENT_COUNT]) -> Result<BoneLengths, LiftError> {
        let truth = BoneLengths::new(view.true_lengths())?;
        match self {
            LengthSource::True => Ok(truth),
            LengthSource::Height => BoneLengths::new(*model_mean)?.scaled_to_height(truth.implied_height()),
            LengthSource::Mean => BoneLengths::new(*model_mean),
        }
    }
}

/// Where a method's image scale comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScaleSource {
    /// Estimated from the clicks by lift ([`Settings::scale`]): what `reconstruct` does.
    Estimated,
    /// The camera's true pixels per metre at the mid-hip: isolates the scale estimate's share of the error.
    True,
}

impl ScaleSource {
    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            ScaleSource::Estimated => "estimated",
            ScaleSource::True => "true",
        }
    }
}

/// A way of turning a view's clicks into 3D poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// `pointlight-lift`, each frame alone or the DP over the clip.
    Lift(Search),
    /// The best of the 2048 candidates of each frame, judged against the truth: a lower bound.
    /// `smoothed`: lifted from the sequence mode's smoothed tracks (its fair bound), else from the raw clicks.
    Oracle {
        /// From the smoothed tracks rather than the raw clicks.
        smoothed: bool,
    },
    /// Every joint in the image plane (the candidates' x, y with z = 0).
    ZeroDepth,
}

impl Method {
    /// Name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::Lift(Search::Single) => "pointlight, single frame",
            Method::Lift(Search::Sequence) => "pointlight, sequence (DP)",
            Method::Oracle { smoothed: true } => "oracle (best of 2048)",
            Method::Oracle { smoothed: false } => "oracle, raw clicks",
            Method::ZeroDepth => "all depths zero",
        }
    }
}

/// The lifting settings under evaluation (α, scale estimation, track smoothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Weight of −log-prior against travel ([`pointlight_lift::Options::alpha`]).
    pub alpha: f64,
    /// How the scale is estimated.
    pub scale: ScaleOptions,
    /// σ in frames of lift's track smoothing (sequence mode), 0 = none.
    pub smoothing: f64,
    /// How travel is charged.
    pub travel: TravelNorm,
    /// Weight of the acceleration in the sequence path's refinement (lift's `steadiness`).
    pub steadiness: f64,
    /// Weight of the prior's sign model (lift's `sign_weight`).
    pub sign_weight: f64,
    /// Weight of the prior's body proportions (lift's `proportion_weight`).
    pub proportion_weight: f64,
    /// How the tracks are cleaned.
    pub tracks: TrackOptions,
}

impl Default for Settings {
    /// Lift's defaults, as `reconstruct` runs.
    fn default() -> Settings {
        let options = pointlight_lift::Options::default();
        Settings {
            alpha: options.alpha,
            scale: options.scale,
            smoothing: options.smoothing,
            travel: options.travel,
            steadiness: options.steadiness,
            sign_weight: options.sign_weight,
            proportion_weight: options.proportion_weight,
            tracks: options.tracks,
        }
    }
}

impl Settings {
    /// Lift's options for these settings, a view's camera and a search.
    pub fn options(&self, camera: CameraKind, search: Search) -> Options {
        Options {
            camera: camera.lift_camera(),
            scale: self.scale,
            alpha: self.alpha,
            travel: self.travel,
            steadiness: self.steadiness,
            sign_weight: self.sign_weight,
            proportion_weight: self.proportion_weight,
            search,
            smoothing: self.smoothing,
            top_k: 0,
            tracks: self.tracks,
        }
    }
}

/// Predicted poses (camera frame) for every frame of `view`.
pub fn predict(
    view: &View,
    method: Method,
    lengths: &BoneLengths,
    scale: ScaleSource,
    prior: &(impl FactoredPrior + Sync),
    settings: &Settings,
) -> Result<Vec<Pose>, LiftError> {
    let annotations = view.annotations();
    // The search whose tracks (smoothed or raw clicks) a method lifts.
    let search = match method {
        Method::Lift(search) => search,
        Method::Oracle { smoothed: true } => Search::Sequence,
        Method::Oracle { smoothed: false } | Method::ZeroDepth => Search::Single,
    };
    let options = settings.options(view.camera, search);
    if let (Method::Lift(_), ScaleSource::Estimated) = (method, scale) {
        // What `reconstruct --bone-lengths` runs: the library's entry point with the lengths given.
        let request = Request { annotations: &annotations, lengths: Lengths::Given(*lengths), options };
        return Ok(request.run(prior)?.reconstruction.frames.into_iter().map(|f| f.chosen.pose).collect());
    }
    // Otherwise lift's stages: its tracks, its scales (or the true scales), its candidates, and
    // its path or the one an oracle picks among them.
    let clip = PreparedClip::new(&annotations, &options)?;
    let scales = match scale {
        ScaleSource::Estimated => clip.scales(prior, lengths, 0.0, &options)?,
        ScaleSource::True => view.true_scales.clone(),
    };
    if let Method::Lift(_) = method {
        let solved = clip.solve_at(prior, (lengths, 0.0), &options, scales)?;
        return Ok(solved.candidates().iter().zip(solved.path()).map(|(f, c)| f.camera_pose(*c)).collect());
    }
    let (_, frames) = clip.candidates(prior, (lengths, 0.0), &scales)?;
    Ok(frames
        .iter()
        .zip(&view.truth)
        .map(|(f, truth)| match method {
            Method::ZeroDepth => {
                let mut pose = f.camera_pose(SignPattern::from_index(0));
                pose.points.iter_mut().for_each(|p| p[2] = 0.0);
                pose
            }
            _ => f.camera_pose(oracle_config(f, truth)),
        })
        .collect())
}

/// The configuration among a frame's candidates nearest the truth (root-aligned MPJPE).
fn oracle_config(frame: &FrameCandidates, truth: &Pose) -> SignPattern {
    (0..SIGN_PATTERNS)
        .map(SignPattern::from_index)
        .min_by(|a, b| mpjpe_root(&frame.camera_pose(*a), truth).total_cmp(&mpjpe_root(&frame.camera_pose(*b), truth)))
        .expect("2048 candidates")
}

/// Sums of every measure over frames, so that scores of clips merge exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Score {
    /// Frames scored.
    pub frames: usize,
    /// Sum over frames of the root-aligned MPJPE, metres.
    pub mpjpe_root: f64,
    /// Sum over frames of the Procrustes-aligned MPJPE, metres.
    pub mpjpe_procrustes: f64,
    /// Depth signs counted and correct.
    pub signs: SignTally,
    /// Sum of the acceleration errors ([`crate::metrics::acceleration_error`]).
    pub accel: f64,
    /// Terms in `accel`.
    pub accel_terms: usize,
}

impl Score {
    /// Scores one clip's predictions.
    pub fn of_clip(pred: &[Pose], truth: &[Pose]) -> Score {
        let mut score = Score { frames: pred.len(), ..Score::default() };
        for (p, t) in pred.iter().zip(truth) {
            score.mpjpe_root += mpjpe_root(p, t);
            score.mpjpe_procrustes += mpjpe_procrustes(p, t);
            score.signs.add(p, t);
        }
        (score.accel, score.accel_terms) = acceleration_error(pred, truth);
        score
    }

    /// Adds another clip's sums.
    pub fn merge(&mut self, other: &Score) {
        self.frames += other.frames;
        self.mpjpe_root += other.mpjpe_root;
        self.mpjpe_procrustes += other.mpjpe_procrustes;
        self.signs.merge(other.signs);
        self.accel += other.accel;
        self.accel_terms += other.accel_terms;
    }

    /// Millimetres.
    pub fn mean_mpjpe_root(&self) -> f64 {
        1000.0 * self.mpjpe_root / self.frames as f64
    }

    /// Millimetres.
    pub fn mean_mpjpe_procrustes(&self) -> f64 {
        1000.0 * self.mpjpe_procrustes / self.frames as f64
    }

    /// Millimetres per frame² at [`CLIP_FPS`].
    pub fn mean_accel(&self) -> f64 {
        1000.0 * self.accel / self.accel_terms as f64
    }
}

/// Scores `method` on every view (in parallel; merged in view order, so the sums are reproducible).
pub fn evaluate(
    views: &[View],
    method: Method,
    lengths: LengthSource,
    scale: ScaleSource,
    model_mean: &[f64; SEGMENT_COUNT],
    prior: &(impl FactoredPrior + Sync),
    settings: &Settings,
) -> Result<Score, LiftError> {
    let per_view: Vec<Score> = views
        .par_iter()
        .map(|view| {
            let l = lengths.lengths(view, model_mean)?;
            let pred =
                predict(view, method, &l, scale, prior, settings).map_err(|e| e.with_path(view.label.clone()))?;
            Ok(Score::of_clip(&pred, &view.truth))
        })
        .collect::<Result<_, LiftError>>()?;
    Ok(total(&per_view))
}

/// A prior with its bodies hidden: the same pose terms and sign network, no proportion prior
/// (unmeasured segments take the mean body's share, and the refinement has no penalty), to
/// measure what the proportion prior does.
pub struct WithoutProportions<'a>(pub &'a pointlight_prior::Prior);

impl FactoredPrior for WithoutProportions<'_> {
    fn upper_term(&self, pose: &Pose) -> f64 {
        FactoredPrior::upper_term(self.0, pose)
    }
    fn lower_term(&self, pose: &Pose) -> f64 {
        FactoredPrior::lower_term(self.0, pose)
    }
    fn coupling_term(&self, pose: &Pose) -> f64 {
        FactoredPrior::coupling_term(self.0, pose)
    }
    fn upper_terms(&self, poses: &[Pose], out: &mut [f64]) {
        FactoredPrior::upper_terms(self.0, poses, out)
    }
    fn lower_terms(&self, poses: &[Pose], out: &mut [f64]) {
        FactoredPrior::lower_terms(self.0, poses, out)
    }
    fn coupling_terms(&self, poses: &[Pose], out: &mut [f64]) {
        FactoredPrior::coupling_terms(self.0, poses, out)
    }
    fn mean_lengths(&self) -> Option<[f64; SEGMENT_COUNT]> {
        FactoredPrior::mean_lengths(self.0)
    }
    fn sign_logits(&self, frames: &[pose2d::Points2], fps: f64) -> Option<Vec<[f64; SEGMENT_COUNT]>> {
        FactoredPrior::sign_logits(self.0, frames, fps)
    }
}

/// Scores each view lifted as `reconstruct` does without lengths (estimated on the clip, at
/// `height` metres when given: the true height with `true_height`), and the lengths it used
/// against the truth's, in view order.
pub fn evaluate_without_lengths(
    views: &[View],
    prior: &(impl FactoredPrior + Sync),
    settings: &Settings,
    true_height: bool,
) -> Result<(Score, Vec<(BoneLengths, BoneLengths)>), LiftError> {
    let per_view: Vec<(Score, (BoneLengths, BoneLengths))> = views
        .par_iter()
        .map(|view| {
            let truth = BoneLengths::new(view.true_lengths())?;
            let height = true_height.then(|| truth.implied_height());
            let annotations = view.annotations();
            let options = settings.options(view.camera, Search::Sequence);
            let request = Request { annotations: &annotations, lengths: Lengths::Estimated { height }, options };
            let outcome = request.run(prior).map_err(|e| e.with_path(view.label.clone()))?;
            let poses: Vec<Pose> = outcome.reconstruction.frames.iter().map(|f| f.chosen.pose).collect();
            Ok((Score::of_clip(&poses, &view.truth), (outcome.lengths, truth)))
        })
        .collect::<Result<_, LiftError>>()?;
    let (scores, pairs): (Vec<Score>, Vec<_>) = per_view.into_iter().unzip();
    Ok((total(&scores), pairs))
}

/// Scores external predictions (one pose per frame of every view, in view order).
pub fn score_predictions(views: &[View], predictions: &[Pose]) -> Score {
    let mut offset = 0;
    let per_view: Vec<Score> = views
        .iter()
        .map(|v| {
            let s = Score::of_clip(&predictions[offset..offset + v.truth.len()], &v.truth);
            offset += v.truth.len();
            s
        })
        .collect();
    total(&per_view)
}

fn total(scores: &[Score]) -> Score {
    let mut sum = Score::default();
    for s in scores {
        sum.merge(s);
    }
    sum
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use pointlight_lift::{ScaleMode, ScaleSegments};

    use pointlight_lift::UniformPrior as Flat;

    /// Prefers some depths over others, with no ties: a linear form of the joints' depths
    /// (root-relative), each term reading only its own joints.
    pub(crate) struct Tilted;

    impl FactoredPrior for Tilted {
        fn upper_term(&self, p: &Pose) -> f64 {
            (0..6).map(|j| (j as f64 + 1.3).sin() * p.points[j][2]).sum()
        }
        fn lower_term(&self, p: &Pose) -> f64 {
            (6..12).map(|j| (j as f64 + 0.7).cos() * p.points[j][2]).sum()
        }
        fn coupling_term(&self, _: &Pose) -> f64 {
            0.0
        }
    }

    /// A rigid stick figure walking on the spot with swinging limbs, 120 frames at 30 fps.
    fn clip() -> Clip {
        use pointlight_skeleton::Joint::*;
        let frames = (0..crate::data::CLIP_FRAMES)
            .map(|t| {
                let a = 0.6 * (t as f64 * 0.2).sin();
                let mut p = [[0.0; 3]; 12];
                p[LeftHip.index()] = [-0.1, 1.0, 0.0];
                p[RightHip.index()] = [0.1, 1.0, 0.0];
                p[LeftShoulder.index()] = [-0.18, 1.5, 0.0];
                p[RightShoulder.index()] = [0.18, 1.5, 0.0];
                p[LeftElbow.index()] = [-0.2, 1.5 - 0.3 * a.cos(), 0.3 * a.sin()];
                p[RightElbow.index()] = [0.2, 1.5 - 0.3 * a.cos(), -0.3 * a.sin()];
                p[LeftWrist.index()] = [-0.2, 1.5 - 0.55 * a.cos(), 0.55 * a.sin()];
                p[RightWrist.index()] = [0.2, 1.5 - 0.55 * a.cos(), -0.55 * a.sin()];
                p[LeftKnee.index()] = [-0.1, 1.0 - 0.45 * a.cos(), -0.45 * a.sin()];
                p[RightKnee.index()] = [0.1, 1.0 - 0.45 * a.cos(), 0.45 * a.sin()];
                p[LeftAnkle.index()] = [-0.1, 1.0 - 0.9 * a.cos(), -0.9 * a.sin()];
                p[RightAnkle.index()] = [0.1, 1.0 - 0.9 * a.cos(), 0.9 * a.sin()];
                Pose::new(p)
            })
            .collect();
        Clip { label: "synthetic".into(), frames }
    }

    fn settings() -> Settings {
        let scale = ScaleOptions {
            mode: ScaleMode::Sequence,
            quantile: 1.0,
            segments: ScaleSegments::All,
            ..ScaleOptions::default()
        };
        Settings {
            alpha: 0.05,
            scale,
            smoothing: 0.0,
            travel: TravelNorm::Distance,
            steadiness: 0.0,
            sign_weight: 0.0,
            proportion_weight: 0.0,
            tracks: TrackOptions::DEFAULT,
        }
    }

    #[test]
    fn views_are_deterministic_and_noise_free_views_match_the_camera() {
        let clips = [clip()];
        let a = make_views(&clips, CameraKind::Pinhole, 2.0, 11);
        let b = make_views(&clips, CameraKind::Pinhole, 2.0, 11);
        assert_eq!(a[0].clicks, b[0].clicks);
        let clean = make_views(&clips, CameraKind::Pinhole, 0.0, 11);
        assert_eq!(clean[0].truth, a[0].truth, "the camera does not depend on the noise level");
        assert_ne!(clean[0].clicks, a[0].clicks);
    }

    #[test]
    fn oracle_is_exact_on_noise_free_orthographic_views_and_bounds_the_others() {
        // A frontal camera: the shoulder line is parallel to the image, so the largest feasible
        // scale (quantile 1) is the true one, and with true lengths one candidate is the truth.
        let c = clip();
        let camera = SyntheticCamera {
            rotation: crate::camera::rotation_yaw_pitch_roll(0.0, 0.0, 0.0),
            projection: crate::camera::Projection::Orthographic { scale: 300.0, centre: [0.0, 1.0, 0.0] },
        };
        let views = vec![View {
            label: c.label.clone(),
            camera: CameraKind::Orthographic,
            noise_px: 0.0,
            truth: c.frames.iter().map(|p| camera.truth(p)).collect(),
            clicks: c.frames.iter().map(|p| camera.project(p)).collect(),
            true_scales: vec![300.0; c.frames.len()],
            truth_in_scene: Vec::new(),
            up: [0.0, 1.0, 0.0],
        }];
        let mean = views[0].true_lengths();
        let oracle = evaluate(
            &views,
            Method::Oracle { smoothed: true },
            LengthSource::True,
            ScaleSource::Estimated,
            &mean,
            &Flat,
            &settings(),
        )
        .unwrap();
        assert!(oracle.mean_mpjpe_root() < 1e-3, "oracle {} mm", oracle.mean_mpjpe_root());
        for method in [Method::ZeroDepth, Method::Lift(Search::Single), Method::Lift(Search::Sequence)] {
            let s = evaluate(&views, method, LengthSource::True, ScaleSource::Estimated, &mean, &Flat, &settings())
                .unwrap();
            assert!(s.mean_mpjpe_root() >= oracle.mean_mpjpe_root() - 1e-9, "{method:?} beat the oracle");
        }
        let zero =
            evaluate(&views, Method::ZeroDepth, LengthSource::True, ScaleSource::Estimated, &mean, &Flat, &settings())
                .unwrap();
        // The true scale is the estimated one here (frontal camera, quantile 1): lift's pipeline and
        // its pieces driven by the harness must agree exactly.
        for search in [Search::Single, Search::Sequence] {
            let l = BoneLengths::new(mean).unwrap();
            let a = predict(&views[0], Method::Lift(search), &l, ScaleSource::Estimated, &Tilted, &settings()).unwrap();
            let b = predict(&views[0], Method::Lift(search), &l, ScaleSource::True, &Tilted, &settings()).unwrap();
            let gap = a.iter().zip(&b).map(|(p, q)| mpjpe_root(p, q)).fold(0.0, f64::max);
            assert!(gap < 1e-6, "{search:?}: {gap}");
        }
        assert_eq!(zero.signs.correct, 0, "flat poses have no depth sign");
        assert!(oracle.signs.accuracy() > 0.95);
    }

    #[test]
    fn external_predictions_of_the_truth_score_zero() {
        let views = make_views(&[clip(), clip()], CameraKind::Pinhole, 5.0, 3);
        let truth: Vec<Pose> = views.iter().flat_map(|v| v.truth.clone()).collect();
        let s = score_predictions(&views, &truth);
        assert_eq!(s.frames, truth.len());
        assert_eq!(s.mean_mpjpe_root(), 0.0);
        assert_eq!(s.signs.accuracy(), 1.0);
    }
}
