//! Missing joints: the prior's grid search (against a known mode and against brute force) and the
//! pipeline's handling of `null` points.

mod common;

use common::*;
use pointlight_lift::missing::{anchor, infer_missing, Fit, GRID_RADIUS_STEPS};
use pointlight_lift::{
    BoneLengths, Camera, FactoredPrior, FrameCandidates, FrameScores, Options, Points2, Projection, ScaleMode,
    ScaleOptions, ScaleSegments, Search,
};
use pointlight_maths::vec3::{dot, norm, scale, sub};
use pointlight_skeleton::pose2d;
use pointlight_skeleton::{Joint, Point3, Pose, Segment, JOINT_COUNT};

const CENTRE: [f64; 2] = [320.0, 240.0];
const SCALE: f64 = 300.0;

fn projection() -> Projection {
    Projection { camera: Camera::Orthographic, principal: CENTRE }
}

/// A prior whose only term peaks where one segment points along `target` (a unit vector), in the
/// factored term that reads that segment.
struct Direction {
    segment: Segment,
    target: Point3,
}

impl Direction {
    fn term(&self, pose: &Pose, reads: &[Segment]) -> f64 {
        if !reads.contains(&self.segment) {
            return 0.0;
        }
        let v = pose.segment_vector(self.segment);
        let d = sub(scale(v, 1.0 / norm(v)), self.target);
        -10.0 * dot(d, d)
    }
}

impl FactoredPrior for Direction {
    fn upper_term(&self, pose: &Pose) -> f64 {
        self.term(pose, &UPPER_SEGMENTS)
    }
    fn lower_term(&self, pose: &Pose) -> f64 {
        // The torso is read by the upper term.
        self.term(pose, &LOWER_SEGMENTS[1..])
    }
    fn coupling_term(&self, _: &Pose) -> f64 {
        0.0
    }
}

/// Unit vector.
fn unit(v: Point3) -> Point3 {
    scale(v, 1.0 / norm(v))
}

/// The pose lifted from `points` by the prior's best configuration.
fn lift(points: &Points2, lengths: &BoneLengths, prior: &impl FactoredPrior) -> Pose {
    let candidates = FrameCandidates::new(points, &projection(), SCALE, lengths);
    candidates.pose(FrameScores::new(prior, &candidates).best().0)
}

#[test]
fn grid_search_finds_the_direction_where_the_prior_peaks() {
    let lengths = lengths();
    // Each case: a joint hidden, the segment to its anchor, and the direction the prior wants
    // (clearly out of the image plane, where a grid step is a small change of direction).
    let cases = [
        (Joint::LeftWrist, [0.5, -0.6, 0.62]),
        (Joint::RightElbow, [0.3, -0.8, -0.5]),
        (Joint::LeftShoulder, [-0.8, 0.1, 0.6]),
        (Joint::RightHip, [-0.7, 0.0, 0.7]),
        (Joint::LeftKnee, [0.1, -0.8, 0.55]),
        (Joint::RightAnkle, [0.0, -0.7, -0.7]),
    ];
    for (seed, (joint, target)) in cases.into_iter().enumerate() {
        let (parent, segment) = anchor(joint);
        let target = unit(target);
        // The pose with the segment along the target; the joint's limb moves with it.
        let mut pose = random_pose(&mut rng(seed as u64), &lengths);
        let sign = if segment.endpoints().1 == pointlight_skeleton::Endpoint::Joint(joint) { 1.0 } else { -1.0 };
        let along = |from: Point3, length: f64| pointlight_maths::vec3::add(from, scale(target, sign * length));
        // Moves `joint` to `wanted`, and its limb with it.
        let move_chain = |pose: &mut Pose, joint: Joint, wanted: Point3| {
            let shift = sub(wanted, pose.joint(joint));
            for j in Joint::ALL.into_iter().filter(|j| {
                j.is_upper() == joint.is_upper() && j.index() % 2 == joint.index() % 2 && j.index() >= joint.index()
            }) {
                pose.points[j.index()] = pointlight_maths::vec3::add(pose.points[j.index()], shift);
            }
        };
        if matches!(segment, Segment::Shoulders | Segment::Hips) {
            // A pair turns about its midpoint, so that the torso keeps its length.
            let mid = scale(pointlight_maths::vec3::add(pose.joint(parent), pose.joint(joint)), 0.5);
            move_chain(&mut pose, joint, along(mid, lengths.get(segment) / 2.0));
            move_chain(&mut pose, parent, along(mid, -lengths.get(segment) / 2.0));
        } else {
            let wanted = along(pose.joint(parent), lengths.get(segment));
            move_chain(&mut pose, joint, wanted);
        }
        for s in Segment::ALL {
            assert!((pose.segment_length(s) - lengths.get(s)).abs() < 1e-12, "{s:?}");
        }
        let mut points = project(&pose, SCALE, CENTRE);
        let mut known = [true; JOINT_COUNT];
        known[joint.index()] = false;
        points[joint.index()] = [f64::NAN; 2];
        // Either way round, the segment's vector (end − start) is along the target.
        let prior = Direction { segment, target };
        let filled = infer_missing(&points, &known, &projection(), SCALE, &lengths, &prior).unwrap();
        let got = unit(lift(&filled, &lengths, &prior).segment_vector(segment));
        let angle = dot(got, target).clamp(-1.0, 1.0).acos().to_degrees();
        // A finest step is 1/36 of the disk's radius: about 1.6° in the image plane, more in depth.
        assert!(angle < 3.0, "{joint:?}: {angle:.2}° from the prior's mode");
    }
}

