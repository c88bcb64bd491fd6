//! Bad BVH input gives an error naming the file and line, never a panic.

use pointlight_mocap::{bvh::read_bvh, read_motion_file, ExtractOptions, JointMap};
use pointlight_skeleton::Joint;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

const FIXTURE: &str = include_str!("../../../tests/fixtures/bvh/mb_cm_yup.bvh");

fn error(text: &str) -> String {
    read_bvh(text, Path::new("bad.bvh")).unwrap_err().to_string()
}

/// 1-based number of the first line starting with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines().position(|l| l.trim_start().starts_with(prefix)).unwrap() + 1
}

fn first_frame_line(text: &str) -> usize {
    line_of(text, "Frame Time:") + 1
}

fn replace_line(text: &str, line: usize, new: &str) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    lines[line - 1] = new;
    lines.join("\n") + "\n"
}

fn assert_error(text: &str, line: usize, needle: &str) {
    let e = error(text);
    assert!(e.starts_with(&format!("bad.bvh:{line}: ")), "expected line {line}: {e}");
    assert!(e.contains(needle), "expected {needle:?}: {e}");
}

#[test]
fn the_fixture_itself_reads() {
    let tracks = read_bvh(FIXTURE, Path::new("mb_cm_yup.bvh")).unwrap();
    assert_eq!(tracks.frame_count(), 4);
}

#[test]
fn truncated_files_say_so() {
    let lines = FIXTURE.lines().count();
    // Cut inside the hierarchy, before MOTION, after the header, and after two of four frames.
    let cut_after = |n: usize| FIXTURE.lines().take(n).collect::<Vec<_>>().join("\n") + "\n";
    assert_error(&cut_after(20), 20, "ends inside the HIERARCHY");
    assert_error(&cut_after(line_of(FIXTURE, "MOTION") - 1), line_of(FIXTURE, "MOTION") - 1, "before the MOTION");
    assert_error(&cut_after(line_of(FIXTURE, "MOTION")), line_of(FIXTURE, "MOTION"), "before the Frames:");
    let first = first_frame_line(FIXTURE);
    assert_error(&cut_after(first + 1), first + 1, "after 2 of the 4 frames");
    // Cut in the middle of the last frame line: that frame has too few values.
    let cut = &FIXTURE[..FIXTURE.len() - 40];
    assert_error(cut, lines, "frame 3 has");
}

#[test]
fn a_frame_with_the_wrong_number_of_values_names_its_line() {
    let line = first_frame_line(FIXTURE) + 2;
    let row = FIXTURE.lines().nth(line - 1).unwrap();
    assert_error(&replace_line(FIXTURE, line, &format!("{row} 1.0")), line, "frame 2 has 67 values, expected 66");
    let short = row.rsplit_once(' ').unwrap().0;
    assert_error(&replace_line(FIXTURE, line, short), line, "frame 2 has 65 values");
    let extra = format!("{FIXTURE}{row}\n");
    assert_error(&extra, FIXTURE.lines().count() + 1, "more frame lines than the 4");
    // A value that is no number: its line once, ours (bvh_anim's own, 0-based, is left out).
    let garbage = row.replacen(' ', " x1 ", 1).replacen(' ', "", 1);
    let e = error(&replace_line(FIXTURE, line, &garbage));
    assert!(e.starts_with(&format!("bad.bvh:{line}: ")) && !e.contains(&format!(": {}: ", line - 1)), "{e}");
}

#[test]
fn nan_and_infinite_values_name_their_line() {
    let line = first_frame_line(FIXTURE) + 1;
    let row = FIXTURE.lines().nth(line - 1).unwrap();
    for bad in ["nan", "NaN", "inf", "-inf", "1e39"] {
        let mut values: Vec<&str> = row.split(' ').collect();
        values[7] = bad;
        let text = replace_line(FIXTURE, line, &values.join(" "));
        let e = error(&text);
        assert!(e.starts_with(&format!("bad.bvh:{line}: ")), "{bad}: {e}");
        assert!(e.contains("finite") || e.contains("number"), "{bad}: {e}");
    }
    let offset = line_of(FIXTURE, "OFFSET");
    assert_error(&replace_line(FIXTURE, offset, "OFFSET 0 nan 0"), offset, "OFFSET needs 3 finite numbers");
}

