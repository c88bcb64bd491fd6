//! Forward kinematics of the BVH reader against poses worked out by hand.

use pointlight_mocap::bvh::read_bvh;
use std::path::Path;

/// Four joints: the root and B carry position channels, and each joint has its own rotation order
/// (ZXY, XYZ, YXZ, ZYX). Expected positions below are computed by hand from
/// world = parent_world * (translation, rotation = channel rotations in file order), where the
/// root's translation is OFFSET + its position channels and B's is its position channels alone:
/// a child's position channels replace its OFFSET (B's `0 99 0` must not count), as in files
/// whose every joint has 6 channels.
const HIERARCHY: &str = "HIERARCHY
ROOT A
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT B
  {
    OFFSET 0 99 0
    CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
    JOINT C
    {
      OFFSET 5 0 0
      CHANNELS 3 Yrotation Xrotation Zrotation
      JOINT D
      {
        OFFSET 0 0 2
        CHANNELS 3 Zrotation Yrotation Xrotation
        End Site
        {
          OFFSET 0 0 1
        }
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.04
";

const FRAMES: [&str; 3] = [
    // Root turned 90 degrees about z: x -> y, y -> -x.
    "10 20 30 90 0 0  0 10 0 0 0 0  0 0 0  0 0 0",
    // Root Rz(90) Rx(90) (ZXY order); B at (1, 10, 0) from the root and turned Ry(90).
    "10 20 30 90 90 0  1 10 0 0 90 0  0 0 0  0 0 0",
    // Only C turns: Ry(90) Rx(90) (YXZ order) takes D's offset (0,0,2) to (0,-2,0).
    "0 0 0 0 0 0  0 10 0 0 0 0  90 90 0  0 0 0",
];

/// A, B, C, D and D's End Site, which D turns with it: D's rotation is C's in these frames, so its
/// End Site lies half D's offset from C further along the same direction.
const EXPECTED: [[[f64; 3]; 5]; 3] = [
    [[11.0, 22.0, 33.0], [1.0, 22.0, 33.0], [1.0, 27.0, 33.0], [1.0, 27.0, 35.0], [1.0, 27.0, 36.0]],
    [[11.0, 22.0, 33.0], [11.0, 23.0, 43.0], [6.0, 23.0, 43.0], [6.0, 25.0, 43.0], [6.0, 26.0, 43.0]],
    [[1.0, 2.0, 3.0], [1.0, 12.0, 3.0], [6.0, 12.0, 3.0], [6.0, 10.0, 3.0], [6.0, 9.0, 3.0]],
];

fn file_text() -> String {
    format!("{HIERARCHY}{}\n", FRAMES.join("\n"))
}

fn assert_matches_hand_computation(text: &str) {
    let tracks = read_bvh(text, Path::new("fk.bvh")).unwrap();
    assert_eq!(tracks.names, ["A", "B", "C", "D", "D/End Site"], "End Sites follow the joints");
    assert_eq!(tracks.root_offset, Some([1.0, 2.0, 3.0]));
    assert_eq!(tracks.frame_count(), 3);
    assert!((tracks.fps - 25.0).abs() < 1e-12);
    assert_eq!(tracks.metres_per_unit, None);
    for (frame, expected) in EXPECTED.iter().enumerate() {
        for (joint, want) in expected.iter().enumerate() {
            let got = tracks.position(frame, joint);
            let close = (0..3).all(|i| (got[i] - want[i]).abs() < 1e-9);
            assert!(close, "frame {frame}, joint {}: got {got:?}, expected {want:?}", tracks.names[joint]);
        }
    }
}

#[test]
fn positions_match_hand_computation() {
    assert_matches_hand_computation(&file_text());
}

#[test]
fn tabs_and_crlf_read_the_same() {
    let text = file_text().replace("  ", "\t").replace(' ', " \t").replace('\n', "\r\n");
    assert!(text.contains("\r\n") && text.contains('\t'));
    assert_matches_hand_computation(&text);
}

#[test]
fn a_single_frame_file_reads() {
    let text = format!("{}{}\n", HIERARCHY.replace("Frames: 3", "Frames: 1"), FRAMES[2]);
    let tracks = read_bvh(&text, Path::new("one.bvh")).unwrap();
    assert_eq!(tracks.frame_count(), 1);
    assert_eq!(tracks.position(0, 3), [6.0, 10.0, 3.0]);
}

#[test]
fn rotation_order_matters() {
    // The same three angles in another channel order move D elsewhere: order is not ignored.
    let text =
        file_text().replace("CHANNELS 3 Yrotation Xrotation Zrotation", "CHANNELS 3 Xrotation Yrotation Zrotation");
    let tracks = read_bvh(&text, Path::new("order.bvh")).unwrap();
    // Rx(90) Ry(90) (0,0,2) = Rx (2,0,0) = (2,0,0): D = C + (2,0,0).
    let d = tracks.position(2, 3);
    assert!((d[0] - 8.0).abs() < 1e-9 && (d[1] - 12.0).abs() < 1e-9 && (d[2] - 3.0).abs() < 1e-9, "{d:?}");
}
