//! Rig conventions on small BVH files written here: cgspeed's Daz-friendly names, BVH written from
//! a CMU ASF (bone names at bone starts), and rigs whose every joint has 6 channels.

use pointlight_mocap::bvh::read_bvh;
use pointlight_mocap::{to_sequence, ExtractOptions, JointMap};
use pointlight_skeleton::Segment;
use std::fmt::Write as _;
use std::path::Path;

/// One joint of a test rig: name, parent, OFFSET in centimetres.
type RigJoint = (&'static str, Option<usize>, [f64; 3]);

/// A body in centimetres, y up, facing +z (left is +x): the root, a spine joint, and the chains.
/// The names stand for the roles; each test renames them to its convention. Indices:
/// 0 root, 1 chest, 2/3 collars, 4/5 shoulders, 6/7 elbows, 8/9 wrists, 10/11 hip joints,
/// 12/13 knees, 14/15 ankles.
const BODY: [RigJoint; 16] = [
    ("root", None, [0.0, 100.0, 0.0]),
    ("chest", Some(0), [0.0, 45.0, 0.0]),
    ("lcollar", Some(1), [3.0, 5.0, 0.0]),
    ("rcollar", Some(1), [-3.0, 5.0, 0.0]),
    ("lshoulder", Some(2), [15.0, 0.0, 0.0]),
    ("rshoulder", Some(3), [-15.0, 0.0, 0.0]),
    ("lelbow", Some(4), [28.0, 0.0, 0.0]),
    ("relbow", Some(5), [-28.0, 0.0, 0.0]),
    ("lwrist", Some(6), [25.0, 0.0, 0.0]),
    ("rwrist", Some(7), [-25.0, 0.0, 0.0]),
    ("lhip", Some(0), [9.0, -2.0, 0.0]),
    ("rhip", Some(0), [-9.0, -2.0, 0.0]),
    ("lknee", Some(10), [0.0, -44.0, 0.0]),
    ("rknee", Some(11), [0.0, -44.0, 0.0]),
    ("lankle", Some(12), [0.0, -42.0, 0.0]),
    ("rankle", Some(13), [0.0, -42.0, 0.0]),
];

/// The BVH text of `BODY` under `names`, 4 frames of small rotations. With `all_six`, every joint
/// has position channels too, and they hold its OFFSET (as Maya and MotionBuilder write them),
/// while the OFFSET lines hold `offset_written` instead.
fn bvh(names: &[&str; 16], all_six: bool, offset_written: impl Fn([f64; 3]) -> [f64; 3]) -> String {
    let mut text = String::from("HIERARCHY\n");
    fn channels(six: bool) -> &'static str {
        if six {
            "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        } else {
            "CHANNELS 3 Zrotation Xrotation Yrotation"
        }
    }
    fn write(
        text: &mut String,
        i: usize,
        names: &[&str; 16],
        all_six: bool,
        offset: &dyn Fn([f64; 3]) -> [f64; 3],
        order: &mut Vec<usize>,
    ) {
        let (_, parent, o) = BODY[i];
        order.push(i);
        let o = if parent.is_some() { offset(o) } else { o };
        let keyword = if parent.is_none() { "ROOT" } else { "JOINT" };
        let _ = writeln!(
            text,
            "{keyword} {}\n{{\nOFFSET {} {} {}\n{}",
            names[i],
            o[0],
            o[1],
            o[2],
            channels(all_six || parent.is_none())
        );
        let children: Vec<usize> = (0..BODY.len()).filter(|&c| BODY[c].1 == Some(i)).collect();
        if children.is_empty() {
            text.push_str("End Site\n{\nOFFSET 0 -5 0\n}\n");
        }
        for c in children {
            write(text, c, names, all_six, offset, order);
        }
        text.push_str("}\n");
    }
    let mut order = Vec::new();
    write(&mut text, 0, names, all_six, &offset_written, &mut order);
    let _ = writeln!(text, "MOTION\nFrames: 4\nFrame Time: 0.0083333");
    for f in 0..4 {
        let mut values = Vec::new();
        for &i in &order {
            let (_, parent, o) = BODY[i];
            if parent.is_none() {
                values.extend([f as f64, 0.0, 0.0]);
            } else if all_six {
                values.extend(o);
            }
            let angle = 5.0 * f as f64 + i as f64;
            values.extend([angle, -angle / 2.0, angle / 3.0]);
        }
        let line: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(text, "{}", line.join(" "));
    }
    text
}

