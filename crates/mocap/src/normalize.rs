//! From a rig's named tracks to the canonical 12-joint sequence: pick the joints, convert to
//! metres and rotate the detected up axis onto +y.

use crate::profile::{detect_profile, JointMap};
use crate::NamedTracks;
use pointlight_skeleton::ranges::{Bounds, METRES};
use pointlight_skeleton::{Joint, Point3, Pose, Segment, Sequence, JOINT_COUNT};
use std::fmt;
use std::str::FromStr;

/// Metres per unit of the CMU ASF skeletons (and the cgspeed BVH conversions of them): 1/0.45 inch.
pub const CMU_UNIT: f64 = 0.0254 / 0.45;

/// Unit candidates for BVH files, which do not say theirs.
const UNIT_CANDIDATES: [(&str, f64); 5] =
    [("m", 1.0), ("cm", 0.01), ("mm", 0.001), ("in", 0.0254), ("CMU ASF units", CMU_UNIT)];

/// Torso plus leg (mid-hip to mid-shoulder, plus thigh and shin) of an adult, in metres.
/// It is about 1.4 m on the CMU subjects; a child or a giant is within the tolerance below.
const REFERENCE_BODY_HEIGHT: f64 = 1.35;
/// How far from the reference a detected body may be, as a factor either way.
const BODY_HEIGHT_TOLERANCE: f64 = 1.6;

/// A signed coordinate axis, as given to `--up`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// +x.
    PosX,
    /// −x.
    NegX,
    /// +y.
    PosY,
    /// −y.
    NegY,
    /// +z.
    PosZ,
    /// −z.
    NegZ,
}

impl Axis {
    const ALL: [(Axis, &'static str); 6] = [
        (Axis::PosX, "x"),
        (Axis::NegX, "-x"),
        (Axis::PosY, "y"),
        (Axis::NegY, "-y"),
        (Axis::PosZ, "z"),
        (Axis::NegZ, "-z"),
    ];

    /// The axis along which `v` is longest, with its sign.
    pub fn dominant(v: Point3) -> Axis {
        let i = (0..3).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs())).unwrap_or(1);
        let positive = v[i] >= 0.0;
        [[Axis::PosX, Axis::NegX], [Axis::PosY, Axis::NegY], [Axis::PosZ, Axis::NegZ]][i][usize::from(!positive)]
    }

    /// A proper rotation (never a reflection) taking this axis onto +y: the body keeps its handedness.
    pub fn rotate_to_y_up(self, [x, y, z]: Point3) -> Point3 {
        match self {
            Axis::PosY => [x, y, z],
            Axis::NegY => [x, -y, -z],
            Axis::PosZ => [x, z, -y],
            Axis::NegZ => [x, -z, y],
            Axis::PosX => [-y, x, z],
            Axis::NegX => [y, -x, z],
        }
    }
}

impl FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Axis, String> {
        let s = s.trim().to_ascii_lowercase();
        let s = s.strip_prefix('+').unwrap_or(&s);
        Axis::ALL
            .iter()
            .find(|(_, name)| *name == s)
            .map(|(axis, _)| *axis)
            .ok_or_else(|| format!("unknown axis {s:?}: expected x, y, z, -x, -y or -z"))
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = Axis::ALL.iter().find(|(a, _)| a == self).map_or("?", |(_, n)| n);
        f.write_str(name)
    }
}

/// Parses a `--units` value: `m`, `cm`, `mm`, `in`, or a positive number of metres per unit.
pub fn parse_units(s: &str) -> Result<f64, String> {
    match s.trim() {
        "m" => Ok(1.0),
        "cm" => Ok(0.01),
        "mm" => Ok(0.001),
        "in" => Ok(0.0254),
        other => match other.parse::<f64>() {
            Ok(v) => METRES_PER_UNIT.check(v).map_err(|m| format!("metres per unit {m}")),
            Err(_) => Err(format!("unknown units {other:?}: expected m, cm, mm, in or metres per unit (e.g. 0.01)")),
        },
    }
}

