//! Joint and trunk angles of one pose, in degrees, from the 12 joints alone.
//!
//! The vertical is the pose3d's y axis (y up in both the world frame of `train-prior extract`
//! and the camera frame of `reconstruct`): exact for world files, and for a camera whose pitch
//! and roll are zero; a tilted camera tilts the trunk lean by up to its tilt. Everything else is
//! relative to the body: the trunk axis `t` runs from the mid-hip to the mid-shoulder, and each
//! girdle (shoulders, hips) gives the body's right `r` (its left-to-right line with the part
//! along `t` removed) and forward `f = t × r`.

use pointlight_maths::vec3::{cross, dot, midpoint, norm, sub, unit};
use pointlight_skeleton::{Joint, Point3};

/// The angles reported, each named in the files as [`Angle::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Angle {
    /// Angle between upper arm and forearm (0: straight).
    LeftElbow,
    /// Angle between upper arm and forearm (0: straight).
    RightElbow,
    /// Angle between thigh and shin (0: straight).
    LeftKnee,
    /// Angle between thigh and shin (0: straight).
    RightKnee,
    /// Upper arm's angle from the trunk's down direction in the sagittal plane (positive forwards).
    LeftShoulderFlexion,
    /// Upper arm's angle from the trunk's down direction in the sagittal plane (positive forwards).
    RightShoulderFlexion,
    /// Upper arm's angle from the trunk's down direction in the frontal plane (positive outwards).
    LeftShoulderAbduction,
    /// Upper arm's angle from the trunk's down direction in the frontal plane (positive outwards).
    RightShoulderAbduction,
    /// Thigh's angle from the trunk's down direction in the sagittal plane (positive forwards).
    LeftHipFlexion,
    /// Thigh's angle from the trunk's down direction in the sagittal plane (positive forwards).
    RightHipFlexion,
    /// Thigh's angle from the trunk's down direction in the frontal plane (positive outwards).
    LeftHipAbduction,
    /// Thigh's angle from the trunk's down direction in the frontal plane (positive outwards).
    RightHipAbduction,
    /// Trunk axis's angle from the vertical (y).
    TrunkLean,
    /// Twist of the shoulder line against the hip line about the trunk axis.
    XFactor,
}

/// Number of [`Angle`]s.
pub const ANGLE_COUNT: usize = 14;

/// The pose3d's vertical axis (y up), for the trunk lean, the gait and the potential energy.
pub const UP: Point3 = [0.0, 1.0, 0.0];

impl Angle {
    /// Every angle, in the order of the files' columns.
    pub const ALL: [Angle; ANGLE_COUNT] = {
        use Angle::*;
        [
            LeftElbow,
            RightElbow,
            LeftKnee,
            RightKnee,
            LeftShoulderFlexion,
            RightShoulderFlexion,
            LeftShoulderAbduction,
            RightShoulderAbduction,
            LeftHipFlexion,
            RightHipFlexion,
            LeftHipAbduction,
            RightHipAbduction,
            TrunkLean,
            XFactor,
        ]
    };

    /// Position in [`Angle::ALL`], the index of every per-angle array.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The snake_case name written in the files.
    pub fn name(self) -> &'static str {
        [
            "left_elbow_flexion",
            "right_elbow_flexion",
            "left_knee_flexion",
            "right_knee_flexion",
            "left_shoulder_flexion",
            "right_shoulder_flexion",
            "left_shoulder_abduction",
            "right_shoulder_abduction",
            "left_hip_flexion",
            "right_hip_flexion",
            "left_hip_abduction",
            "right_hip_abduction",
            "trunk_lean",
            "x_factor",
        ][self.index()]
    }
}

/// Every angle of one pose (joints in canonical order), indexed by [`Angle::index`].
pub fn pose_angles(p: &[Point3]) -> [f64; ANGLE_COUNT] {
    use Joint::*;
    let at = |j: Joint| p[j.index()];
    let trunk = unit(sub(midpoint(at(LeftShoulder), at(RightShoulder)), midpoint(at(LeftHip), at(RightHip))));
    let shoulders = Girdle::new(trunk, sub(at(RightShoulder), at(LeftShoulder)));
    let hips = Girdle::new(trunk, sub(at(RightHip), at(LeftHip)));
    let limb = |girdle: &Girdle, root: Joint, end: Joint, left: bool| girdle.limb(sub(at(end), at(root)), left);
    let [ls, rs] =
        [limb(&shoulders, LeftShoulder, LeftElbow, true), limb(&shoulders, RightShoulder, RightElbow, false)];
    let [lh, rh] = [limb(&hips, LeftHip, LeftKnee, true), limb(&hips, RightHip, RightKnee, false)];
    let bend = |a: Joint, b: Joint, c: Joint| flexion_degrees(sub(at(b), at(a)), sub(at(c), at(b)));
    [
        bend(LeftShoulder, LeftElbow, LeftWrist),
        bend(RightShoulder, RightElbow, RightWrist),
        bend(LeftHip, LeftKnee, LeftAnkle),
        bend(RightHip, RightKnee, RightAnkle),
        ls.0,
        rs.0,
        ls.1,
        rs.1,
        lh.0,
        rh.0,
        lh.1,
        rh.1,
        flexion_degrees(UP, trunk),
        signed_angle_degrees(hips.right, shoulders.right, trunk),
    ]
}