/// Bone lengths of `BODY` in metres, which every convention must reproduce.
fn expected_length(segment: Segment) -> f64 {
    match segment {
        Segment::LeftUpperArm | Segment::RightUpperArm => 0.28,
        Segment::LeftForearm | Segment::RightForearm => 0.25,
        Segment::LeftThigh | Segment::RightThigh => 0.44,
        Segment::LeftShin | Segment::RightShin => 0.42,
        Segment::Hips => 0.18,
        // The collars and the spine turn, so these two are not rigid in the test motion.
        Segment::Shoulders | Segment::Torso => f64::NAN,
    }
}

fn assert_lengths(names: &[&str; 16], text: &str, options: &ExtractOptions) {
    let tracks = read_bvh(text, Path::new("rig.bvh")).unwrap();
    let sequence = to_sequence(&tracks, options).unwrap_or_else(|e| panic!("{names:?}: {e}"));
    assert_eq!(sequence.frames.len(), 4);
    assert!((sequence.fps - 120.0).abs() < 1e-9);
    for pose in &sequence.frames {
        for segment in
            [Segment::LeftUpperArm, Segment::RightForearm, Segment::LeftThigh, Segment::RightShin, Segment::Hips]
        {
            let got = pose.segment_length(segment);
            assert!(
                (got - expected_length(segment)).abs() < 1e-9,
                "{segment:?}: {got} m, expected {} m",
                expected_length(segment)
            );
        }
    }
}

const DAZ: [&str; 16] = [
    "hip", "chest", "lCollar", "rCollar", "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand", "lThigh",
    "rThigh", "lShin", "rShin", "lFoot", "rFoot",
];

/// A BVH written from a CMU ASF: each joint is named after the bone that starts there.
const ASF_BVH: [&str; 16] = [
    "hip",
    "thorax",
    "lclavicle",
    "rclavicle",
    "lhumerus",
    "rhumerus",
    "lradius",
    "rradius",
    "lwrist",
    "rwrist",
    "lfemur",
    "rfemur",
    "ltibia",
    "rtibia",
    "lfoot",
    "rfoot",
];

#[test]
fn daz_friendly_rig_is_detected() {
    assert_lengths(&DAZ, &bvh(&DAZ, false, |o| o), &ExtractOptions::default());
}

#[test]
fn bvh_written_from_an_asf_takes_joints_at_bone_starts() {
    // In an AMC file `lfemur` is the knee (its bone's far end); here it is the hip. The ASF's own
    // `lhipjoint` bone sits between the root and the hip, as cmu-asf-bvh/ files have it.
    let mut names = ASF_BVH;
    assert_lengths(&names, &bvh(&names, false, |o| o), &ExtractOptions::default());
    // Without the `lhipjoint`/`lowerback` markers the names still decide, and the error for an
    // unknown rig lists the file's joints so that a map can be written.
    names[10] = "LeftUpLegX";
    let err =
        to_sequence(&read_bvh(&bvh(&names, false, |o| o), Path::new("x.bvh")).unwrap(), &ExtractOptions::default())
            .unwrap_err();
    assert!(err.contains("--joint-map") && err.contains("LeftUpLegX") && err.contains("lradius"), "{err}");
}

#[test]
fn six_channel_children_replace_their_offset() {
    // Every joint with 6 channels that hold its translation; the OFFSETs written are the same
    // translation (as Maya writes them) or garbage: either way the bones must not be doubled.
    let map = JointMap::from_json_str(
        &serde_json::json!({
            "left_shoulder": "lshoulder", "right_shoulder": "rshoulder", "left_elbow": "lelbow", "right_elbow": "relbow",
            "left_wrist": "lwrist", "right_wrist": "rwrist", "left_hip": "lhip", "right_hip": "rhip",
            "left_knee": "lknee", "right_knee": "rknee", "left_ankle": "lankle", "right_ankle": "rankle",
        })
        .to_string(),
        Path::new("map.json"),
    )
    .unwrap();
    let options = ExtractOptions { joint_map: Some(map), ..ExtractOptions::default() };
    let names = BODY.map(|j| j.0);
    assert_lengths(&names, &bvh(&names, true, |o| o), &options);
    assert_lengths(&names, &bvh(&names, true, |o| o.map(|v| 3.0 * v + 7.0)), &options);
    // The root keeps OFFSET + channels: its 100 cm height and the channel's x motion.
    let tracks = read_bvh(&bvh(&names, true, |o| o), Path::new("six.bvh")).unwrap();
    assert_eq!(tracks.position(3, 0), [3.0, 100.0, 0.0]);
}
