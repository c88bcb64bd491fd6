mod common;

use common::*;
use pointlight_lift::{Camera, FixedSigns, FrameCandidates, Points2, Projection, SignPattern, SIGN_PATTERNS};
use pointlight_skeleton::pose2d::DepthSign;
use pointlight_skeleton::{Endpoint, Joint, Pose, Segment};

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < tol)
}

/// Length of a 3D vector's image under orthographic projection at one pixel per metre.
fn planar(v: [f64; 3]) -> f64 {
    v[0].hypot(v[1])
}

fn true_config(pose: &Pose) -> SignPattern {
    SignPattern::from_signs(&Segment::ALL.map(|s| if pose.segment_vector(s)[2] >= 0.0 { 1 } else { -1 })).unwrap()
}

#[test]
fn orthographic_candidates_match_the_closed_form_and_contain_the_truth() {
    let lengths = lengths();
    let mut r = rng(1);
    for _ in 0..20 {
        let truth = random_pose(&mut r, &lengths).root_relative();
        let scale = 250.0;
        let clicks = project(&truth, scale, [320.0, 240.0]);
        let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
        let frame = FrameCandidates::new(&clicks, &projection, scale, &lengths);
        let config = true_config(&truth);
        let got = frame.pose(config);
        for j in Joint::ALL {
            assert!(close(got.joint(j), truth.joint(j), 1e-9), "{j:?}: {:?} vs {:?}", got.joint(j), truth.joint(j));
        }
        assert_eq!(frame.clamped(config), 0);
        // Every candidate: exact lengths, exact image, Δz sign as configured, Δz = ±sqrt(L² − (d/s)²).
        for index in (0..SIGN_PATTERNS).step_by(7) {
            let c = SignPattern::from_index(index);
            let pose = frame.camera_pose(c);
            assert!(pose.mid_hip()[2].abs() < 1e-12);
            let signs = c.signs();
            for s in Segment::ALL {
                let v = pose.segment_vector(s);
                // The clicks are the truth's orthographic image at `scale`.
                let d = planar(truth.segment_vector(s));
                let dz = f64::from(signs[s.index()]) * (lengths.get(s).powi(2) - d * d).sqrt();
                assert!((v[2] - dz).abs() < 1e-9, "{s:?}");
                assert!((pose.segment_length(s) - lengths.get(s)).abs() < 1e-9);
            }
            for j in Joint::ALL {
                let [x, y, _] = pose.joint(j);
                let p = clicks[j.index()];
                assert!((320.0 + x * scale - p[0]).abs() < 1e-9 && (240.0 - y * scale - p[1]).abs() < 1e-9);
            }
        }
    }
}

/// Brute force over all 2048 configurations: with signs fixed, every configuration is the pose
/// (and the clamps) of the one with those signs, through a pinhole too.
#[test]
fn fixed_signs_make_every_configuration_the_fixed_one() {
    let lengths = lengths();
    let truth = random_pose(&mut rng(5), &lengths).root_relative();
    // 150 px per metre of a 300 px-per-metre image: some segments clamp.
    let clicks = project(&truth, 300.0, [320.0, 240.0]);
    for (camera, scale) in [(Camera::Orthographic, 150.0), (Camera::Pinhole { focal: 1000.0 }, 300.0)] {
        let projection = Projection { camera, principal: [320.0, 240.0] };
        let free = FrameCandidates::new(&clicks, &projection, scale, &lengths);
        for fixing in [[Segment::Torso, Segment::RightShin], [Segment::Shoulders, Segment::LeftForearm]] {
            let mut signs = [None; pointlight_skeleton::SEGMENT_COUNT];
            signs[fixing[0].index()] = Some(DepthSign::Away);
            signs[fixing[1].index()] = Some(DepthSign::Towards);
            let fixed = FixedSigns::new(&signs);
            let mut held = free.clone();
            held.fix_signs(fixed);
            for index in 0..SIGN_PATTERNS {
                let c = SignPattern::from_index(index);
                assert_eq!(held.camera_pose(c), free.camera_pose(fixed.apply(c)), "{camera:?} {fixing:?} {index}");
                assert_eq!(held.clamped(c), free.clamped(fixed.apply(c)), "{camera:?} {fixing:?} {index}");
            }
        }
    }
}