/// The angle between the proximal and the distal segment directions, in degrees: 0 when the
/// limb is straight. atan2 of |cross| and dot stays accurate near 0° and 180°, unlike acos.
pub fn flexion_degrees(upper: Point3, lower: Point3) -> f64 {
    norm(cross(upper, lower)).atan2(dot(upper, lower)).to_degrees()
}

/// The angle from `a` to `b` about `axis` (unit), both projected onto the plane normal to it:
/// positive counter-clockwise looking down `axis` from its tip (right-hand rule).
pub fn signed_angle_degrees(a: Point3, b: Point3, axis: Point3) -> f64 {
    let reject = |v: Point3| sub(v, pointlight_maths::vec3::scale(axis, dot(v, axis)));
    let (a, b) = (reject(a), reject(b));
    dot(axis, cross(a, b)).atan2(dot(a, b)).to_degrees()
}

/// The trunk's frame at one girdle: up `t`, right `r`, forward `f`, all unit.
struct Girdle {
    up: Point3,
    right: Point3,
    forward: Point3,
}

impl Girdle {
    fn new(up: Point3, left_to_right: Point3) -> Girdle {
        let right = unit(sub(left_to_right, pointlight_maths::vec3::scale(up, dot(left_to_right, up))));
        Girdle { up, right, forward: cross(up, right) }
    }

    /// Flexion and abduction of a limb pointing along `d` from this girdle: the angles, from
    /// pointing down the trunk, of its projections onto the sagittal plane (positive forwards)
    /// and the frontal plane (positive away from the midline).
    fn limb(&self, d: Point3, left: bool) -> (f64, f64) {
        let down = -dot(d, self.up);
        let outwards = if left { -dot(d, self.right) } else { dot(d, self.right) };
        (dot(d, self.forward).atan2(down).to_degrees(), outwards.atan2(down).to_degrees())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_maths::vec3::add;
    use pointlight_skeleton::JOINT_COUNT;

    #[test]
    fn flexion_of_known_bends() {
        assert!(flexion_degrees([0.0, -1.0, 0.0], [0.0, -2.0, 0.0]).abs() < 1e-12);
        assert!((flexion_degrees([0.0, -1.0, 0.0], [0.0, 0.0, 3.0]) - 90.0).abs() < 1e-12);
        assert!((flexion_degrees([1.0, 0.0, 0.0], [1.0, 1.0, 0.0]) - 45.0).abs() < 1e-12);
    }

    #[test]
    fn signed_angles_follow_the_right_hand_rule_and_ignore_the_axial_part() {
        let up = [0.0, 1.0, 0.0];
        // x to -z is +90° about y (x × y = z, so looking down y, x turns towards -z).
        assert!((signed_angle_degrees([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], up) - 90.0).abs() < 1e-12);
        assert!((signed_angle_degrees([1.0, 0.0, 0.0], [0.0, 5.0, 1.0], up) + 90.0).abs() < 1e-12);
        let c = 30f64.to_radians();
        assert!((signed_angle_degrees([2.0, 3.0, 0.0], [c.cos(), -1.0, -c.sin()], up) - 30.0).abs() < 1e-12);
    }

    /// Rotation about the vertical (y) by `yaw`.
    fn rotate(p: Point3, yaw: f64) -> Point3 {
        let (s, c) = yaw.sin_cos();
        [c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]]
    }

    /// A person facing +z (so their right is -x): standing straight, every limb hanging.
    fn standing() -> [Point3; JOINT_COUNT] {
        let mut p = [[0.0; 3]; JOINT_COUNT];
        for (side, x) in [(0, 1.0), (1, -1.0)] {
            p[Joint::LeftShoulder.index() + side] = [0.18 * x, 0.5, 0.0];
            p[Joint::LeftElbow.index() + side] = [0.18 * x, 0.2, 0.0];
            p[Joint::LeftWrist.index() + side] = [0.18 * x, -0.05, 0.0];
            p[Joint::LeftHip.index() + side] = [0.1 * x, 0.0, 0.0];
            p[Joint::LeftKnee.index() + side] = [0.1 * x, -0.45, 0.0];
            p[Joint::LeftAnkle.index() + side] = [0.1 * x, -0.9, 0.0];
        }
        p
    }

