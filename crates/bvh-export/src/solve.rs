//! Per-frame joint rotations whose forward kinematics reproduce the tracked joints.
//!
//! Each rig joint's world orientation maps its child's rest direction onto the tracked
//! segment direction (that fixes the swing), and a rest reference axis onto a tracked
//! reference direction (that fixes the twist):
//! - root: hip line, twist from the torso; spine: torso, twist from the shoulder line;
//!   chest: shoulder line, twist from the torso;
//! - upper arm and forearm, thigh and shin: the limb direction, twist from the limb's hinge
//!   axis (upper × lower segment), so that elbows and knees bend about a single local axis.
//!
//! When a limb is nearly straight its hinge axis is undefined, so the axis of the previous
//! frame (carried over, made orthogonal to the limb) is blended in, and the hinge axis keeps
//! the sign it had before: twists never flip. Euler angles are then unwrapped frame to frame.

use crate::rig::{RestPose, CHEST, HIPS, RIG, RIG_JOINT_COUNT, SPINE};
use crate::rotation::{self, apply, frame, mul, reject, transpose, EulerZxy, Mat3};
use pointlight_maths::vec3::{add, cross, dot, norm, normalized, scale, sub};
use pointlight_skeleton::{Joint, Point3, Pose, Segment, Sequence, JOINT_COUNT};

/// Rotations and root translations for every frame of a sequence, on a fixed rest pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Frames per second, as given by the sequence.
    pub fps: f64,
    /// The rest pose every frame's rotations apply to.
    pub rest: RestPose,
    /// Mid-hip position of each frame, metres.
    pub root_positions: Vec<Point3>,
    /// Local ZXY Euler angles in radians, `[frame * RIG_JOINT_COUNT + joint]`.
    pub rotations: Vec<EulerZxy>,
}

/// How far forward kinematics lands from the tracked joints (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct Residual {
    /// Largest distance over all frames, per canonical joint.
    pub per_joint_max: [f64; JOINT_COUNT],
    /// Largest distance over all joints and frames.
    pub max: f64,
    /// Root mean square distance over all joints and frames.
    pub rms: f64,
    /// Frame index (in the sequence) of the largest distance.
    pub worst_frame: usize,
}

/// A pose that has no orientation to solve.
#[derive(Debug, thiserror::Error)]
#[error("frame index {frame}: {message}")]
pub struct SolveError {
    /// Index of the frame in the sequence.
    pub frame: usize,
    /// What is wrong with its pose.
    pub message: String,
}

/// One limb: the rig joints of its proximal and distal segments (each rig joint orients the
/// segment to its child), its tracked joints, and its hinge axis in the rest pose.
struct Limb {
    upper: usize,
    lower: usize,
    joints: [Joint; 3],
    rest_hinge: Point3,
}

// Rest hinge axes: elbows bend the forearm forward (+z) out of the T-pose, knees bend the shin
// backwards (-z); the axis is upper × lower direction.
const LIMBS: [Limb; 4] = [
    Limb {
        upper: 1,
        lower: 2,
        joints: [Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle],
        rest_hinge: [1.0, 0.0, 0.0],
    },
    Limb {
        upper: 4,
        lower: 5,
        joints: [Joint::RightHip, Joint::RightKnee, Joint::RightAnkle],
        rest_hinge: [1.0, 0.0, 0.0],
    },
    Limb {
        upper: 9,
        lower: 10,
        joints: [Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist],
        rest_hinge: [0.0, -1.0, 0.0],
    },
    Limb {
        upper: 12,
        lower: 13,
        joints: [Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist],
        rest_hinge: [0.0, 1.0, 0.0],
    },
];

/// Below this sine of the bend angle (5°) the hinge axis is taken from the previous frame; above
/// the upper one (20°) from the pose alone; smoothly blended in between.
const STRAIGHT_SIN: f64 = 0.087;
const BENT_SIN: f64 = 0.342;

