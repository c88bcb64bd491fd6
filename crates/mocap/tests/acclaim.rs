//! ASF/AMC reader: forward kinematics against poses worked out by hand, and the two
//! shared real-data pairs (skipped when the data folder is absent).

use std::path::{Path, PathBuf};

use pointlight_mocap::acclaim::{
    metres_per_unit, parse_amc, parse_asf, read_asf_amc, Skeleton, AMC_DEFAULT_FPS, CENTIMETRE, INCH,
};
use pointlight_mocap::NamedTracks;

fn fixture(name: &str) -> (String, PathBuf) {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/asf-amc")).join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (text, path)
}

fn read_pair(asf: &(String, PathBuf), amc: &(String, PathBuf)) -> NamedTracks {
    read_asf_amc(&asf.0, &asf.1, &amc.0, &amc.1).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_close(tracks: &NamedTracks, frame: usize, name: &str, expected: [f64; 3]) {
    let joint = tracks.names.iter().position(|n| n == name).unwrap();
    let got = tracks.position(frame, joint);
    let off = (0..3).map(|i| (got[i] - expected[i]).abs()).fold(0.0, f64::max);
    assert!(off < 1e-9, "frame {frame} {name}: got {got:?}, expected {expected:?}");
}

#[test]
fn bent_elbow_matches_hand_worked_poses() {
    let tracks = read_pair(&fixture("bent-elbow.asf"), &fixture("bent-elbow.amc"));
    assert_eq!(tracks.names, ["root", "clavicle", "humerus", "radius"]);
    assert_eq!(tracks.frame_count(), 4);
    assert_eq!(tracks.fps, AMC_DEFAULT_FPS);
    // Frame 1, rest: the arm lies along +x from the clavicle's end (direction 2 0 0 is normalised).
    assert_close(&tracks, 0, "root", [0.0, 0.0, 0.0]);
    assert_close(&tracks, 0, "clavicle", [0.0, 1.0, 0.0]);
    assert_close(&tracks, 0, "humerus", [3.0, 1.0, 0.0]);
    assert_close(&tracks, 0, "radius", [5.0, 1.0, 0.0]);
    // Frame 2: radius rz 90 turns about its local z, which `axis 90 0 0` maps to world -y:
    // the forearm (2,0,0) goes to (0,0,2). Without the axis it would go to (0,2,0).
    assert_close(&tracks, 1, "humerus", [3.0, 1.0, 0.0]);
    assert_close(&tracks, 1, "radius", [3.0, 1.0, 2.0]);
    // Frame 3: the same elbow, humerus rz 90 (upper arm to +y), then the root turns
    // RY 90 ((x,y,z) -> (z,y,-x)) and moves to (10,20,30).
    assert_close(&tracks, 2, "root", [10.0, 20.0, 30.0]);
    assert_close(&tracks, 2, "clavicle", [10.0, 21.0, 30.0]);
    assert_close(&tracks, 2, "humerus", [10.0, 24.0, 30.0]);
    assert_close(&tracks, 2, "radius", [12.0, 24.0, 30.0]);
    // Frame 4: humerus rx 90 then rz 90 (dof order): rx leaves the arm on x, rz lifts it
    // to +y; the straight forearm follows. Applied the other way round it would point to +z.
    assert_close(&tracks, 3, "humerus", [0.0, 4.0, 0.0]);
    assert_close(&tracks, 3, "radius", [0.0, 6.0, 0.0]);
}

#[test]
fn radians_and_omitted_bones() {
    let asf = fixture("bent-elbow.asf");
    // Not fully specified: the humerus is left out of frame 1 and has zero motion.
    let amc = ":RADIANS\n1\nroot 0 0 0 0 0 0\nradius 1.5707963267948966\n";
    let tracks = read_asf_amc(&asf.0, &asf.1, amc, Path::new("rad.amc")).unwrap();
    assert_close(&tracks, 0, "humerus", [3.0, 1.0, 0.0]);
    assert_close(&tracks, 0, "radius", [3.0, 1.0, 2.0]);
}

#[test]
fn skeleton_fields_are_parsed() {
    let (text, path) = fixture("bent-elbow.asf");
    let skeleton = parse_asf(&text, &path).unwrap();
    assert_eq!(skeleton.name.as_deref(), Some("bent-elbow"));
    assert_eq!(skeleton.version.as_deref(), Some("1.10"));
    let radius = &skeleton.bones[skeleton.bone_index("radius").unwrap()];
    assert_eq!(radius.limits, [(-10.0, 170.0)]);
    assert_eq!(radius.parent, skeleton.bone_index("humerus"));
    assert!((radius.axis[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert_eq!(skeleton.bones[skeleton.bone_index("humerus").unwrap()].limits.len(), 3);
    assert_eq!(skeleton.channel_count(), 6 + 3 + 1);
    let (amc, amc_path) = fixture("bent-elbow.amc");
    let motion = parse_amc(&amc, &amc_path, &skeleton).unwrap();
    assert_eq!((motion.frames, motion.first_frame), (4, 1));
    assert!((motion.frame(2)[4] - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "root RY in radians");
}

#[test]
fn stated_frame_rate_overrides_the_default() {
    let asf = fixture("bent-elbow.asf");
    let amc = "# exported at 60 fps\n1\nroot 0 0 0 0 0 0\n";
    let tracks = read_asf_amc(&asf.0, &asf.1, amc, Path::new("a.amc")).unwrap();
    assert_eq!(tracks.fps, 60.0);
}

fn shared(relative: &str) -> Option<(String, PathBuf)> {
    let path = pointlight_testkit::shared_file(&format!("asf-amc/{relative}"))?;
    Some((std::fs::read_to_string(&path).unwrap(), path))
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// Every bone keeps its ASF length in every frame; returns the parsed skeleton.
fn check_bone_lengths(asf: &(String, PathBuf), tracks: &NamedTracks) -> Skeleton {
    let skeleton = parse_asf(&asf.0, &asf.1).unwrap();
    for frame in 0..tracks.frame_count() {
        for (b, bone) in skeleton.bones.iter().enumerate() {
            let start = tracks.position(frame, bone.parent.map_or(0, |p| p + 1));
            let length = distance(start, tracks.position(frame, b + 1));
            assert!((length - bone.length).abs() < 1e-9 * (1.0 + bone.length), "frame {frame} {}", bone.name);
        }
    }
    skeleton
}

/// Distance in metres between two tracks' positions in frame 0.
fn segment(tracks: &NamedTracks, from: &str, to: &str) -> f64 {
    let index = |name: &str| tracks.names.iter().position(|n| n == name).unwrap();
    distance(tracks.position(0, index(from)), tracks.position(0, index(to))) * tracks.metres_per_unit.unwrap()
}

/// Height of the body in frame 0: extent along the file's up axis (y in both samples).
fn height(tracks: &NamedTracks) -> f64 {
    let ys: Vec<f64> = (0..tracks.names.len()).map(|j| tracks.position(0, j)[1]).collect();
    let span = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - ys.iter().cloned().fold(f64::INFINITY, f64::min);
    span * tracks.metres_per_unit.unwrap()
}

/// Right-handed and unreflected: with y up and the toes pointing forward, the
/// left hip lies on the side of up × forward.
fn assert_left_is_left(tracks: &NamedTracks, left_hip: &str, right_hip: &str, ankle: &str, toe: &str) {
    let at = |name: &str| tracks.position(0, tracks.names.iter().position(|n| n == name).unwrap());
    let forward = [0, 1, 2].map(|i| at(toe)[i] - at(ankle)[i]);
    let left_axis = [forward[2], 0.0, -forward[0]]; // (0,1,0) × forward
    let across = [0, 1, 2].map(|i| at(left_hip)[i] - at(right_hip)[i]);
    assert!((0..3).map(|i| across[i] * left_axis[i]).sum::<f64>() > 0.0);
}

#[test]
fn cmu_vicon_walk() {
    let (Some(asf), Some(amc)) = (shared("cmu-vicon-walk/walk.asf"), shared("cmu-vicon-walk/walk_01.amc")) else {
        return;
    };
    let tracks = read_pair(&asf, &amc);
    assert_eq!(tracks.frame_count(), 343);
    assert_eq!(tracks.fps, 120.0);
    assert!((tracks.metres_per_unit.unwrap() - INCH / 0.45).abs() < 1e-15);
    let skeleton = check_bone_lengths(&asf, &tracks);
    assert_eq!(metres_per_unit(&skeleton), tracks.metres_per_unit.unwrap());
    let h = height(&tracks);
    assert!((1.5..2.0).contains(&h), "height {h} m");
    assert_left_is_left(&tracks, "lhipjoint", "rhipjoint", "lfoot", "ltoes");
    for (name, from, to) in [
        ("shoulders", "lclavicle", "rclavicle"),
        ("left_upper_arm", "lclavicle", "lhumerus"),
        ("left_forearm", "lhumerus", "lradius"),
        ("right_upper_arm", "rclavicle", "rhumerus"),
        ("right_forearm", "rhumerus", "rradius"),
        ("hips", "lhipjoint", "rhipjoint"),
        ("left_thigh", "lhipjoint", "lfemur"),
        ("left_shin", "lfemur", "ltibia"),
        ("right_thigh", "rhipjoint", "rfemur"),
        ("right_shin", "rfemur", "rtibia"),
    ] {
        println!("cmu {name}: {:.3} m", segment(&tracks, from, to));
    }
    println!("cmu height (frame 1): {h:.3} m");
}

#[test]
fn endorphin_walk() {
    let (Some(asf), Some(amc)) = (shared("endorphin-walk/skeleton.asf"), shared("endorphin-walk/walking.amc")) else {
        return;
    };
    let tracks = read_pair(&asf, &amc);
    assert_eq!(tracks.frame_count(), 1741);
    assert_eq!(tracks.fps, AMC_DEFAULT_FPS);
    // `length 0.01` counts centimetres: the file is in metres.
    assert!((tracks.metres_per_unit.unwrap() - 1.0).abs() < 1e-15);
    check_bone_lengths(&asf, &tracks);
    let h = height(&tracks);
    assert!((1.5..2.0).contains(&h), "height {h} m");
    assert_left_is_left(&tracks, "LeftHipJoint_dum", "RightHipJoint_dum", "LeftAnkleJoint", "LeftMidFootJoint");
    for (name, from, to) in [
        ("shoulders", "LeftClavicleJoint", "RightClavicleJoint"),
        ("left_upper_arm", "LeftClavicleJoint", "LeftShoulderJoint"),
        ("left_forearm", "LeftShoulderJoint", "LeftForearmTwistJoint"),
        ("right_upper_arm", "RightClavicleJoint", "RightShoulderJoint"),
        ("right_forearm", "RightShoulderJoint", "RightForearmTwistJoint"),
        ("hips", "LeftHipJoint_dum", "RightHipJoint_dum"),
        ("left_thigh", "LeftHipJoint_dum", "LeftHipJoint"),
        ("left_shin", "LeftHipJoint", "LeftKneeJoint"),
        ("right_thigh", "RightHipJoint_dum", "RightHipJoint"),
        ("right_shin", "RightHipJoint", "RightKneeJoint"),
    ] {
        println!("endorphin {name}: {:.3} m", segment(&tracks, from, to));
    }
    println!("endorphin height (frame 1): {h:.3} m");
}

#[test]
fn root_position_orientation_and_translation_dofs() {
    let asf = "\
:units
  length 1
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 1 2 3
  orientation 0 0 90
:bonedata
  begin
    name arm
    direction 1 0 0
    length 2
    axis 90 0 0 XYZ
    dof ty l
  end
:hierarchy
  begin
    root arm
  end
";
    let amc = "1\nroot 10 0 0 0 0 0\narm 1 0.5\n2\nroot 0 0 0 90 0 0\narm 0 0\n";
    let tracks = read_asf_amc(asf, Path::new("t.asf"), amc, Path::new("t.amc")).unwrap();
    // Frame 1: the root translation adds to `position`; `l` lengthens the arm to 2.5 and
    // `ty` moves its end along the local y axis, which `axis 90 0 0` maps to world +z.
    assert_close(&tracks, 0, "root", [11.0, 2.0, 3.0]);
    assert_close(&tracks, 0, "arm", [13.5, 2.0, 4.0]);
    // Frame 2: `orientation 0 0 90` is the root's axis, so RX 90 turns about world y:
    // the arm (2,0,0) goes to (0,0,-2). Without it, RX would leave the arm in place.
    assert_close(&tracks, 1, "root", [1.0, 2.0, 3.0]);
    assert_close(&tracks, 1, "arm", [1.0, 2.0, 1.0]);
}

/// A one-bone skeleton standing `size` file units tall, with `:units length unit`.
fn pole(size: f64, unit: f64) -> Skeleton {
    let asf = format!(
        ":units\n  length {unit}\n:root\n:bonedata\n  begin\n    name pole\n    direction 0 1 0\n    length {size}\n  end\n:hierarchy\n  begin\n    root pole\n  end\n"
    );
    parse_asf(&asf, Path::new("pole.asf")).unwrap()
}

#[test]
fn base_unit_is_the_one_giving_a_human_size() {
    // CMU: 30 units at length 0.45 are 1.69 m in inches (0.67 m in centimetres).
    assert_eq!(metres_per_unit(&pole(30.0, 0.45)), INCH / 0.45);
    // endorphin: 1.8 units at length 0.01 are 1.8 m in centimetres (4.6 m in inches).
    assert_eq!(metres_per_unit(&pole(1.8, 0.01)), CENTIMETRE / 0.01);
    // 170 units at length 1: 1.7 m in centimetres, 4.3 m in inches.
    assert_eq!(metres_per_unit(&pole(170.0, 1.0)), CENTIMETRE);
    // No size at all: the CMU convention.
    assert_eq!(metres_per_unit(&pole(0.0, 1.0)), INCH);
}
