//! Grounding against closed forms: a body built standing on y = 0, upright and facing +z, then
//! leaned 7.9°, turned and moved, is brought back exactly, by one rigid motion.

use pointlight_bvh_export::ground::{facing_direction, trunk_direction};
use pointlight_bvh_export::rotation::{apply, mul, Mat3};
use pointlight_bvh_export::Grounding;
use pointlight_maths::mat3::axis_rotation;
use pointlight_maths::vec3::{add, dot, norm, sub};
use pointlight_skeleton::{Joint, Point3, Pose, Sequence, JOINT_COUNT};

const LEAN_DEGREES: f64 = 7.9;

fn angle_degrees(a: Point3, b: Point3) -> f64 {
    (dot(a, b) / (norm(a) * norm(b))).clamp(-1.0, 1.0).acos().to_degrees()
}

/// A body in its own frame (x its left, y up, z forward), mid-hip over the origin: knees bent
/// forward, elbows bent forward, one leg swinging by `swing` radians, lifted `up` metres.
fn body(swing: f64, up: f64) -> Pose {
    let mut p = [[0.0; 3]; JOINT_COUNT];
    let hip_y = 0.93 + up;
    for (sign, hip, knee, ankle, shoulder, elbow, wrist) in [
        (
            1.0,
            Joint::LeftHip,
            Joint::LeftKnee,
            Joint::LeftAnkle,
            Joint::LeftShoulder,
            Joint::LeftElbow,
            Joint::LeftWrist,
        ),
        (
            -1.0,
            Joint::RightHip,
            Joint::RightKnee,
            Joint::RightAnkle,
            Joint::RightShoulder,
            Joint::RightElbow,
            Joint::RightWrist,
        ),
    ] {
        let s = if sign > 0.0 { swing } else { -0.5 * swing };
        p[hip.index()] = [sign * 0.11, hip_y, 0.0];
        p[knee.index()] = [sign * 0.12, hip_y - 0.44 * s.cos(), 0.05 + 0.44 * s.sin()];
        p[ankle.index()] = add(p[knee.index()], [0.0, -0.42, -0.06]);
        p[shoulder.index()] = [sign * 0.18, hip_y + 0.5, 0.0];
        p[elbow.index()] = add(p[shoulder.index()], [sign * 0.03, -0.28, 0.02]);
        p[wrist.index()] = add(p[elbow.index()], [0.0, -0.1, 0.24]);
    }
    Pose::new(p)
}

/// The body walking forward with a jump in the middle: upright, facing +z, its lowest ankle on
/// y = 0, its first mid-hip over the origin.
fn standing_clip() -> Sequence {
    let frames: Vec<Pose> = (0..24)
        .map(|i| {
            let t = i as f64 / 24.0;
            let up = if (10..14).contains(&i) { 0.25 } else { 0.0 };
            let pose = body((6.0 * t).sin() * 0.5, up);
            Pose::new(pose.points.map(|q| add(q, [0.02 * (9.0 * t).sin(), 0.0, 1.2 * t])))
        })
        .collect();
    let lowest = frames
        .iter()
        .flat_map(|f| [f.joint(Joint::LeftAnkle)[1], f.joint(Joint::RightAnkle)[1]])
        .fold(f64::INFINITY, f64::min);
    let start = frames[0].mid_hip();
    let frames = frames.iter().map(|f| Pose::new(f.points.map(|q| sub(q, [start[0], lowest, start[2]])))).collect();
    Sequence { fps: 30.0, frames }
}

/// Leaned 7.9° about x after a turn of 1.1 rad about y, then moved away.
fn in_camera(clip: &Sequence) -> (Sequence, Mat3) {
    let rotation = mul(&axis_rotation(0, LEAN_DEGREES.to_radians()), &axis_rotation(1, 1.1));
    let frames =
        clip.frames.iter().map(|f| Pose::new(f.points.map(|q| add(apply(&rotation, q), [0.4, -0.95, 3.1])))).collect();
    (Sequence { fps: clip.fps, frames }, rotation)
}