/// Shorter tracked segments (metres) have no direction to solve for.
const MIN_SEGMENT_LENGTH: f64 = 1e-6;

/// Solves every frame of `sequence` on the rest pose of its median bone lengths.
pub fn solve(sequence: &Sequence) -> Result<Animation, SolveError> {
    solve_with_rest(sequence, RestPose::from_sequence(sequence))
}

/// [`solve`] on a given rest pose (e.g. one shared by several clips).
pub fn solve_with_rest(sequence: &Sequence, rest: RestPose) -> Result<Animation, SolveError> {
    let n = sequence.frames.len();
    let mut root_positions = Vec::with_capacity(n);
    let mut rotations = Vec::with_capacity(n * RIG_JOINT_COUNT);
    let mut hinges: [Option<Point3>; 4] = [None; 4];
    let mut previous = [[0.0; 3]; RIG_JOINT_COUNT];
    for (index, pose) in sequence.frames.iter().enumerate() {
        let fail = |message: String| SolveError { frame: index, message };
        let global = global_orientations(pose, &rest.offsets, &mut hinges).map_err(fail)?;
        for (j, joint) in RIG.iter().enumerate() {
            let local = match joint.parent {
                Some(p) => mul(&transpose(&global[p]), &global[j]),
                None => global[j],
            };
            previous[j] = rotation::to_euler_zxy_near(&local, previous[j]);
        }
        root_positions.push(pose.mid_hip());
        rotations.extend_from_slice(&previous);
    }
    Ok(Animation { fps: sequence.fps, rest, root_positions, rotations })
}

fn direction(from: Point3, to: Point3, what: &str) -> Result<Point3, String> {
    normalized(sub(to, from)).ok_or_else(|| format!("the {what} has zero length"))
}

fn oriented(primary: Point3, reference: Point3, what: &str) -> Result<Mat3, String> {
    frame(primary, reference).ok_or_else(|| format!("the {what} is parallel to its twist reference"))
}

/// The world orientation that takes the rest frame (rest_primary, rest_reference) to the
/// world frame (primary, reference).
fn swing_twist(rest_primary: Point3, rest_reference: Point3, world: Mat3) -> Mat3 {
    let rest = frame(rest_primary, rest_reference).expect("rest axes are orthogonal unit vectors");
    mul(&world, &transpose(&rest))
}