#[test]
fn missing_motion_header_lines_are_named() {
    let motion = line_of(FIXTURE, "MOTION");
    assert_error(&replace_line(FIXTURE, motion, "MOTON"), motion, "expected MOTION");
    assert_error(&replace_line(FIXTURE, motion + 1, "Frams: 4"), motion + 1, "expected \"Frames: <value>\"");
    assert_error(&replace_line(FIXTURE, motion + 1, "Frames: four"), motion + 1, "whole number");
    assert_error(&replace_line(FIXTURE, motion + 2, "Frame Tim: 0.03"), motion + 2, "Frame Time:");
    for absurd in ["0", "5e-324", "1e308", "-0.01", "NaN"] {
        let text = replace_line(FIXTURE, motion + 2, &format!("Frame Time: {absurd}"));
        assert_error(&text, motion + 2, "Frame Time: needs 0.0001 to 10 s (0.1 to 10000 fps)");
    }
    assert_error("", 1, "empty file");
    assert_error("HIERARCHY\nROOT Hips {\n", 2, "'{' on its own line");
}

#[test]
fn hierarchies_bvh_anim_misreads_are_refused() {
    // A leaf joint without an End Site (bvh_anim silently drops it) is named at its own line.
    let text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\nJOINT B\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0\n";
    assert_error(text, 6, "joint B holds neither a JOINT nor an End Site");
    let twice = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\nJOINT A\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0\n";
    assert_error(twice, 6, "joint A is declared twice (first on line 2)");
    let unbalanced = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\n";
    assert_error(unbalanced, 11, "expected MOTION");
    assert_error(
        &FIXTURE.replacen("CHANNELS 6", "CHANNELS 5", 1),
        line_of(FIXTURE, "CHANNELS"),
        "declares 5 channels but names 6",
    );
    assert_error(&FIXTURE.replacen("Zrotation", "Wrotation", 1), line_of(FIXTURE, "CHANNELS"), "unknown channel");
    assert_error(
        &FIXTURE.replacen("Xrotation", "Zrotation", 1),
        line_of(FIXTURE, "CHANNELS"),
        "channel Zrotation is named twice",
    );
}

/// Every prefix and many corruptions of a valid file: an error or a result, never a panic.
#[test]
fn no_truncation_or_corruption_panics() {
    let path = Path::new("fuzz.bvh");
    for end in (0..FIXTURE.len()).step_by(7) {
        if FIXTURE.is_char_boundary(end) {
            let _ = read_bvh(&FIXTURE[..end], path);
        }
    }
    let tokens = ["{", "}", "End Site", "JOINT X", "ROOT Y", "OFFSET", "CHANNELS 3", "MOTION", "Frames: 9", "", "-"];
    let mut rng = ChaCha8Rng::seed_from_u64(0x2545_f491);
    for _ in 0..400 {
        let mut lines: Vec<&str> = FIXTURE.lines().collect();
        let at = rng.gen_range(0..lines.len());
        lines[at] = tokens[rng.gen_range(0..tokens.len())];
        let _ = read_bvh(&lines.join("\n"), path);
    }
}

#[test]
fn unknown_rigs_and_incomplete_maps_name_the_missing_joints() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("renamed.bvh");
    std::fs::write(&path, FIXTURE.replace("LeftHand", "L_Hand").replace("RightLeg", "R_Shin")).unwrap();
    let e = read_motion_file(&path, None, &ExtractOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with(&path.display().to_string()), "{e}");
    assert!(e.contains("left_wrist (LeftHand)") && e.contains("right_knee (RightLeg)"), "{e}");

    let mut map = JointMap::from_profile(&pointlight_mocap::profile::PROFILES[1]);
    map.names[Joint::LeftWrist.index()] = "L_Hand".into();
    let options = ExtractOptions { joint_map: Some(map), ..Default::default() };
    let e = read_motion_file(&path, None, &options).unwrap_err().to_string();
    assert!(e.contains("right_knee (RightLeg)") && !e.contains("left_wrist"), "{e}");

    let e = read_motion_file(&path, Some(Path::new("skeleton.asf")), &options).unwrap_err().to_string();
    assert!(e.contains("only for AMC"), "{e}");
    let e = read_motion_file(Path::new("motion.fbx"), None, &options).unwrap_err().to_string();
    assert!(e.starts_with("motion.fbx: not a motion file"), "{e}");
}

#[test]
fn a_forged_frame_count_is_an_error_not_an_allocation() {
    // Once `Vec::with_capacity(Frames:)`: "capacity overflow" (exit 101), or an abort (exit 134).
    let motion = line_of(FIXTURE, "MOTION");
    for forged in ["18446744073709551615", "1000000000000"] {
        let text = replace_line(FIXTURE, motion + 1, &format!("Frames: {forged}"));
        let e = error(&text);
        assert!(e.contains(&format!("after 4 of the {forged} frames declared by Frames:")), "{e}");
    }
}
