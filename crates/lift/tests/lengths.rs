//! Lengths not given: the expected depth of a roughly known length (against numerical
//! integration), and the refinement of measured lengths with the signs (on a clip whose limbs swing
//! through the image plane, the true lengths make the true path cheapest).

mod common;

use common::*;
use pointlight_lift::{
    cost_at_lengths, expected_half_chord, refine_lengths, BoneLengths, Camera, FactoredPrior, LiftedPath,
    MeasuredLengths, Options, Points2, Projection, ScaleMode, ScaleOptions, SignPattern,
};
use pointlight_skeleton::{Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};

#[test]
fn expected_half_chord_matches_numerical_integration() {
    let r = 0.3;
    for spread in [0.01, 0.03, 0.05, 0.1] {
        let sigma = spread * r;
        for k in 0..=26 {
            let h = r * k as f64 * 0.05;
            // Trapezoid rule over ±8 σ of the normal density.
            let n = 200_000;
            let step = 16.0 / n as f64;
            let reference: f64 = (0..=n)
                .map(|i| {
                    let z = -8.0 + i as f64 * step;
                    let w = if i == 0 || i == n { 0.5 } else { 1.0 };
                    let density = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
                    w * step * density * (r * r - (h + sigma * z).powi(2)).max(0.0).sqrt()
                })
                .sum();
            let got = expected_half_chord(r, h, sigma);
            // Five nodes integrate the kink where the ray grazes the sphere only roughly: within
            // 15 % of the half-chord that an error of σ makes there, sqrt(2 r σ); elsewhere closely.
            let grazing = (h - r).abs() < 4.0 * sigma;
            let tolerance = if grazing { 0.15 * (2.0 * r * sigma).sqrt() } else { 2e-3 * r };
            assert!((got - reference).abs() < tolerance, "h {h:.3}, σ {sigma:.4}: {got:.5} against {reference:.5}");
        }
        // Far inside the sphere it is the plain half-chord, up to its curvature.
        let plain = (r * r - (0.3 * r).powi(2)).sqrt();
        assert!((expected_half_chord(r, 0.3 * r, sigma) - plain).abs() < 0.01 * r);
    }
    assert!((expected_half_chord(r, 0.5 * r, 0.0) - (r * r - 0.25 * r * r).sqrt()).abs() < 1e-12);
}

// A prior with no opinion: the path's cost is its travel and the overshoot alone.
use pointlight_lift::UniformPrior as Flat;

/// A clip seen whole through an orthographic camera (principal point 320, 240), every frame
/// following the one before, with the configurations chosen: what the refinement reads.
struct SeenClip {
    points: Vec<Points2>,
    configs: Vec<SignPattern>,
    seen: Vec<[bool; JOINT_COUNT]>,
    numbers: Vec<u64>,
    follows: Vec<bool>,
    projection: Projection,
}

impl SeenClip {
    fn new(points: Vec<Points2>, configs: Vec<SignPattern>) -> SeenClip {
        let frames = points.len();
        SeenClip {
            points,
            configs,
            seen: vec![[true; JOINT_COUNT]; frames],
            numbers: (0..frames as u64).collect(),
            follows: (0..frames).map(|n| n > 0).collect(),
            projection: Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] },
        }
    }

    fn path(&self) -> LiftedPath<'_> {
        LiftedPath {
            follows: &self.follows,
            points: &self.points,
            seen: &self.seen,
            numbers: &self.numbers,
            projection: &self.projection,
            configs: &self.configs,
        }
    }
}

/// The library's options with one scale for the whole clip, at its largest bound.
fn one_scale() -> Options {
    Options {
        scale: ScaleOptions { mode: ScaleMode::Sequence, quantile: 1.0, ..ScaleOptions::default() },
        ..Options::default()
    }
}

/// Poses whose limbs swing through the image plane (about the camera's x axis, each with its own
/// phase), the lengths kept exactly, seen orthographically at 300 px/m; with their true signs.
fn swinging(lengths: &BoneLengths, frames: usize) -> (Vec<Points2>, Vec<SignPattern>) {
    let base = random_pose(&mut rng(7), lengths);
    let mut points = Vec::new();
    let mut configs = Vec::new();
    for f in 0..frames {
        let mut pose = base;
        for (k, (parent, child, segment)) in Segment::LIMB_CHAINS.into_iter().enumerate() {
            // Straight down, turned towards or away from the camera by up to 50°.
            let angle = 0.9 * (0.11 * f as f64 + k as f64).sin();
            let l = lengths.get(segment);
            let [x, y, z] = pose.joint(parent);
            pose.points[child.index()] = [x + 0.1 * l * (k as f64).cos(), y - l * angle.cos(), z + l * angle.sin()];
            // Keep the length exact after the sideways lean.
            let v = pose.segment_vector(segment);
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            pose.points[child.index()] = [x + v[0] * l / n, y + v[1] * l / n, z + v[2] * l / n];
        }
        for s in Segment::ALL {
            assert!((pose.segment_length(s) - lengths.get(s)).abs() < 1e-12);
        }
        let signs: [i8; SEGMENT_COUNT] = Segment::ALL.map(|s| if pose.segment_vector(s)[2] >= 0.0 { 1 } else { -1 });
        configs.push(SignPattern::from_signs(&signs).unwrap());
        points.push(project(&pose, 300.0, [320.0, 240.0]));
    }
    (points, configs)
}