/// World orientations of every rig joint for one pose. Limb segments are aimed from where
/// forward kinematics puts their proximal joint (not from the tracked one), so that where bone
/// lengths differ from the rest pose the error stays local to each joint instead of piling up
/// along the chain; with constant lengths both are the same.
fn global_orientations(
    pose: &Pose,
    offsets: &[Point3; RIG_JOINT_COUNT],
    hinges: &mut [Option<Point3>; 4],
) -> Result<[Mat3; RIG_JOINT_COUNT], String> {
    // Limbs are aimed from forward-kinematics positions, which would hide a collapsed segment.
    if let Some(segment) = Segment::ALL.iter().find(|s| pose.segment_length(**s) < MIN_SEGMENT_LENGTH) {
        return Err(format!("the {} has zero length", segment.name()));
    }
    let mut global = [rotation::IDENTITY; RIG_JOINT_COUNT];
    let hip_line = direction(pose.joint(Joint::RightHip), pose.joint(Joint::LeftHip), "hip line")?;
    let shoulder_line = direction(pose.joint(Joint::RightShoulder), pose.joint(Joint::LeftShoulder), "shoulder line")?;
    let torso = direction(pose.mid_hip(), pose.mid_shoulder(), "torso")?;
    let x = [1.0, 0.0, 0.0];
    let y = [0.0, 1.0, 0.0];
    global[HIPS] = swing_twist(x, y, oriented(hip_line, torso, "hip line")?);
    global[SPINE] = swing_twist(y, x, oriented(torso, shoulder_line, "torso")?);
    global[CHEST] = swing_twist(x, y, oriented(shoulder_line, torso, "shoulder line")?);
    for (limb, carried) in LIMBS.iter().zip(hinges.iter_mut()) {
        let [_, b, c] = limb.joints.map(|j| pose.joint(j));
        let parent = RIG[limb.upper].parent.expect("limbs hang off the hips or chest");
        // The limb's root: the hip or shoulder where the hips or chest put it.
        let base =
            if parent == HIPS { pose.mid_hip() } else { add(pose.mid_hip(), apply(&global[SPINE], offsets[CHEST])) };
        let a = add(base, apply(&global[parent], offsets[limb.upper]));
        let upper = direction(a, b, RIG[limb.upper].name)?;
        let elbow_or_knee = add(a, scale(upper, norm(offsets[limb.lower])));
        let lower = direction(elbow_or_knee, c, RIG[limb.lower].name)?;
        // The hinge carried from the frame before, else the rest pose's as the parent holds it;
        // either may lie along a straight limb (an arm hanging down, against the T-pose's
        // vertical elbow hinge), and then the rest hinge swung with the limb onto it serves.
        let rest_hinge = apply(&global[parent], limb.rest_hinge);
        let swung = swung(rest_hinge, apply(&global[parent], RIG[limb.lower].offset_direction), upper);
        let fallback = [carried.unwrap_or(rest_hinge), swung]
            .into_iter()
            .find(|h| norm(reject(*h, upper)) > 1e-3)
            .unwrap_or_else(|| any_perpendicular(upper));
        let hinge = hinge_axis(upper, lower, fallback)
            .ok_or_else(|| format!("the {} is parallel to its twist reference", RIG[limb.upper].name))?;
        *carried = Some(hinge);
        let rest_primary = RIG[limb.lower].offset_direction;
        global[limb.upper] = swing_twist(rest_primary, limb.rest_hinge, oriented(upper, hinge, "upper limb")?);
        global[limb.lower] = swing_twist(rest_primary, limb.rest_hinge, oriented(lower, hinge, "lower limb")?);
        // The wrist or ankle has no tracked child: it keeps its parent's orientation.
        global[limb.lower + 1] = global[limb.lower];
    }
    Ok(global)
}

/// `h` turned by the least rotation that takes the unit `from` onto the unit `to` (Rodrigues'
/// formula with the unnormalised axis from × to); `h` itself when `to` is opposite `from`.
fn swung(h: Point3, from: Point3, to: Point3) -> Point3 {
    let (k, c) = (cross(from, to), dot(from, to));
    if 1.0 + c < 1e-9 {
        return h;
    }
    add(add(scale(h, c), cross(k, h)), scale(k, dot(k, h) / (1.0 + c)))
}

/// A unit vector orthogonal to the unit `v`: the coordinate axis least along it, made orthogonal.
fn any_perpendicular(v: Point3) -> Point3 {
    let axis = match (0..3).min_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())) {
        Some(0) => [1.0, 0.0, 0.0],
        Some(1) => [0.0, 1.0, 0.0],
        _ => [0.0, 0.0, 1.0],
    };
    normalized(reject(axis, v)).unwrap_or([0.0, 0.0, 1.0])
}

/// The hinge axis of a limb (unit, orthogonal to `upper`): `upper × lower` when the limb is
/// bent, the carried-over `previous` axis when it is straight, blended in between, and signed
/// to agree with `previous` so that a limb passing through straight does not flip its twist.
fn hinge_axis(upper: Point3, lower: Point3, previous: Point3) -> Option<Point3> {
    let carried = normalized(reject(previous, upper))?;
    let bend = cross(upper, lower);
    let sin = norm(bend);
    if sin <= STRAIGHT_SIN {
        return Some(carried);
    }
    let mut axis = scale(bend, 1.0 / sin);
    if dot(axis, carried) < 0.0 {
        axis = scale(axis, -1.0);
    }
    let t = ((sin - STRAIGHT_SIN) / (BENT_SIN - STRAIGHT_SIN)).min(1.0);
    let w = t * t * (3.0 - 2.0 * t);
    normalized(add(scale(axis, w), scale(carried, 1.0 - w)))
}