#[test]
fn coarse_to_fine_search_equals_brute_force_over_the_finest_grid() {
    let lengths = lengths();
    for seed in 0..3 {
        let prior = QuadraticPrior::random(seed);
        let mut points = random_clicks(&mut rng(50 + seed), &lengths, 1.0);
        let joint = Joint::LeftWrist;
        let mut known = [true; JOINT_COUNT];
        known[joint.index()] = false;
        points[joint.index()] = [f64::NAN; 2];
        let s = 1.2 * feasible_scale(&points, &known, &lengths);
        let searched = infer_missing(&points, &known, &projection(), s, &lengths, &prior).unwrap();
        // Every point of the finest lattice in the disk around the elbow, in the search's order of preference.
        let (parent, segment) = anchor(joint);
        let step = lengths.get(segment) * s / GRID_RADIUS_STEPS as f64;
        let centre = points[parent.index()];
        let mut best: Option<(Points2, Fit)> = None;
        for a in -GRID_RADIUS_STEPS..=GRID_RADIUS_STEPS {
            for b in -GRID_RADIUS_STEPS..=GRID_RADIUS_STEPS {
                if a * a + b * b > GRID_RADIUS_STEPS * GRID_RADIUS_STEPS {
                    continue;
                }
                let mut p = points;
                p[joint.index()] = [centre[0] + a as f64 * step, centre[1] + b as f64 * step];
                let fit = Fit::of(&p, &known, &projection(), s, &lengths, &prior);
                if best.as_ref().is_none_or(|(_, f)| fit.better_than(f)) {
                    best = Some((p, fit));
                }
            }
        }
        let (brute, fit) = best.unwrap();
        assert_eq!(fit.excess, 0.0, "inside its disk the forearm always fits");
        assert_eq!(searched[joint.index()], brute[joint.index()], "seed {seed}");
        assert_eq!(searched, brute, "only the missing joint moves");
    }
}

#[test]
fn several_missing_joints_improve_on_their_start_and_never_exceed_their_bones() {
    let lengths = lengths();
    let prior = trained_prior(3);
    let projection = projection();
    for seed in 0..3 {
        let mut points = random_clicks(&mut rng(70 + seed), &lengths, 1.0);
        let mut known = [true; JOINT_COUNT];
        for j in [Joint::LeftElbow, Joint::LeftWrist, Joint::RightKnee] {
            known[j.index()] = false;
            points[j.index()] = [f64::NAN; 2];
        }
        let s = 1.1 * feasible_scale(&points, &known, &lengths);
        let filled = infer_missing(&points, &known, &projection, s, &lengths, &prior).unwrap();
        let fit = Fit::of(&filled, &known, &projection, s, &lengths, &prior);
        // The start: every missing joint on its anchor.
        let mut start = points;
        for j in [Joint::LeftElbow, Joint::LeftWrist, Joint::RightKnee] {
            start[j.index()] = start[anchor(j).0.index()];
        }
        let start_fit = Fit::of(&start, &known, &projection, s, &lengths, &prior);
        assert!(
            fit.excess <= start_fit.excess && fit.log_prior >= start_fit.log_prior,
            "seed {seed}: {fit:?} vs {start_fit:?}"
        );
        for (j, p) in filled.iter().enumerate() {
            assert!(p.iter().all(|v| v.is_finite()));
            if known[j] {
                assert_eq!(*p, points[j]);
            }
        }
        assert_eq!(fit.excess, 0.0, "seed {seed}: the hidden chain fits its bones");
    }
}

/// Annotations of a random smooth walk, with the given points set to `null`.
fn document(frames: usize, hidden: impl Fn(usize, Joint) -> bool) -> (pose2d::Document, Vec<Points2>) {
    let lengths = lengths();
    let clicks = random_sequence(&mut rng(9), &lengths, frames);
    let frames = clicks
        .iter()
        .enumerate()
        .map(|(n, p)| {
            let mut f = pose2d::Frame::clicked(n as u64, p);
            for j in Joint::ALL {
                if hidden(n, j) {
                    f.points[j.index()] = None;
                }
            }
            f
        })
        .collect();
    (pose2d::Document { image_size: Some([640.0, 480.0]), fps: Some(30.0), frames }, clicks)
}

fn options(search: Search) -> Options {
    Options {
        scale: ScaleOptions { mode: ScaleMode::Sequence, quantile: 1.0, window: 1, segments: ScaleSegments::Rigid },
        smoothing: 0.0,
        search,
        ..Options::default()
    }
}