    #[test]
    fn a_straight_stance_has_every_angle_zero_whichever_way_it_faces() {
        for yaw in [0.0, 1.0, -2.5] {
            let p = standing().map(|q| rotate(q, yaw));
            let a = pose_angles(&p);
            assert!(a.iter().all(|v| v.abs() < 1e-9), "yaw {yaw}: {a:?}");
        }
    }

    /// The trunk leaning 30° forwards (about the hip line), arms and legs vertical: trunk lean 30°,
    /// and relative to the trunk the arms and the thighs are 30° forwards (flexed).
    #[test]
    fn a_thirty_degree_forward_lean() {
        let lean = 30f64.to_radians();
        let mut p = standing();
        for j in [Joint::LeftShoulder, Joint::RightShoulder] {
            let q = p[j.index()];
            // Rotate about the x axis towards +z (forwards): y' = y cos, z' = y sin.
            p[j.index()] = [q[0], q[1] * lean.cos(), q[1] * lean.sin()];
        }
        for (arm, shoulder) in [(Joint::LeftElbow, Joint::LeftShoulder), (Joint::RightElbow, Joint::RightShoulder)] {
            p[arm.index()] = add(p[shoulder.index()], [0.0, -0.3, 0.0]);
            p[arm.index() + 2] = add(p[shoulder.index()], [0.0, -0.55, 0.0]);
        }
        let a = pose_angles(&p);
        let near = |angle: Angle, want: f64| {
            assert!((a[angle.index()] - want).abs() < 1e-9, "{}: {} vs {want}", angle.name(), a[angle.index()]);
        };
        near(Angle::TrunkLean, 30.0);
        near(Angle::LeftShoulderFlexion, 30.0);
        near(Angle::RightShoulderFlexion, 30.0);
        near(Angle::LeftHipFlexion, 30.0);
        near(Angle::RightHipFlexion, 30.0);
        for angle in [Angle::XFactor, Angle::LeftHipAbduction, Angle::LeftShoulderAbduction, Angle::LeftElbow] {
            near(angle, 0.0);
        }
    }

    /// Arms raised forwards and sideways, a leg out to the side, shoulders turned 40° to the
    /// person's left of the hips (right shoulder forwards), the whole body facing any way. (An arm
    /// held straight forwards has no abduction to speak of, one held sideways no flexion: their
    /// projections onto those planes are points, so they are not checked.)
    #[test]
    fn raised_limbs_and_a_turned_chest() {
        let turn = 40f64.to_radians();
        for yaw in [0.0, 0.7, 3.0] {
            let mut p = standing();
            // Facing +z with the right at -x: a positive turn about +y takes -x towards +z.
            for j in [Joint::LeftShoulder, Joint::RightShoulder] {
                p[j.index()] = rotate(p[j.index()], turn);
            }
            let (ls, rs) = (p[Joint::LeftShoulder.index()], p[Joint::RightShoulder.index()]);
            // The left arm straight forwards of the turned chest, the right arm straight out sideways.
            let forward = rotate([0.0, 0.0, 0.3], turn);
            p[Joint::LeftElbow.index()] = add(ls, forward);
            let right = rotate([-0.3, 0.0, 0.0], turn);
            p[Joint::RightElbow.index()] = add(rs, right);
            // The left thigh 20° out to the left (+x), in the frontal plane.
            let out = 20f64.to_radians();
            p[Joint::LeftKnee.index()] = add(p[Joint::LeftHip.index()], [0.45 * out.sin(), -0.45 * out.cos(), 0.0]);
            let a = pose_angles(&p.map(|q| rotate(q, yaw)));
            let near = |angle: Angle, want: f64| {
                let got = a[angle.index()];
                assert!((got - want).abs() < 1e-9, "yaw {yaw}, {}: {got} vs {want}", angle.name());
            };
            near(Angle::XFactor, 40.0);
            near(Angle::LeftShoulderFlexion, 90.0);
            near(Angle::RightShoulderAbduction, 90.0);
            near(Angle::LeftHipAbduction, 20.0);
            near(Angle::LeftHipFlexion, 0.0);
            near(Angle::RightHipAbduction, 0.0);
            near(Angle::TrunkLean, 0.0);
        }
    }
}