/// Metres per file unit that `--units` may give: a micrometre to a kilometre.
pub const METRES_PER_UNIT: Bounds = Bounds { min: 1e-6, max: 1e3, unit: "" };

/// Guesses metres per file unit from the median body height (torso + leg) over the frames:
/// the candidate unit that brings it nearest to an adult's, if any is near enough.
pub fn detect_metres_per_unit(frames: &[Pose]) -> Result<f64, String> {
    let mut heights: Vec<f64> = frames.iter().map(body_height).filter(|h| h.is_finite()).collect();
    if heights.is_empty() {
        return Err("no frames to measure the body's size on".into());
    }
    let middle = heights.len() / 2;
    let (_, &mut median, _) = heights.select_nth_unstable_by(middle, f64::total_cmp);
    let distance = |mpu: f64| (median * mpu / REFERENCE_BODY_HEIGHT).ln().abs();
    let (name, best) = UNIT_CANDIDATES
        .iter()
        .copied()
        .min_by(|a, b| distance(a.1).total_cmp(&distance(b.1)))
        .expect("candidates are not empty");
    if distance(best) > BODY_HEIGHT_TOLERANCE.ln() {
        return Err(format!(
            "cannot tell the units: torso + leg measures {median:.4} file units, which is not an adult's \
             size in any of m, cm, mm, in or CMU units (closest: {name}); give --units"
        ));
    }
    Ok(best)
}

/// Height of the ankle joint above the floor when the foot is flat, about that of an adult.
const ANKLE_HEIGHT: f64 = 0.08;
/// How far from [`ANKLE_HEIGHT`] the clip's lowest ankle may be for a floor at 0 to be there.
const FLOOR_TOLERANCE: f64 = 0.2;
/// How much nearer +y's floor must be than the spine's way for +y to win.
const FLOOR_MARGIN: f64 = 0.05;

/// Which way is up, and how a BVH root's position channels read.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Placement {
    up: Axis,
    /// The root's position channels hold its absolute position, so its OFFSET counts once too
    /// often. Character Creator's files keep the hips' height in the OFFSET and animate around
    /// it; MotionBuilder's (ACCAD's) repeat a frame's position there, and Blender's importer
    /// reads every position channel as absolute.
    root_absolute: bool,
}

/// Up is the axis the spine points along over the clip ([`detect_up`]), unless a floor at 0 lies
/// under the ankles with the file's own +y, clearly nearer than the spine's way: a clip of a
/// person lying down or crawling the whole time has its spine along the floor. The root's reading is the one
/// that puts the lowest ankle nearer that floor. `frames` are in metres, in the file's axes.
fn place(frames: &[Pose], offset: Option<Point3>, given_up: Option<Axis>) -> Placement {
    let lowest_ankle = |up: Axis| {
        frames
            .iter()
            .flat_map(|p| [p.points[Joint::LeftAnkle.index()], p.points[Joint::RightAnkle.index()]])
            .map(|point| up.rotate_to_y_up(point)[1])
            .fold(f64::INFINITY, f64::min)
    };
    // The floor error of each reading of the root under `up`, smallest first.
    let floor = |up: Axis| {
        let lowest = lowest_ankle(up);
        let added = (lowest - ANKLE_HEIGHT).abs();
        match offset {
            Some(offset) => {
                let absolute = (lowest - up.rotate_to_y_up(offset)[1] - ANKLE_HEIGHT).abs();
                if absolute < added {
                    (absolute, true)
                } else {
                    (added, false)
                }
            }
            None => (added, false),
        }
    };
    let spine = given_up.unwrap_or_else(|| detect_up(frames));
    let (spine_error, spine_absolute) = floor(spine);
    let (y_error, y_absolute) = floor(Axis::PosY);
    if given_up.is_none() && y_error <= FLOOR_TOLERANCE && y_error + FLOOR_MARGIN < spine_error {
        Placement { up: Axis::PosY, root_absolute: y_absolute }
    } else {
        Placement { up: spine, root_absolute: spine_absolute }
    }
}

