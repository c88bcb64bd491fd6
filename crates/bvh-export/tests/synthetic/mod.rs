//! A moving stick figure with constant bone lengths, built from plain geometry (no rig code):
//! it walks forward while turning more than a full circle, swings its arms and legs, and its
//! elbows and knees pass through fully straight.

use pointlight_skeleton::{Joint, Point3, Pose, Sequence, JOINT_COUNT};

pub const LENGTHS: Lengths =
    Lengths { hips: 0.22, shoulders: 0.36, torso: 0.52, upper_arm: 0.29, forearm: 0.26, thigh: 0.43, shin: 0.41 };

pub struct Lengths {
    pub hips: f64,
    pub shoulders: f64,
    pub torso: f64,
    pub upper_arm: f64,
    pub forearm: f64,
    pub thigh: f64,
    pub shin: f64,
}

fn unit(v: Point3) -> Point3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

fn along(from: Point3, direction: Point3, length: f64) -> Point3 {
    let d = unit(direction);
    [from[0] + d[0] * length, from[1] + d[1] * length, from[2] + d[2] * length]
}

/// Turns a body-frame vector (x left, y up, z forward) by the body's heading `yaw`.
fn heading(v: Point3, yaw: f64) -> Point3 {
    let (s, c) = yaw.sin_cos();
    [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]]
}

pub fn pose(t: f64) -> Pose {
    let l = &LENGTHS;
    let yaw = 1.3 * t; // 7.8 rad over 6 s: more than a full turn
    let swing = (2.0 * t).sin();
    let root = [0.4 * t, 0.95 + 0.02 * (4.0 * t).sin(), 0.1 * t];
    let mut p = [[0.0; 3]; JOINT_COUNT];
    let hip_dir = heading([1.0, 0.05 * swing, 0.1 * swing], yaw);
    p[Joint::LeftHip.index()] = along(root, hip_dir, l.hips / 2.0);
    p[Joint::RightHip.index()] = along(root, hip_dir, -l.hips / 2.0);
    let torso = heading([0.1 * swing, 1.0, 0.15 + 0.1 * (1.5 * t).cos()], yaw);
    let mid_shoulder = along(root, torso, l.torso);
    let shoulder_dir = heading([1.0, -0.08 * swing, -0.2 * swing], yaw);
    p[Joint::LeftShoulder.index()] = along(mid_shoulder, shoulder_dir, l.shoulders / 2.0);
    p[Joint::RightShoulder.index()] = along(mid_shoulder, shoulder_dir, -l.shoulders / 2.0);
    for (side, sign) in [(0usize, 1.0), (1, -1.0)] {
        let phase = if side == 0 { 1.0 } else { -1.0 };
        let (shoulder, elbow, wrist) = [
            (Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist),
            (Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist),
        ][side];
        let upper = heading([sign * 0.3, -1.0, 0.6 * phase * swing], yaw);
        // Elbow flexion goes from 0 (straight, slightly beyond) to about 100°.
        let flex = 0.9 * (1.0 - (1.7 * t + side as f64).cos()) - 0.02;
        let lower = bend(upper, heading([0.0, 0.0, 1.0], yaw), flex);
        p[elbow.index()] = along(p[shoulder.index()], upper, l.upper_arm);
        p[wrist.index()] = along(p[elbow.index()], lower, l.forearm);
        let (hip, knee, ankle) = [
            (Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle),
            (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle),
        ][side];
        let thigh = heading([sign * 0.05, -1.0, 0.5 * phase * swing], yaw);
        let knee_flex = 0.7 * (1.0 - (2.0 * t + 1.5 * side as f64).cos());
        let shin = bend(thigh, heading([0.0, 0.0, -1.0], yaw), knee_flex);
        p[knee.index()] = along(p[hip.index()], thigh, l.thigh);
        p[ankle.index()] = along(p[knee.index()], shin, l.shin);
    }
    Pose::new(p)
}

/// `upper` turned by `angle` towards `towards` (in the plane they span).
fn bend(upper: Point3, towards: Point3, angle: f64) -> Point3 {
    let u = unit(upper);
    let d = towards[0] * u[0] + towards[1] * u[1] + towards[2] * u[2];
    let perp = unit([towards[0] - d * u[0], towards[1] - d * u[1], towards[2] - d * u[2]]);
    let (s, c) = angle.sin_cos();
    [c * u[0] + s * perp[0], c * u[1] + s * perp[1], c * u[2] + s * perp[2]]
}

pub fn sequence(seconds: f64, fps: f64) -> Sequence {
    let n = (seconds * fps) as usize;
    Sequence { fps, frames: (0..n).map(|i| pose(i as f64 / fps)).collect() }
}