#[test]
fn the_true_lengths_make_the_true_path_cheapest_and_refinement_finds_them() {
    let truth = lengths();
    let frames = 120;
    let (points, configs) = swinging(&truth, frames);
    let clip = SeenClip::new(points, configs);
    let path = clip.path();
    // One scale for the clip, at the largest bound: the true 300 px/m, where a limb is side-on.
    let options = one_scale();
    let height = truth.implied_height();
    let cost = |lengths: &BoneLengths| cost_at_lengths(&path, &Flat, (lengths, 0.0), &options).unwrap();
    let at_truth = cost(&truth);
    let with = |segments: &[Segment], factor: f64| {
        let mut l = truth;
        segments.iter().for_each(|s| l.0[s.index()] *= factor);
        l.scaled_to_height(height).unwrap()
    };
    for group in [[Segment::LeftForearm, Segment::RightForearm], [Segment::LeftThigh, Segment::RightThigh]] {
        for factor in [0.97, 1.03] {
            let off = cost(&with(&group, factor));
            assert!(off > at_truth, "{:?} × {factor}: {off} against {at_truth} at the truth", group[0]);
        }
    }
    // Starting 3 % off on the forearms, the search comes back to the truth at the same height.
    let start = with(&[Segment::LeftForearm, Segment::RightForearm], 1.03);
    // Only the swinging limbs are measured: the rigid torso, shoulders and hips keep their shares.
    let limbs = Segment::ALL.map(|s| !matches!(s, Segment::Torso | Segment::Shoulders | Segment::Hips));
    let raised = [false; SEGMENT_COUNT];
    let measured =
        MeasuredLengths { lengths: start, measured: limbs, raised, unmeasured_from_prior: false, proportions: truth };
    let refined = refine_lengths(&path, &Flat, &measured, 0.0, &options).unwrap();
    assert!((refined.implied_height() - height).abs() < 1e-9);
    assert!(cost(&refined) < cost(&start));
    let error = refined.get(Segment::LeftForearm) / truth.get(Segment::LeftForearm) - 1.0;
    assert!(error.abs() < 0.01, "forearm {:+.2} % off after refinement", 100.0 * error);
    // A segment the clip never measured keeps its share.
    let mut unmeasured = measured;
    unmeasured.measured[Segment::LeftForearm.index()] = false;
    let kept = refine_lengths(&path, &Flat, &unmeasured, 0.0, &options).unwrap();
    let share = |l: &BoneLengths| l.get(Segment::LeftForearm) / l.get(Segment::RightForearm);
    assert!((share(&kept) - share(&start)).abs() < 1e-12);
}

/// Without lengths, short clips (every frame scored by the refinement) and long ones (sampled runs
/// solved alone) are lifted with the estimated lengths exactly, in every frame.
#[test]
fn clips_lifted_without_lengths_keep_the_estimated_lengths_exactly() {
    let prior = trained_prior(3);
    let start = lengths();
    for frames in [40, 3 * pointlight_lift::REFINE_FRAMES] {
        let clicks = random_sequence(&mut rng(frames as u64), &start, frames);
        let doc = pointlight_skeleton::pose2d::Document {
            image_size: Some([640.0, 480.0]),
            fps: Some(30.0),
            frames: clicks
                .iter()
                .enumerate()
                .map(|(i, p)| pointlight_skeleton::pose2d::Frame::clicked(i as u64, p))
                .collect(),
        };
        let (result, measured) =
            reconstruct_measuring_lengths(&doc, &prior, &start, &Options::default(), (1.7, 1)).unwrap();
        assert_eq!(result.frames.len(), frames);
        assert!((measured.lengths.implied_height() - 1.7).abs() < 1e-9);
        for f in &result.frames {
            for s in Segment::ALL {
                let error = f.chosen.pose.segment_length(s) - measured.lengths.get(s);
                assert!(error.abs() < 1e-9, "{frames} frames, frame {}: {} off by {error:e}", f.frame, s.name());
            }
        }
    }
}

/// A prior that knows how far the shoulder and hip lines turn out of the image plane: each term
/// peaks where the line's depth extent is the given share of its length.
struct Facing {
    shoulders: f64,
    hips: f64,
}

fn depth_share(pose: &Pose, segment: Segment) -> f64 {
    pose.segment_vector(segment)[2].abs() / pose.segment_length(segment)
}