/// Torso length plus the mean of the two legs (thigh + shin).
fn body_height(pose: &Pose) -> f64 {
    let leg = |thigh, shin| pose.segment_length(thigh) + pose.segment_length(shin);
    pose.segment_length(Segment::Torso)
        + 0.5 * (leg(Segment::LeftThigh, Segment::LeftShin) + leg(Segment::RightThigh, Segment::RightShin))
}

/// The axis the spine points along on average (mid-hip to mid-shoulder, summed over frames).
pub fn detect_up(frames: &[Pose]) -> Axis {
    let mut sum = [0.0; 3];
    for pose in frames {
        let torso = pose.segment_vector(Segment::Torso);
        if torso.iter().all(|v| v.is_finite()) {
            (0..3).for_each(|i| sum[i] += torso[i]);
        }
    }
    Axis::dominant(sum)
}

/// How to turn tracks into canonical poses; `None` everywhere means detect it.
#[derive(Clone, Debug, Default)]
pub struct ExtractOptions {
    /// Metres per file unit, overriding the file's own (ASF) or the detected one (BVH).
    pub units: Option<f64>,
    /// The file's up axis, overriding the detected one.
    pub up: Option<Axis>,
    /// The user's joint names, overriding profile detection.
    pub joint_map: Option<JointMap>,
    /// Frames per second, overriding the file's (for headers that lie).
    pub fps: Option<f64>,
}

