//! `train-prior extract` end to end: fixtures in, pose3d out, and exit code 2 with
//! `path:line: message` on bad input.

use pointlight_skeleton::{pose3d::Document, Joint, Segment, Sequence};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/bvh");

fn fixture(name: &str) -> PathBuf {
    Path::new(FIXTURES).join(name)
}

fn train_prior(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_train-prior")).arg("extract").args(args).output().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn extract_to(input: &Path, output: &Path, extra: &[&str]) -> Sequence {
    let mut args = vec![input.to_str().unwrap(), "--output", output.to_str().unwrap(), "--quiet"];
    args.extend(extra);
    let out = train_prior(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "--quiet prints nothing: {}", stderr(&out));
    Document::read(output).unwrap().to_sequence().unwrap()
}

/// The fixtures' rig in metres, from its OFFSETs (the shoulder line, the hips and the torso bend
/// with the clavicle, hip-joint and spine rotations, so they are not fixed).
const RIG: [(Segment, f64); 8] = [
    (Segment::LeftUpperArm, 0.28),
    (Segment::LeftForearm, 0.25),
    (Segment::RightUpperArm, 0.28),
    (Segment::RightForearm, 0.25),
    (Segment::LeftThigh, 0.45),
    (Segment::LeftShin, 0.42),
    (Segment::RightThigh, 0.45),
    (Segment::RightShin, 0.42),
];

fn assert_rig_in_metres_y_up(sequence: &Sequence) {
    for pose in &sequence.frames {
        for (segment, length) in RIG {
            let got = pose.segment_length(segment);
            assert!((got - length).abs() < 1e-5, "{}: {got}", segment.name());
        }
        let torso = pose.segment_vector(Segment::Torso);
        assert!(torso[1] > 0.3 && torso[1] > torso[0].abs() && torso[1] > torso[2].abs(), "torso {torso:?}");
    }
}

#[test]
fn both_cgspeed_conventions_extract_to_the_same_rig_in_metres_y_up() {
    let dir = tempfile::tempdir().unwrap();
    // MotionBuilder names, centimetres, y up, LF, ZXY rotations.
    let mb = extract_to(&fixture("mb_cm_yup.bvh"), &dir.path().join("mb.json"), &[]);
    assert_eq!(mb.frames.len(), 4);
    assert_eq!(mb.fps, 30.0);
    assert_rig_in_metres_y_up(&mb);
    // 3dsMax names (LeftShoulder is the upper arm there), inches, z up, CRLF and tabs, XYZ rotations.
    let max = extract_to(&fixture("max_in_zup.bvh"), &dir.path().join("max.json"), &[]);
    assert_eq!(max.frames.len(), 3);
    assert_rig_in_metres_y_up(&max);
}

#[test]
fn overrides_replace_detection() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("max_in_zup.bvh");
    let auto = extract_to(&input, &dir.path().join("auto.json"), &[]);
    // Giving the truth changes nothing.
    assert_eq!(extract_to(&input, &dir.path().join("given.json"), &["--units", "in", "--up", "z"]), auto);
    assert_eq!(extract_to(&input, &dir.path().join("number.json"), &["--units", "0.0254"]), auto);
    // Wrong overrides are obeyed: centimetres shrink the body 2.54 times, -x up lays it down.
    let cm = extract_to(&input, &dir.path().join("cm.json"), &["--units", "cm"]);
    let ratio = auto.frames[0].segment_length(Segment::LeftThigh) / cm.frames[0].segment_length(Segment::LeftThigh);
    assert!((ratio - 2.54).abs() < 1e-9, "{ratio}");
    let lying = extract_to(&input, &dir.path().join("x.json"), &["--up", "-x"]);
    let torso = lying.frames[0].segment_vector(Segment::Torso);
    assert!(torso[1].abs() < 0.5 * torso[2].abs(), "{torso:?}");

    // A joint map naming the 3dsMax joints reproduces the detected profile.
    let names = [
        "LeftShoulder",
        "RightShoulder",
        "LeftElbow",
        "RightElbow",
        "LeftWrist",
        "RightWrist",
        "LeftHip",
        "RightHip",
        "LeftKnee",
        "RightKnee",
        "LeftAnkle",
        "RightAnkle",
    ];
    let map: serde_json::Map<String, serde_json::Value> =
        Joint::ALL.iter().zip(names).map(|(j, n)| (j.name().to_string(), n.into())).collect();
    let map_path = dir.path().join("map.json");
    std::fs::write(&map_path, serde_json::to_string_pretty(&map).unwrap()).unwrap();
    let mapped = extract_to(&input, &dir.path().join("mapped.json"), &["--joint-map", map_path.to_str().unwrap()]);
    assert_eq!(mapped, auto);
}

