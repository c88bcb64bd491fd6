mod synthetic;

use pointlight_bvh_export::rotation::{apply, from_euler_zxy, mul};
use pointlight_bvh_export::{export_bvh, solve, Grounding, Placement, Units, RIG, RIG_JOINT_COUNT};
use pointlight_maths::vec3::dot;
use pointlight_skeleton::{Endpoint, Joint, Segment};
use std::path::Path;

#[test]
fn forward_kinematics_reproduces_constant_length_motion() {
    let sequence = synthetic::sequence(6.0, 30.0);
    let animation = solve(&sequence).unwrap();
    let residual = animation.residual(&sequence);
    assert!(residual.max < 1e-9, "{residual:?}");
    let l = &synthetic::LENGTHS;
    let rest = &animation.rest;
    assert!((rest.lengths[Segment::LeftShin.index()] - l.shin).abs() < 1e-12);
    assert!((rest.lengths[Segment::Torso.index()] - l.torso).abs() < 1e-12);
}

#[test]
fn euler_angles_are_continuous_and_hinges_never_flip() {
    let fps = 60.0;
    let sequence = synthetic::sequence(6.0, fps);
    let animation = solve(&sequence).unwrap();
    for f in 1..animation.frame_count() {
        let (before, after) = (animation.frame_rotations(f - 1), animation.frame_rotations(f));
        for (j, (a, b)) in before.iter().zip(after).enumerate() {
            for k in 0..3 {
                // The figure turns at 1.3 rad/s and swings at a few rad/s: 0.2 rad a frame is generous.
                assert!((a[k] - b[k]).abs() < 0.2, "{} angle {k} jumps at frame {f}: {a:?} -> {b:?}", RIG[j].name);
            }
        }
    }
    // Each limb's world hinge axis (the rest hinge carried by the upper segment) turns smoothly,
    // including where the elbows and knees pass through straight.
    let limbs = [(1, [1.0, 0.0, 0.0]), (4, [1.0, 0.0, 0.0]), (9, [0.0, -1.0, 0.0]), (12, [0.0, 1.0, 0.0])];
    let mut previous = vec![[0.0; 3]; limbs.len()];
    for f in 0..animation.frame_count() {
        let global = global_rotations(animation.frame_rotations(f));
        for (i, (joint, rest_hinge)) in limbs.iter().enumerate() {
            let axis = apply(&global[*joint], *rest_hinge);
            if f > 0 {
                assert!(dot(axis, previous[i]) > 0.95, "hinge of {} turns too fast at frame {f}", RIG[*joint].name);
            }
            previous[i] = axis;
        }
    }
}

#[test]
fn a_bent_elbow_is_a_pure_hinge_about_its_rest_axis() {
    let sequence = synthetic::sequence(2.0, 30.0);
    let animation = solve(&sequence).unwrap();
    let elbow = RIG.iter().position(|j| j.name == "left_elbow").unwrap();
    let rest_hinge = [0.0, -1.0, 0.0];
    let mut bent_frames = 0;
    for (f, pose) in sequence.frames.iter().enumerate() {
        let upper = pose.segment_vector(Segment::LeftUpperArm);
        let lower = pose.segment_vector(Segment::LeftForearm);
        let cos = dot(upper, lower)
            / (pose.segment_length(Segment::LeftUpperArm) * pose.segment_length(Segment::LeftForearm));
        if cos > 0.9 {
            continue; // near straight, the hinge axis is blended with the previous frame's
        }
        bent_frames += 1;
        let local = from_euler_zxy(animation.frame_rotations(f)[elbow]);
        let moved = apply(&local, rest_hinge);
        assert!(dot(moved, rest_hinge) > 1.0 - 1e-9, "frame {f}: the elbow twists: {moved:?}");
    }
    assert!(bent_frames > 10);
}

fn global_rotations(angles: &[[f64; 3]]) -> Vec<[[f64; 3]; 3]> {
    let mut global: Vec<[[f64; 3]; 3]> = Vec::with_capacity(RIG_JOINT_COUNT);
    for (j, joint) in RIG.iter().enumerate() {
        let local = from_euler_zxy(angles[j]);
        global.push(match joint.parent {
            Some(p) => mul(&global[p], &local),
            None => local,
        });
    }
    global
}