#[test]
fn the_facing_direction_of_a_body_with_its_left_along_x_is_z_where_its_knees_point() {
    let pose = body(0.3, 0.0);
    let facing = facing_direction(&pose).unwrap();
    assert!(angle_degrees(facing, [0.0, 0.0, 1.0]) < 1e-12, "{facing:?}");
    assert!(angle_degrees(trunk_direction(&pose).unwrap(), [0.0, 1.0, 0.0]) < 1e-12);
    // The knees bend forward: each knee is ahead of its hip-ankle line, along the facing.
    for (hip, knee, ankle) in
        [(Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle), (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle)]
    {
        let (h, k, a) = (pose.joint(hip), pose.joint(knee), pose.joint(ankle));
        let on_line =
            add(h, pointlight_maths::vec3::scale(sub(a, h), dot(sub(k, h), sub(a, h)) / dot(sub(a, h), sub(a, h))));
        assert!(dot(sub(k, on_line), facing) > 0.0);
    }
    // Turned to face +x, it faces +x.
    let turned = Pose::new(pose.points.map(|q| apply(&axis_rotation(1, std::f64::consts::FRAC_PI_2), q)));
    assert!(angle_degrees(facing_direction(&turned).unwrap(), [1.0, 0.0, 0.0]) < 1e-12);
}

#[test]
fn a_leaning_clip_is_stood_upright_on_the_floor_facing_z_by_one_rigid_motion() {
    let truth = standing_clip();
    let (camera, rotation) = in_camera(&truth);
    let mean_trunk = camera.frames.iter().map(|f| trunk_direction(f).unwrap()).fold([0.0; 3], add);
    assert!((angle_degrees(mean_trunk, [0.0, 1.0, 0.0]) - LEAN_DEGREES).abs() < 1e-9);

    let grounding = Grounding::of(&camera);
    assert!((grounding.lean_degrees - LEAN_DEGREES).abs() < 1e-9, "{}", grounding.lean_degrees);
    // The rotation undoes the one applied: its inverse is its transpose.
    let undone = mul(&grounding.rotation, &rotation);
    for (r, row) in undone.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            assert!((v - if r == c { 1.0 } else { 0.0 }).abs() < 1e-12, "{undone:?}");
        }
    }
    let grounded = grounding.grounded(&camera);
    assert_eq!(grounded.fps, camera.fps);
    let mean_trunk = grounded.frames.iter().map(|f| trunk_direction(f).unwrap()).fold([0.0; 3], add);
    assert!(angle_degrees(mean_trunk, [0.0, 1.0, 0.0]) < 0.01);
    let mean_facing = grounded.frames.iter().map(|f| facing_direction(f).unwrap()).fold([0.0; 3], add);
    assert!(angle_degrees(mean_facing, [0.0, 0.0, 1.0]) < 0.01);
    let lowest = grounded
        .frames
        .iter()
        .flat_map(|f| [f.joint(Joint::LeftAnkle)[1], f.joint(Joint::RightAnkle)[1]])
        .fold(f64::INFINITY, f64::min);
    assert_eq!(lowest, 0.0);
    let start = grounded.frames[0].mid_hip();
    assert!(start[0].abs() < 1e-12 && start[2].abs() < 1e-12, "{start:?}");
    // Every joint lands where the standing clip had it: the jump is still a jump, the travel kept.
    for (g, t) in grounded.frames.iter().zip(&truth.frames) {
        for (a, b) in g.points.iter().zip(&t.points) {
            assert!(norm(sub(*a, *b)) < 1e-12, "{a:?} vs {b:?}");
        }
    }
    // One rigid motion for the clip: distances between any two joints of any two frames are kept.
    let all = |s: &Sequence| s.frames.iter().flat_map(|f| f.points).collect::<Vec<Point3>>();
    let (before, after) = (all(&camera), all(&grounded));
    for i in 0..before.len() {
        for j in i + 1..before.len() {
            let (d0, d1) = (norm(sub(before[i], before[j])), norm(sub(after[i], after[j])));
            assert!((d0 - d1).abs() < 1e-12, "{i}, {j}: {d0} vs {d1}");
        }
    }
}

#[test]
fn an_empty_or_degenerate_clip_gets_no_rotation_it_cannot_define() {
    let empty = Grounding::of(&Sequence { fps: 30.0, frames: vec![] });
    assert_eq!((empty.rotation, empty.translation), (pointlight_bvh_export::rotation::IDENTITY, [0.0; 3]));
    // All joints at one point: no trunk, no facing; only the translation applies.
    let point = Pose::new([[1.0, 2.0, 3.0]; JOINT_COUNT]);
    let g = Grounding::of(&Sequence { fps: 30.0, frames: vec![point] });
    assert_eq!(g.rotation, pointlight_bvh_export::rotation::IDENTITY);
    assert_eq!(g.apply([1.0, 2.0, 3.0]), [0.0, 0.0, 0.0]);
}