#[test]
fn stdout_is_the_default_output() {
    for extra in [&[][..], &["-o", "-"]] {
        let mut args = vec![fixture("mb_cm_yup.bvh").to_str().unwrap().to_string()];
        args.extend(extra.iter().map(|a| a.to_string()));
        let out = train_prior(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(out.status.success(), "{}", stderr(&out));
        let doc = Document::from_json_str(std::str::from_utf8(&out.stdout).unwrap(), Path::new("stdout")).unwrap();
        assert_eq!(doc.frames.len(), 4);
        assert!(stderr(&out).contains("4 frames"), "{}", stderr(&out));
    }
}

#[test]
fn an_output_that_is_the_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("take.bvh");
    std::fs::copy(fixture("mb_cm_yup.bvh"), &input).unwrap();
    let out = train_prior(&[input.to_str().unwrap(), "-o", input.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("is the input"), "{}", stderr(&out));
    assert_eq!(std::fs::read(&input).unwrap(), std::fs::read(fixture("mb_cm_yup.bvh")).unwrap());
}

#[test]
fn a_folder_is_mirrored_and_bad_files_are_listed_with_exit_code_2() {
    let input = tempfile::tempdir().unwrap();
    let output = tempfile::tempdir().unwrap();
    std::fs::create_dir(input.path().join("a")).unwrap();
    std::fs::copy(fixture("mb_cm_yup.bvh"), input.path().join("a/one.bvh")).unwrap();
    std::fs::copy(fixture("max_in_zup.bvh"), input.path().join("two.BVH")).unwrap();
    std::fs::write(input.path().join("notes.txt"), "not motion").unwrap();
    // A FIFO named like a take is not read (opening it would wait for a writer for ever).
    assert!(Command::new("mkfifo").arg(input.path().join("waits.bvh")).status().unwrap().success());
    let args = [input.path().to_str().unwrap(), "--output", output.path().to_str().unwrap()];

    let out = train_prior(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("extracted 2 files (7 frames)"), "{}", stderr(&out));
    assert_eq!(Document::read(&output.path().join("a/one.pose3d.json")).unwrap().frames.len(), 4);
    assert_eq!(Document::read(&output.path().join("two.pose3d.json")).unwrap().frames.len(), 3);

    let text = std::fs::read_to_string(fixture("mb_cm_yup.bvh")).unwrap();
    let bad = input.path().join("a/bad.bvh");
    std::fs::write(&bad, &text[..text.len() - 30]).unwrap();
    let out = train_prior(&args);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let last_line = text.lines().count();
    assert!(stderr(&out).contains(&format!("{}:{last_line}: frame 3 has", bad.display())), "{}", stderr(&out));
    assert!(stderr(&out).contains("1 of 3 motion files"), "{}", stderr(&out));
    assert!(stderr(&out).contains("(the other 2 are written to"), "{}", stderr(&out));
    assert!(output.path().join("a/one.pose3d.json").exists(), "good files are still written");

    let no_output = train_prior(&[input.path().to_str().unwrap()]);
    assert_eq!(no_output.status.code(), Some(2));
    assert!(stderr(&no_output).contains("--output"), "{}", stderr(&no_output));

    // An output that is a file, or lies under one, is refused before anything is read.
    let file = output.path().join("two.pose3d.json");
    for bad in [file.clone(), file.join("deeper")] {
        let out = train_prior(&[input.path().to_str().unwrap(), "--output", bad.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(stderr(&out).contains("not a folder") && !stderr(&out).contains("bad.bvh"), "{}", stderr(&out));
    }
}

#[test]
fn bad_input_exits_with_code_2_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("mb_cm_yup.bvh")).unwrap();
    let write = |name: &str, body: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, body).unwrap();
        path
    };
    let motion_line = text.lines().position(|l| l == "MOTION").unwrap() + 1;
    let first_frame = motion_line + 3;
    let with_first_frame = |row: String| {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        lines[first_frame - 1] = row;
        lines.join("\n") + "\n"
    };
    let row = text.lines().nth(first_frame - 1).unwrap();
    let nan = with_first_frame(format!("nan{}", &row[row.find(' ').unwrap()..]));
    let far = with_first_frame(format!("1e30{}", &row[row.find(' ').unwrap()..]));
    let short = with_first_frame(row.split_once(' ').unwrap().1.to_string());
    let cut = &text[..text.find("JOINT Spine1").unwrap()];
    let mid_offset = &text[..text.find("LeftLeg").unwrap() + 30];
    let cases: Vec<(PathBuf, String)> = vec![
        (write("truncated.bvh", cut), format!(":{}: file ends inside the HIERARCHY", cut.lines().count())),
        (
            write("cut.bvh", mid_offset),
            format!(
                ":{}: OFFSET needs 3 finite numbers, found \"OFFSET\" (the file ends on this line: truncated?)",
                mid_offset.lines().count()
            ),
        ),
        (write("count.bvh", &short), format!(":{first_frame}: frame 0 has 65 values, expected 66")),
        (write("nan.bvh", &nan), format!(":{first_frame}: ")),
        (write("nomotion.bvh", &text.replace("MOTION", "MOTIO")), format!(":{motion_line}: expected MOTION")),
        (
            write("noframes.bvh", &text.replace("Frames: 4", "Frames:")),
            format!(":{}: expected \"Frames: <value>\"", motion_line + 1),
        ),
        (write("unknown.bvh", &text.replace("LeftForeArm", "LeftElbow")), ": no joint-name profile fits".into()),
        // Once exit 1 blaming the output (an fps of inf), and a panic or an abort for the counts.
        (
            write("tiny.bvh", &text.replace("Frame Time: 0.033333", "Frame Time: 5e-324")),
            format!(":{}: Frame Time: needs 0.0001 to 10 s (0.1 to 10000 fps)", motion_line + 2),
        ),
        (
            write("forged.bvh", &text.replace("Frames: 4", "Frames: 18446744073709551615")),
            format!(
                ":{}: file ends after 4 of the 18446744073709551615 frames declared by Frames:",
                text.lines().count()
            ),
        ),
        (
            write("abort.bvh", &text.replace("Frames: 4", "Frames: 1000000000000")),
            format!(":{}: file ends after 4 of the 1000000000000 frames declared by Frames:", text.lines().count()),
        ),
        (write("zeros.bvh", &"\0".repeat(1 << 16)), ": a NUL byte at offset 0".into()),
        (write("far.bvh", &far), ": frame 0: joint left_shoulder: x must be within ±10000 m".into()),
        (dir.path().join("missing.bvh"), ": No such file".into()),
    ];
    for (path, needle) in cases {
        let out = train_prior(&[path.to_str().unwrap(), "--quiet"]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", path.display());
        assert!(
            err.contains(&format!("{}{needle}", path.display())),
            "{}: expected {needle:?} in {err}",
            path.display()
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(out.stdout.is_empty(), "no partial output on stdout");
    }

    let map = write("map.json", r#"{"left_shoulder": "LeftArm", "right_shoulder": "RightArm"}"#);
    let out = train_prior(&[fixture("mb_cm_yup.bvh").to_str().unwrap(), "--joint-map", map.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("does not cover left_elbow, right_elbow, left_wrist"), "{}", stderr(&out));

    for flags in [["--units", "furlongs"], ["--up", "w"]] {
        let out = train_prior(&[fixture("mb_cm_yup.bvh").to_str().unwrap(), flags[0], flags[1]]);
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
    }
    let target = dir.path().join("out.json");
    let out = train_prior(&[dir.path().join("count.bvh").to_str().unwrap(), "--output", target.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!target.exists(), "no output file on bad input");
}

mod common;

#[test]
fn a_zip_is_mirrored_like_a_folder_and_bad_members_name_archive_member_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let asf_amc = Path::new(FIXTURES).join("../asf-amc");
    let bvh = std::fs::read(fixture("mb_cm_yup.bvh")).unwrap();
    let asf = std::fs::read(asf_amc.join("cmu-walk.asf")).unwrap();
    let amc = std::fs::read(asf_amc.join("cmu-walk_01.amc")).unwrap();
    let zip = dir.path().join("x.zip");
    let good: Vec<(&str, &[u8])> = vec![("a/one.bvh", &bvh), ("w/cmu-walk.asf", &asf), ("w/cmu-walk_01.amc", &amc)];
    common::write_zip(&zip, &good, false);
    let out = dir.path().join("out");
    let run = |extra: &[&str]| {
        let mut args = vec![zip.to_str().unwrap(), "--output", out.to_str().unwrap()];
        args.extend(extra);
        train_prior(&args)
    };
    let fps_of = |relative: &str| Document::read(&out.join(relative)).unwrap().to_sequence().unwrap().fps;

    let o = run(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("extracted 2 files (7 frames)"), "{}", stderr(&o));
    assert_eq!((fps_of("a/one.pose3d.json"), fps_of("w/cmu-walk_01.pose3d.json")), (30.0, 120.0));

    let o = run(&["--fps", "24", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!((fps_of("a/one.pose3d.json"), fps_of("w/cmu-walk_01.pose3d.json")), (24.0, 24.0));

    let rates = dir.path().join("rates.txt");
    std::fs::write(&rates, "# the BVH lies\na/*.bvh 50\n").unwrap();
    let o = run(&["--frame-rates", rates.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 files had their frame rate overridden"), "{}", stderr(&o));
    assert_eq!((fps_of("a/one.pose3d.json"), fps_of("w/cmu-walk_01.pose3d.json")), (50.0, 120.0));
    std::fs::write(&rates, "a/*.bvh 50\na/[.bvh 60\n").unwrap();
    let o = run(&["--frame-rates", rates.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(&format!("{}:2: bad glob", rates.display())), "{}", stderr(&o));
    for bad in ["0", "NaN", "-1", "inf", "5e-324", "1e308"] {
        assert_eq!(run(&["--fps", bad]).status.code(), Some(2), "--fps {bad}");
    }

    // A member that does not parse: archive, member and line; the good members are still written.
    let text = String::from_utf8(bvh.clone()).unwrap();
    let cut = &text[..text.len() - 30];
    let mut members = good.clone();
    members.push(("a/bad.bvh", cut.as_bytes()));
    common::write_zip(&zip, &members, false);
    std::fs::remove_dir_all(&out).unwrap();
    let o = run(&["--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let line = text.lines().count();
    assert!(stderr(&o).contains(&format!("{}:a/bad.bvh:{line}: frame 3 has", zip.display())), "{}", stderr(&o));
    assert!(out.join("a/one.pose3d.json").exists());

    // A corrupt member (a flipped byte of a stored file fails its CRC) names archive and member.
    common::write_zip(&zip, &[("a/one.bvh", &bvh)], true);
    let mut bytes = std::fs::read(&zip).unwrap();
    let at = bytes.windows(6).position(|w| w == b"OFFSET").unwrap();
    bytes[at] = b'o';
    std::fs::write(&zip, &bytes).unwrap();
    let o = run(&["--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}:a/one.bvh: ", zip.display())), "{}", stderr(&o));
    assert!(stderr(&o).to_lowercase().contains("checksum"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn escape_sequences_in_member_names_are_shown_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let zip = dir.path().join("dump.zip");
    // A member name that would clear the screen and retitle the terminal if printed raw.
    common::write_zip(&zip, &[("\u{1b}]0;pwned\u{7}\u{1b}[2Jtake.bvh", b"HIERARCHY\nnonsense\n")], false);
    let out = train_prior(&[zip.to_str().unwrap(), "-o", dir.path().join("poses").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(!out.stderr.contains(&0x1b) && !out.stderr.contains(&0x07), "{:?}", stderr(&out));
    assert!(stderr(&out).contains("\\u{1b}]0;pwned\\u{7}\\u{1b}[2Jtake.bvh"), "{}", stderr(&out));
}