#[test]
fn too_small_a_scale_clamps_segments_into_the_image_plane_at_their_length() {
    let lengths = lengths();
    let truth = random_pose(&mut rng(2), &lengths);
    let clicks = project(&truth, 300.0, [0.0, 0.0]);
    let projection = Projection { camera: Camera::Orthographic, principal: [0.0, 0.0] };
    let frame = FrameCandidates::new(&clicks, &projection, 100.0, &lengths);
    let c = SignPattern { upper: 0, lower: 0 };
    let too_long =
        Segment::ALL.iter().filter(|s| planar(truth.segment_vector(**s)) * 300.0 / 100.0 > lengths.get(**s)).count();
    assert!(too_long > 0);
    assert!(frame.clamped(c) > 0);
    let pose = frame.pose(c);
    for s in Segment::ALL {
        // Every segment keeps its length, clamped or not.
        assert!((pose.segment_length(s) - lengths.get(s)).abs() < 1e-12, "{s:?}");
    }
    // The torso starts at the mid-hip, on its ray: clamped, it lies in the image plane along the
    // image direction from the hips' midpoint to the shoulders'.
    let mid = |a: Joint, b: Joint| {
        [(clicks[a.index()][0] + clicks[b.index()][0]) / 2.0, (clicks[a.index()][1] + clicks[b.index()][1]) / 2.0]
    };
    let (hips, shoulders) = (mid(Joint::LeftHip, Joint::RightHip), mid(Joint::LeftShoulder, Joint::RightShoulder));
    let image = [shoulders[0] - hips[0], -(shoulders[1] - hips[1])];
    let torso = lengths.get(Segment::Torso);
    let n = (image[0] * image[0] + image[1] * image[1]).sqrt();
    assert!(n / 100.0 > torso, "the torso is clamped at this scale");
    let v = pose.segment_vector(Segment::Torso);
    assert!(v[2].abs() < 1e-12, "a clamped torso has no depth");
    assert!((v[0] - torso * image[0] / n).abs() < 1e-12 && (v[1] - torso * image[1] / n).abs() < 1e-12, "{v:?}");
}

/// Pinhole reference: put a known pose 4 m in front of the camera and project it.
#[test]
fn pinhole_candidates_lie_on_their_rays_at_bone_length_and_recover_the_truth() {
    let lengths = lengths();
    let focal = 1000.0;
    let depth = 4.0;
    let mut r = rng(3);
    for _ in 0..10 {
        let truth = random_pose(&mut r, &lengths).root_relative();
        let camera_point = |p: [f64; 3]| [p[0] + 0.3, p[1] - 0.1, p[2] - depth];
        let pixel = |p: [f64; 3]| [320.0 + focal * p[0] / -p[2], 240.0 - focal * p[1] / -p[2]];
        let clicks: Points2 = truth.points.map(|p| pixel(camera_point(p)));
        let projection = Projection { camera: Camera::Pinhole { focal }, principal: [320.0, 240.0] };
        let frame = FrameCandidates::new(&clicks, &projection, focal / depth, &lengths);
        // Near the tangent point "nearer the camera" and "Δz > 0" can disagree, so look for the
        // truth among all candidates. Approximations (mid-hip and mid-shoulder on their image
        // midpoints' rays, re-centred pairs) shift joints by millimetres.
        let mean_error = |c: SignPattern| {
            let got = frame.pose(c);
            let sum: f64 = Joint::ALL
                .iter()
                .map(|j| {
                    let (g, t) = (got.joint(*j), truth.joint(*j));
                    ((g[0] - t[0]).powi(2) + (g[1] - t[1]).powi(2) + (g[2] - t[2]).powi(2)).sqrt()
                })
                .sum();
            sum / 12.0
        };
        let best = (0..SIGN_PATTERNS).map(|i| mean_error(SignPattern::from_index(i))).fold(f64::INFINITY, f64::min);
        assert!(best < 0.02, "no candidate within 2 cm (mean per joint) of the truth: {best}");
        for index in (0..SIGN_PATTERNS).step_by(11) {
            let c = SignPattern::from_index(index);
            let pose = frame.camera_pose(c);
            assert!(pose.mid_hip()[2].abs() < 1e-12);
            for s in Segment::ALL {
                assert!((pose.segment_length(s) - lengths.get(s)).abs() < 1e-9, "{s:?}");
            }
            // Unclamped, limb joints lie exactly on their rays: they project back onto their clicks.
            // The mid-hip was placed at depth f/s = `depth`, and camera_pose moved it to z = 0.
            if frame.clamped(c) > 0 {
                continue;
            }
            for s in [Segment::LeftUpperArm, Segment::LeftForearm, Segment::RightShin, Segment::LeftThigh] {
                let (_, Endpoint::Joint(j)) = s.endpoints() else { unreachable!() };
                let [x, y, z] = pose.joint(j);
                let back = pixel([x, y, z - depth]);
                let click = clicks[j.index()];
                assert!((back[0] - click[0]).abs() < 1e-6 && (back[1] - click[1]).abs() < 1e-6, "{j:?} leaves its ray");
            }
        }
    }
}