/// Picks the 12 joints, scales to metres and rotates to y up. Errors say what could not be resolved.
pub fn to_sequence(tracks: &NamedTracks, options: &ExtractOptions) -> Result<Sequence, String> {
    let map = match &options.joint_map {
        Some(map) => map.clone(),
        None => JointMap::from_profile(detect_profile(&tracks.names, tracks.anchor)?),
    };
    let columns = map.resolve(&tracks.names)?;
    if tracks.frame_count() == 0 {
        return Err("the file has no frames".into());
    }
    let mut frames: Vec<Pose> = (0..tracks.frame_count())
        .map(|f| Pose::new(std::array::from_fn::<_, JOINT_COUNT, _>(|j| tracks.position(f, columns[j]))))
        .collect();
    let metres_per_unit = match options.units.or(tracks.metres_per_unit) {
        Some(m) => m,
        None => detect_metres_per_unit(&frames)?,
    };
    for p in frames.iter_mut().flat_map(|pose| pose.points.iter_mut()) {
        *p = p.map(|v| v * metres_per_unit);
    }
    let offset = tracks.root_offset.map(|o| o.map(|v| v * metres_per_unit));
    let placement = place(&frames, offset, options.up);
    for p in frames.iter_mut().flat_map(|pose| pose.points.iter_mut()) {
        if placement.root_absolute {
            let offset = offset.unwrap_or_default();
            (0..3).for_each(|i| p[i] -= offset[i]);
        }
        *p = placement.up.rotate_to_y_up(*p);
    }
    for (frame, pose) in frames.iter().enumerate() {
        for (joint, point) in Joint::ALL.iter().zip(&pose.points) {
            METRES
                .check_each(&["x", "y", "z"], *point)
                .map_err(|m| format!("frame {frame}: joint {}: {m}", joint.name()))?;
        }
    }
    let fps = match options.fps {
        Some(fps) => crate::frame_rates::check_fps(fps)?,
        None => tracks.fps,
    };
    Ok(Sequence { fps, frames })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_skeleton::Joint;

    /// A standing adult 1.7 m tall in metres, y up, facing +z (left is +x).
    fn standing() -> Pose {
        let mut p = [[0.0; 3]; JOINT_COUNT];
        let set = |p: &mut [Point3; JOINT_COUNT], j: Joint, v: Point3| p[j.index()] = v;
        set(&mut p, Joint::LeftShoulder, [0.18, 1.45, 0.0]);
        set(&mut p, Joint::RightShoulder, [-0.18, 1.45, 0.0]);
        set(&mut p, Joint::LeftElbow, [0.2, 1.15, 0.0]);
        set(&mut p, Joint::RightElbow, [-0.2, 1.15, 0.0]);
        set(&mut p, Joint::LeftWrist, [0.2, 0.9, 0.05]);
        set(&mut p, Joint::RightWrist, [-0.2, 0.9, 0.05]);
        set(&mut p, Joint::LeftHip, [0.1, 0.95, 0.0]);
        set(&mut p, Joint::RightHip, [-0.1, 0.95, 0.0]);
        set(&mut p, Joint::LeftKnee, [0.1, 0.5, 0.02]);
        set(&mut p, Joint::RightKnee, [-0.1, 0.5, 0.02]);
        set(&mut p, Joint::LeftAnkle, [0.1, 0.08, 0.0]);
        set(&mut p, Joint::RightAnkle, [-0.1, 0.08, 0.0]);
        Pose::new(p)
    }

    fn scaled(pose: &Pose, units_per_metre: f64, from_y_up: impl Fn(Point3) -> Point3) -> Pose {
        Pose::new(pose.points.map(|p| from_y_up(p.map(|v| v * units_per_metre))))
    }

    #[test]
    fn units_are_detected_from_body_size() {
        let pose = standing();
        for (per_metre, expected) in
            [(1.0, 1.0), (100.0, 0.01), (1000.0, 0.001), (1.0 / 0.0254, 0.0254), (1.0 / CMU_UNIT, CMU_UNIT)]
        {
            let frames = vec![scaled(&pose, per_metre, |p| p); 3];
            assert_eq!(detect_metres_per_unit(&frames).unwrap(), expected, "{per_metre} units per metre");
        }
        // 10 units per metre (decimetres) is 10x from metres and 6x from CMU units: refused, not guessed.
        let err = detect_metres_per_unit(&[scaled(&pose, 10.0, |p| p)]).unwrap_err();
        assert!(err.contains("--units"), "{err}");
    }

    #[test]
    fn up_axis_rotations_are_proper_and_invert_the_tilt() {
        let pose = standing();
        // For each axis, a right-handed rig with that axis up: the inverse of the rotation under test,
        // written independently.
        type Tilt = fn(Point3) -> Point3;
        let tilts: [(Axis, Tilt); 6] = [
            (Axis::PosY, |p| p),
            (Axis::NegY, |[x, y, z]| [x, -y, -z]),
            (Axis::PosZ, |[x, y, z]| [x, -z, y]),
            (Axis::NegZ, |[x, y, z]| [x, z, -y]),
            (Axis::PosX, |[x, y, z]| [y, -x, z]),
            (Axis::NegX, |[x, y, z]| [-y, x, z]),
        ];
        for (axis, tilt) in tilts {
            let tilted = scaled(&pose, 1.0, tilt);
            assert_eq!(detect_up(&[tilted]), axis);
            let back = Pose::new(tilted.points.map(|p| axis.rotate_to_y_up(p)));
            for (a, b) in back.points.iter().zip(&pose.points) {
                assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-12), "{axis}: {a:?} vs {b:?}");
            }
            // Determinant +1: the images of the basis vectors form a right-handed frame.
            let [e0, e1, e2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|e| axis.rotate_to_y_up(e));
            let det = e0[0] * (e1[1] * e2[2] - e1[2] * e2[1]) - e0[1] * (e1[0] * e2[2] - e1[2] * e2[0])
                + e0[2] * (e1[0] * e2[1] - e1[1] * e2[0]);
            assert_eq!(det, 1.0, "{axis}");
        }
    }

    #[test]
    fn axis_and_unit_flags_parse() {
        assert_eq!("-z".parse::<Axis>().unwrap(), Axis::NegZ);
        assert_eq!("+X".parse::<Axis>().unwrap(), Axis::PosX);
        assert!("w".parse::<Axis>().is_err());
        assert_eq!(parse_units("in").unwrap(), 0.0254);
        assert_eq!(parse_units("0.05644").unwrap(), 0.05644);
        assert!(parse_units("-1").is_err() && parse_units("feet").is_err() && parse_units("nan").is_err());
        assert_eq!(parse_units("1e308").unwrap_err(), "metres per unit must be 0.000001 to 1000, got 1e308");
        assert!(parse_units("5e-324").is_err());
    }

    /// Tracks of `poses` (metres, in the file's axes) as a BVH reader gives them: the 12 joints,
    /// named after the cgspeed MotionBuilder rig.
    fn tracks(poses: &[Pose], root_offset: Option<Point3>) -> NamedTracks {
        let profile = crate::profile::PROFILES.iter().find(|p| p.name == "cgspeed-motionbuilder").unwrap();
        NamedTracks {
            names: profile.joints.iter().map(|n| n.to_string()).chain(["Hips".to_string()]).collect(),
            anchor: crate::Anchor::BoneStart,
            fps: 30.0,
            metres_per_unit: Some(1.0),
            positions: poses.iter().flat_map(|p| p.points.iter().copied().chain([p.mid_hip()])).collect(),
            root_offset,
        }
    }

    fn moved(pose: &Pose, by: Point3) -> Pose {
        Pose::new(pose.points.map(|p| [p[0] + by[0], p[1] + by[1], p[2] + by[2]]))
    }

    #[test]
    fn a_root_offset_is_added_once_whichever_way_the_file_means_it() {
        let standing = standing();
        let options = ExtractOptions::default();
        // Character Creator: the hips' height in the OFFSET, the channels near zero.
        let offset = [0.0, 0.95, 0.0];
        let cc = to_sequence(&tracks(&[standing], Some(offset)), &options).unwrap();
        assert_eq!(cc.frames[0], standing);
        // MotionBuilder (ACCAD): the OFFSET repeats a frame's position, the channels are absolute,
        // so the reader's sum is the pose moved by the OFFSET once too often.
        let offset = [0.4, 0.9, -1.2];
        let doubled = [moved(&standing, offset), moved(&standing, [0.5, 0.0, 0.3])].map(|p| moved(&p, offset));
        let accad = to_sequence(&tracks(&doubled, Some(offset)), &options).unwrap();
        let back = moved(&doubled[0], offset.map(|v| -v));
        assert!(accad.frames[0]
            .points
            .iter()
            .zip(&back.points)
            .all(|(a, b)| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)));
    }

    #[test]
    fn a_take_lying_down_throughout_keeps_the_floor_under_it() {
        // Lying on its back along +z, 10 cm above a floor at y = 0, its feet 1.5 m from the
        // origin: the spine points along +z. (With its feet at z = 0 the file would read as well
        // with z up: that take needs `--up`.)
        let lying = Pose::new(standing().points.map(|[x, y, z]| [x, 0.1 + z, 1.5 + y]));
        let options = ExtractOptions::default();
        let sequence = to_sequence(&tracks(&[lying; 3], None), &options).unwrap();
        assert_eq!(detect_up(&[lying]), Axis::PosZ);
        assert_eq!(sequence.frames[0], lying, "kept as the file has it, y up");
        // A file with z up and a floor at z = 0 still turns by its spine.
        let z_up = Pose::new(standing().points.map(|[x, y, z]| [x, -z, y]));
        let sequence = to_sequence(&tracks(&[z_up], None), &options).unwrap();
        assert!(sequence.frames[0]
            .points
            .iter()
            .zip(&standing().points)
            .all(|(a, b)| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)));
        // `--up` is obeyed whatever the floor says.
        let forced = ExtractOptions { up: Some(Axis::PosZ), ..ExtractOptions::default() };
        let sequence = to_sequence(&tracks(&[lying], None), &forced).unwrap();
        assert_eq!(sequence.frames[0].points[0], Axis::PosZ.rotate_to_y_up(lying.points[0]));
    }
}