#[test]
fn null_joints_reconstruct_and_are_flagged_in_both_searches() {
    let prior = trained_prior(4);
    let hidden = |n: usize, j: Joint| {
        (j == Joint::LeftWrist && (5..9).contains(&n))
            || (j == Joint::RightKnee && n == 0)
            || (j == Joint::LeftHip && n == 12)
    };
    let (doc, _) = document(20, hidden);
    for search in [Search::Sequence, Search::Single] {
        let result = reconstruct(&doc, &prior, &lengths(), &options(search)).unwrap();
        for (n, f) in result.frames.iter().enumerate() {
            assert_eq!(f.inferred, Joint::ALL.map(|j| hidden(n, j)), "{search:?} frame {n}");
            assert!(f.chosen.pose.is_finite());
        }
        let pose3d = result.to_pose3d();
        assert_eq!(pose3d.frames[6].extra["inferred"], serde_json::json!(["left_wrist"]));
        assert!(!pose3d.frames[1].extra.contains_key("inferred"), "omitted when every joint was seen");
        let mut csv = Vec::new();
        result.write_csv(&mut csv).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        assert!(csv.starts_with("frame,joint,x_m,y_m,z_m,inferred,relabelled,contact\n"));
        assert!(csv.lines().any(|l| l.starts_with("12,left_hip,") && l.ends_with(",1,0,0")));
        assert!(csv.lines().any(|l| l.starts_with("11,left_hip,") && l.ends_with(",0,0,0")));
    }
}

#[test]
fn sequence_gaps_are_bridged_along_the_anchor_and_never_seen_joints_come_from_the_prior() {
    let prior = trained_prior(4);
    let lengths = lengths();
    // The left wrist is hidden in frames 5..9; the right ankle in every frame.
    let hidden = |n: usize, j: Joint| (j == Joint::LeftWrist && (5..9).contains(&n)) || j == Joint::RightAnkle;
    let (doc, clicks) = document(16, hidden);
    let options = options(Search::Sequence);
    let result = reconstruct(&doc, &prior, &lengths, &options).unwrap();
    let s = result.frames[0].scale;
    // Orthographic output x, y are the clicks' offsets from the image centre over the scale.
    let image = |p: Point3| [CENTRE[0] + p[0] * s, CENTRE[1] - p[1] * s];
    let (w, e) = (Joint::LeftWrist.index(), Joint::LeftElbow.index());
    for n in 5..9 {
        // The wrist's offset from its elbow, interpolated, on the elbow's click.
        let t = (n - 4) as f64 / 5.0;
        let offset = |m: usize| [0, 1].map(|k| clicks[m][w][k] - clicks[m][e][k]);
        let (a, b) = (offset(4), offset(9));
        let expected = [0, 1].map(|k| clicks[n][e][k] + a[k] + t * (b[k] - a[k]));
        let got = image(result.frames[n].chosen.pose.points[w]);
        assert!(
            (got[0] - expected[0]).abs() < 1e-9 && (got[1] - expected[1]).abs() < 1e-9,
            "frame {n}: {got:?} vs {expected:?}"
        );
    }
    let a = Joint::RightAnkle.index();
    for (n, f) in result.frames.iter().enumerate() {
        // The frame as the pipeline lifts it: the wrist bridged, the ankle left to the prior.
        let mut points = clicks[n];
        points[w] = image(f.chosen.pose.points[w]);
        let mut known = [true; JOINT_COUNT];
        known[a] = false;
        points[a] = [f64::NAN; 2];
        let inferred = infer_missing(&points, &known, &projection(), s, &lengths, &prior).unwrap();
        let got = image(f.chosen.pose.points[a]);
        assert!((got[0] - inferred[a][0]).abs() < 1e-9 && (got[1] - inferred[a][1]).abs() < 1e-9, "frame {n}");
    }
}

#[test]
fn frames_that_know_too_little_are_errors_naming_the_frame() {
    let prior = trained_prior(4);
    // Both hips hidden in frame 3: single-frame search has no anchor for them.
    let hips = |n: usize, j: Joint| n == 3 && matches!(j, Joint::LeftHip | Joint::RightHip);
    let (doc, _) = document(6, hips);
    let e = reconstruct(&doc, &prior, &lengths(), &options(Search::Single)).unwrap_err();
    assert_eq!(e.frame, Some(3));
    assert!(e.message.contains("a shoulder and a hip"), "{}", e.message);
    // In a sequence they are bridged from frames 2 and 4.
    assert!(reconstruct(&doc, &prior, &lengths(), &options(Search::Sequence)).is_ok());
    // Seven joints hidden: five known is below the minimum, in either search.
    let arms_and_ankle = |n: usize, j: Joint| {
        n == 0 && (j.index() < 6 && j != Joint::LeftShoulder || j == Joint::LeftAnkle || j == Joint::RightAnkle)
    };
    let (doc, _) = document(1, arms_and_ankle);
    for search in [Search::Single, Search::Sequence] {
        let e = reconstruct(&doc, &prior, &lengths(), &options(search)).unwrap_err();
        assert!(e.message.contains("only 5 of 12 joints"), "{}", e.message);
        assert_eq!(e.frame, Some(0));
    }
}