/// Writes the file, reads it back through the project's BVH reader, and compares every tracked
/// joint's position with the input (grounded when the export grounds it).
fn round_trip(units: Units, placement: Placement) -> f64 {
    let input = synthetic::sequence(3.0, 30.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("walk.bvh");
    let exported = export_bvh(&input, &path, units, placement).unwrap();
    assert!(exported.residual.max < 1e-9);
    let sequence = match placement {
        Placement::Grounded => Grounding::of(&input).grounded(&input),
        Placement::OnFloor(floor) => Grounding::on_floor(&input, &floor).grounded(&input),
        Placement::AsGiven => input,
    };
    assert_eq!(exported.grounding.is_some(), placement != Placement::AsGiven);
    let text = std::fs::read_to_string(&path).unwrap();
    let tracks = pointlight_mocap::bvh::read_bvh(&text, &path).unwrap();
    assert_eq!(tracks.frame_count(), sequence.frames.len());
    assert!((tracks.fps - 30.0).abs() < 1e-6, "fps {}", tracks.fps);
    let per_metre = units.per_metre();
    let mut worst: f64 = 0.0;
    for rig_joint in RIG.iter() {
        let Endpoint::Joint(joint) = rig_joint.at else { continue };
        let column = tracks.names.iter().position(|n| n == rig_joint.name).unwrap();
        for (f, pose) in sequence.frames.iter().enumerate() {
            let read = tracks.position(f, column);
            let expected = pose.joint(joint);
            let d = (0..3).map(|k| (read[k] / per_metre - expected[k]).powi(2)).sum::<f64>().sqrt();
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn round_trip_through_the_bvh_reader_in_centimetres_and_metres() {
    for units in [Units::Centimetres, Units::Metres] {
        let up = pointlight_maths::vec3::unit([0.1, 0.99, -0.1]);
        let tilted = Placement::OnFloor(pointlight_skeleton::pose3d::Floor { up, height: -0.8 });
        for placement in [Placement::Grounded, tilted, Placement::AsGiven] {
            let worst = round_trip(units, placement);
            assert!(worst < 1e-3, "{units:?}, {placement:?}: {worst} m");
        }
    }
}

#[test]
fn header_declares_the_conventional_channels_and_frame_time() {
    let sequence = synthetic::sequence(0.5, 25.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.bvh");
    export_bvh(&sequence, &path, Units::Centimetres, Placement::Grounded).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("HIERARCHY\nROOT hips\n{\n\tOFFSET 0.000000 0.000000 0.000000\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"));
    assert_eq!(text.matches("CHANNELS 3 Zrotation Xrotation Yrotation").count(), RIG_JOINT_COUNT - 1);
    assert_eq!(text.matches("End Site").count(), 4);
    assert!(text.contains("Frames: 12\nFrame Time: 0.040000000\n"));
    // Offsets in centimetres: the left knee hangs one thigh length (43 cm) below the hip.
    assert!(text.contains("JOINT left_knee\n\t\t{\n\t\t\tOFFSET 0.000000 -43.000000 0.000000"));
    let first_frame = text.lines().skip_while(|l| !l.starts_with("Frame Time")).nth(1).unwrap();
    assert_eq!(first_frame.split_whitespace().count(), 6 + 3 * (RIG_JOINT_COUNT - 1));
}

#[test]
fn degenerate_poses_and_empty_sequences_are_errors() {
    let mut sequence = synthetic::sequence(0.5, 30.0);
    let p = sequence.frames[4].joint(Joint::LeftKnee);
    sequence.frames[4].points[Joint::LeftAnkle.index()] = p;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.bvh");
    let e = export_bvh(&sequence, &path, Units::Metres, Placement::Grounded).unwrap_err().to_string();
    assert!(e.contains("frame index 4") && e.contains("left_shin has zero length"), "{e}");
    assert!(!path.exists(), "no partial file");
    sequence.frames.clear();
    assert!(export_bvh(&sequence, &path, Units::Metres, Placement::Grounded).is_err());
    let unwritable = Path::new("/nonexistent-dir/x.bvh");
    let e = export_bvh(&synthetic::sequence(0.2, 30.0), unwritable, Units::Metres, Placement::Grounded)
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent-dir/x.bvh"), "{e}");
}

#[test]
fn a_longer_bone_in_one_frame_only_moves_the_joints_below_it() {
    let mut sequence = synthetic::sequence(1.0, 30.0);
    // Frame 7's left upper arm is 5 mm longer than the rest pose's: elbow and wrist shift with it.
    let pose = &mut sequence.frames[7];
    let (shoulder, elbow) = (pose.joint(Joint::LeftShoulder), pose.joint(Joint::LeftElbow));
    let shift: Vec<f64> = (0..3).map(|k| (elbow[k] - shoulder[k]) / synthetic::LENGTHS.upper_arm * 0.005).collect();
    for joint in [Joint::LeftElbow, Joint::LeftWrist] {
        for (coordinate, delta) in pose.points[joint.index()].iter_mut().zip(&shift) {
            *coordinate += delta;
        }
    }
    let animation = solve(&sequence).unwrap();
    let residual = animation.residual(&sequence);
    assert_eq!(residual.worst_frame, 7);
    for joint in Joint::ALL {
        let e = residual.per_joint_max[joint.index()];
        match joint {
            Joint::LeftElbow | Joint::LeftWrist => assert!((e - 0.005).abs() < 1e-3, "{}: {e}", joint.name()),
            _ => assert!(e < 1e-9, "{} moved by {e}", joint.name()),
        }
    }
}