impl Animation {
    /// Frames in the animation.
    pub fn frame_count(&self) -> usize {
        self.root_positions.len()
    }

    /// The local rotations of every rig joint in `frame`.
    pub fn frame_rotations(&self, frame: usize) -> &[EulerZxy] {
        &self.rotations[frame * RIG_JOINT_COUNT..(frame + 1) * RIG_JOINT_COUNT]
    }

    /// World positions of every rig joint on `frame`, from the Euler angles as stored.
    pub fn forward_kinematics(&self, frame: usize) -> [Point3; RIG_JOINT_COUNT] {
        let angles = self.frame_rotations(frame);
        let mut positions = [[0.0; 3]; RIG_JOINT_COUNT];
        let mut global = [rotation::IDENTITY; RIG_JOINT_COUNT];
        for (j, joint) in RIG.iter().enumerate() {
            let local = rotation::from_euler_zxy(angles[j]);
            match joint.parent {
                None => {
                    positions[j] = self.root_positions[frame];
                    global[j] = local;
                }
                Some(p) => {
                    positions[j] = add(positions[p], apply(&global[p], self.rest.offsets[j]));
                    global[j] = mul(&global[p], &local);
                }
            }
        }
        positions
    }

    /// Distances between forward kinematics and the tracked joints of `sequence`.
    pub fn residual(&self, sequence: &Sequence) -> Residual {
        let mut per_joint_max = [0.0_f64; JOINT_COUNT];
        let (mut max, mut sum_sq, mut count, mut worst_frame) = (0.0_f64, 0.0, 0usize, 0);
        for (f, pose) in sequence.frames.iter().enumerate().take(self.frame_count()) {
            let positions = self.forward_kinematics(f);
            for (rig_joint, position) in RIG.iter().zip(positions) {
                let pointlight_skeleton::Endpoint::Joint(joint) = rig_joint.at else { continue };
                let d = norm(sub(position, pose.joint(joint)));
                per_joint_max[joint.index()] = per_joint_max[joint.index()].max(d);
                if d > max {
                    max = d;
                    worst_frame = f;
                }
                sum_sq += d * d;
                count += 1;
            }
        }
        let rms = if count == 0 { 0.0 } else { (sum_sq / count as f64).sqrt() };
        Residual { per_joint_max, max, rms, worst_frame }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(v: Point3) -> Point3 {
        scale(v, 1.0 / norm(v))
    }

    #[test]
    fn swinging_takes_from_onto_to_and_keeps_lengths_and_angles() {
        let (from, to) = (unit([1.0, 0.2, -0.3]), unit([-0.1, -1.0, 0.4]));
        let h = unit(reject([0.0, 1.0, 0.0], from));
        let on = swung(from, from, to);
        assert!(norm(sub(on, to)) < 1e-12, "{on:?}");
        let turned = swung(h, from, to);
        assert!((norm(turned) - 1.0).abs() < 1e-12 && dot(turned, to).abs() < 1e-12, "{turned:?}");
        // The axis from × to is left where it is.
        let axis = unit(cross(from, to));
        assert!(norm(sub(swung(axis, from, to), axis)) < 1e-12);
        // No rotation when from is to.
        assert!(norm(sub(swung(h, from, from), h)) < 1e-12);
    }

    #[test]
    fn a_perpendicular_is_found_for_every_direction() {
        for v in [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], unit([1.0, 1.0, 1.0]), unit([0.3, -0.9, 0.1])] {
            let p = any_perpendicular(v);
            assert!((norm(p) - 1.0).abs() < 1e-12 && dot(p, v).abs() < 1e-12, "{v:?} -> {p:?}");
        }
    }
}