impl FactoredPrior for Facing {
    fn upper_term(&self, pose: &Pose) -> f64 {
        -100.0 * (depth_share(pose, Segment::Shoulders) - self.shoulders).powi(2)
    }
    fn lower_term(&self, pose: &Pose) -> f64 {
        -100.0 * (depth_share(pose, Segment::Hips) - self.hips).powi(2)
    }
    fn coupling_term(&self, _: &Pose) -> f64 {
        0.0
    }
}

#[test]
fn widths_measured_far_short_by_a_person_never_facing_the_camera_are_searched_back() {
    let truth = lengths();
    let frames = 60;
    // The swinging figure turned 40° about the vertical: its shoulders and hips never show their
    // full width, so the clip measures them about a quarter short (cos 40° = 0.77).
    let (turn_cos, turn_sin) = (40f64.to_radians().cos(), 40f64.to_radians().sin());
    use pointlight_skeleton::Joint::{LeftHip, LeftShoulder, RightHip, RightShoulder};
    let mut base = random_pose(&mut rng(7), &truth);
    // Shoulders and hips square to the image plane before the turn.
    for (left, right, segment, [x, y, z]) in [
        (LeftShoulder, RightShoulder, Segment::Shoulders, base.mid_shoulder()),
        (LeftHip, RightHip, Segment::Hips, base.mid_hip()),
    ] {
        let half = truth.get(segment) / 2.0;
        base.points[left.index()] = [x - half, y, z];
        base.points[right.index()] = [x + half, y, z];
    }
    let (mut points, mut configs, mut first) = (Vec::new(), Vec::new(), None);
    for f in 0..frames {
        let mut pose = base;
        for (k, (parent, child, segment)) in Segment::LIMB_CHAINS.into_iter().enumerate() {
            let angle = 0.9 * (0.11 * f as f64 + k as f64).sin();
            let (l, [x, y, z]) = (truth.get(segment), pose.joint(parent));
            pose.points[child.index()] = [x, y - l * angle.cos(), z + l * angle.sin()];
        }
        let turned =
            Pose::new(pose.points.map(|[x, y, z]| [turn_cos * x + turn_sin * z, y, -turn_sin * x + turn_cos * z]));
        let signs: [i8; SEGMENT_COUNT] = Segment::ALL.map(|s| if turned.segment_vector(s)[2] >= 0.0 { 1 } else { -1 });
        configs.push(SignPattern::from_signs(&signs).unwrap());
        points.push(project(&turned, 300.0, [320.0, 240.0]));
        first.get_or_insert(turned);
    }
    let first = first.unwrap();
    let prior = Facing { shoulders: depth_share(&first, Segment::Shoulders), hips: depth_share(&first, Segment::Hips) };
    // Both widths start a fifth short (just above their image lengths, so nothing overshoots).
    let mut start = truth;
    for s in [Segment::Shoulders, Segment::Hips] {
        start.0[s.index()] *= 0.8;
        let (a, b) = if s == Segment::Shoulders { (LeftShoulder, RightShoulder) } else { (LeftHip, RightHip) };
        let width = |p: &Points2| (p[a.index()][0] - p[b.index()][0]).hypot(p[a.index()][1] - p[b.index()][1]);
        let image = points.iter().map(|p| width(p) / 300.0).fold(0.0, f64::max);
        assert!(image < start.get(s), "{}: {image} against {}", s.name(), start.get(s));
    }
    let start = start.scaled_to_height(truth.implied_height()).unwrap();
    let (measured, raised) = ([true; SEGMENT_COUNT], [false; SEGMENT_COUNT]);
    let measured =
        MeasuredLengths { lengths: start, measured, raised, unmeasured_from_prior: false, proportions: truth };
    let clip = SeenClip::new(points, configs);
    let refined = refine_lengths(&clip.path(), &prior, &measured, 0.0, &one_scale()).unwrap();
    for s in [Segment::Shoulders, Segment::Hips] {
        // Width against the arms' length: the height's normalisation moves every length a little.
        let ratio = |l: &BoneLengths| l.get(s) / l.get(Segment::LeftUpperArm);
        let error = ratio(&refined) / ratio(&truth) - 1.0;
        assert!(error.abs() < 0.03, "{}: {:+.1} % off after refinement", s.name(), 100.0 * error);
    }
    // Proportions a fifth narrower than the truth bound the search: the widths grow from the
    // measure but stop a tenth past the proportions, against the torso, short of the truth.
    let mut narrow = truth;
    [Segment::Shoulders, Segment::Hips].iter().for_each(|s| narrow.0[s.index()] *= 0.8);
    let bounded = MeasuredLengths { proportions: narrow, ..measured };
    let refined = refine_lengths(&clip.path(), &prior, &bounded, 0.0, &one_scale()).unwrap();
    for s in [Segment::Shoulders, Segment::Hips] {
        let to_torso = |l: &BoneLengths| l.get(s) / l.get(Segment::Torso);
        let share = to_torso(&refined) / to_torso(&narrow);
        assert!(share > 1.03 && share <= 1.1 + 1e-9, "{}: {share:.3} of the proportions' width", s.name());
    }
}
