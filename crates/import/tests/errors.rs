//! Bad detector output: an error naming the file and the place, never a panic.

use pointlight_import::{import, Format, OpenPoseModel, Options};
use std::path::Path;

/// The 33 MediaPipe landmarks of one person as JSON objects, with `edit` applied to landmark 3.
fn landmarks(count: usize, edit: &str) -> String {
    let items: Vec<String> = (0..count)
        .map(|k| {
            if k == 3 && !edit.is_empty() {
                edit.to_string()
            } else {
                format!("{{\"x\": 0.{k}, \"y\": 0.5, \"visibility\": 0.9}}")
            }
        })
        .collect();
    format!("[{}]", items.join(", "))
}

fn keypoints(numbers: usize) -> String {
    (0..numbers)
        .map(|k| if k % 3 == 2 { "0.9".to_string() } else { format!("{}", 10 + k) })
        .collect::<Vec<_>>()
        .join(", ")
}

fn expect(format: Format, name: &str, text: &str, options: &Options, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let e = import(format, &path, options).expect_err(text).to_string();
    assert!(e.contains(name), "the file is not named: {e}");
    for needle in needles {
        assert!(e.contains(needle), "{needle:?} not in {e:?}");
    }
}

#[test]
fn openpose_faults_name_the_file_and_the_person() {
    let op = Format::OpenPose(None);
    let o = Options::default();
    let name = "v_000000000004_keypoints.json";
    let person = |k: &str| {
        format!(
            "{{\"version\": 1.3, \"people\": [{{\"pose_keypoints_2d\": [{}]}}, {{\"pose_keypoints_2d\": [{k}]}}]}}",
            keypoints(75)
        )
    };
    expect(
        op,
        name,
        &person(&keypoints(70)),
        &o,
        &["person 1: pose_keypoints_2d has 70 numbers: expected 75 (BODY_25) or 54 (COCO-18)"],
    );
    expect(
        op,
        name,
        &person(&keypoints(75).replacen("11", "\"abc\"", 1)),
        &o,
        &["person 1: pose_keypoints_2d[1] is not a number: \"abc\""],
    );
    expect(op, name, &person(&keypoints(75).replacen("11", "NaN", 1)), &o, &["line 1, column"]);
    expect(
        op,
        name,
        &person(&keypoints(75).replacen("0.9", "1.5", 1)),
        &o,
        &["person 1: the confidence of keypoint 0 must be in [0, 1], got 1.5"],
    );
    expect(
        op,
        name,
        &person(&keypoints(75).replacen("11", "null", 1)),
        &o,
        &["person 1: pose_keypoints_2d[1] is not a number: null"],
    );
    expect(op, name, "{\"version\": 1.3}", &o, &["expected an object with a \"people\" list"]);
    expect(op, name, "", &o, &["line 1, column 0"]);
    expect(op, name, "{\"people\": [{\"pose_keypoints_2d\": [1, 2, 0.5]", &o, &["line 1"]);
    expect(
        Format::OpenPose(Some(OpenPoseModel::Coco18)),
        name,
        &person(&keypoints(75)),
        &o,
        &["person 0: pose_keypoints_2d has 75 numbers, COCO-18 needs 54"],
    );
    // People everywhere but none detected at all: no output.
    expect(op, name, "{\"people\": []}", &o, &["no person detected in any frame"]);

    let dir = tempfile::tempdir().unwrap();
    let e = import(op, dir.path(), &o).unwrap_err().to_string();
    assert!(e.contains("holds no *_keypoints.json files"), "{e}");
    let e = import(op, &dir.path().join("absent_keypoints.json"), &o).unwrap_err().to_string();
    assert!(e.contains("absent_keypoints.json"), "{e}");
}

#[test]
fn every_keypoint_is_range_checked_and_a_cut_long_csv_is_refused() {
    let o = Options { image_size: Some([640.0, 480.0]), ..Options::default() };
    // Keypoint 0 (the nose) is none of our joints; at 1e308 it made its person the largest.
    let far = keypoints(75).replacen("10", "1e308", 1);
    let frame = format!("{{\"version\": 1.3, \"people\": [{{\"pose_keypoints_2d\": [{far}]}}]}}");
    expect(
        Format::OpenPose(None),
        "v_000000000004_keypoints.json",
        &frame,
        &o,
        &["keypoint 0: x must be within ±1000000 px, got 1e308"],
    );
    let result = format!(
        "[{{\"image_id\": 11, \"category_id\": 1, \"keypoints\": [{}]}}]",
        keypoints(51).replacen("10", "1e308", 1)
    );
    expect(Format::Coco, "r.json", &result, &o, &["keypoint 0: x must be within ±1000000 px, got 1e308"]);
    let landmark = |k: usize, x: &str| format!("0,{k},{x},0.5,0,0.9\n");
    let wide_of_range: String = (0..33).map(|k| landmark(k, if k == 0 { "1e308" } else { "0.5" })).collect();
    let long = format!("frame,landmark,x,y,z,visibility\n{wide_of_range}");
    expect(Format::MediaPipe, "l.csv", &long, &o, &["line 2", "landmark 0: x must be within ±1000 image widths"]);
    // Cut at a line boundary: 10 of 33 landmarks, as the JSON form with 32 is refused.
    let cut: String = (0..10).map(|k| landmark(k, "0.5")).collect();
    let cut = format!("frame,landmark,x,y,z,visibility\n{cut}");
    expect(
        Format::MediaPipe,
        "l.csv",
        &cut,
        &o,
        &["frame 0, person 0 has 10 of the 33 landmarks (landmark 10 is missing)"],
    );
}

#[test]
fn a_key_given_twice_is_refused_not_overwritten() {
    // The last value won: a second `people` key replaced the first, a second `image_id` moved
    // a detection to another frame.
    let o = Options::default();
    let person = format!("{{\"pose_keypoints_2d\": [{}]}}", keypoints(75));
    let twice = format!("{{\"version\": 1.3, \"people\": [{person}],\n\"people\": []}}");
    expect(
        Format::OpenPose(None),
        "v_000000000004_keypoints.json",
        &twice,
        &o,
        &["line 2", "\"people\" is given twice"],
    );
    let result =
        format!("[{{\"image_id\": 11, \"category_id\": 1,\n\"image_id\": 12, \"keypoints\": [{}]}}]", keypoints(51));
    expect(Format::Coco, "r.json", &result, &o, &["line 2", "\"image_id\" is given twice"]);
}

#[test]
fn coco_faults_name_the_entry_and_the_image() {
    let o = Options::default();
    let result =
        |image: &str, kps: &str| format!("{{\"image_id\": {image}, \"category_id\": 1, \"keypoints\": [{kps}]}}");
    let list = |a: String, b: String| format!("[{a},\n{b}]");
    expect(
        Format::Coco,
        "r.json",
        &list(result("11", &keypoints(51)), result("12", &keypoints(48))),
        &o,
        &["result 1 (image 12): keypoints has 48 numbers, expected 51"],
    );
    expect(
        Format::Coco,
        "r.json",
        &list(result("11", &keypoints(51)), result("-3", &keypoints(51))),
        &o,
        &["result 1: image_id must be a non-negative integer, got -3"],
    );
    expect(
        Format::Coco,
        "r.json",
        &list(result("11", &keypoints(51)), result("12", &keypoints(51).replacen("0.9", "6", 1))),
        &o,
        &["result 1 (image 12): the score of keypoint 0 must be in [0, 1], got 6.0"],
    );
    expect(Format::Coco, "r.json", "[{\"image_id\": 1, \"keypoints\": [1, 2]], \"bbox\": 3}]", &o, &["line 1, column"]);
    let bbox = format!("[{{\"image_id\": 1, \"keypoints\": [{}], \"bbox\": [1, 2, 3]}}]", keypoints(51));
    expect(Format::Coco, "r.json", &bbox, &o, &["result 0 (image 1): bbox has 3 numbers, expected 4"]);
    expect(Format::Coco, "r.json", "[]", &o, &["no frames in the input"]);
    expect(Format::Coco, "r.json", "{\"images\": []}", &o, &["expected a COCO results list"]);
    let dataset = |images: &str, v: &str| {
        format!(
            "{{\"images\": [{images}], \"annotations\": [{{\"image_id\": 11, \"keypoints\": [{}]}}]}}",
            keypoints(51).replace("0.9", v)
        )
    };
    let two = "{\"id\": 11, \"width\": 640, \"height\": 480}, {\"id\": 12, \"width\": 640, \"height\": 360}";
    expect(
        Format::Coco,
        "d.json",
        &dataset(two, "2"),
        &o,
        &["images[1]: image 12 is 640 x 360 but image 11 is 640 x 480"],
    );
    expect(
        Format::Coco,
        "d.json",
        &dataset("{\"id\": 11}", "3"),
        &o,
        &["annotation 0 (image 11): the visibility of keypoint 0 must be 0, 1 or 2, got 3.0"],
    );
    expect(
        Format::Coco,
        "d.json",
        &dataset("{\"id\": 12}", "2"),
        &o,
        &["annotation 0 (image 11): the image is not in the images table"],
    );
    // Once written as "image_size": [-10, 0], which reconstruct then refused.
    expect(
        Format::Coco,
        "d.json",
        &dataset("{\"id\": 11, \"width\": -10, \"height\": 0}", "2"),
        &o,
        &["images[0]: the width must be 1 to 100000 px, got -10.0"],
    );
    expect(
        Format::Coco,
        "d.json",
        &dataset("{\"id\": 11, \"width\": 640, \"height\": 1e308}", "2"),
        &o,
        &["images[0]: the height must be 1 to 100000 px, got 1e308"],
    );
    // Once merged into one frame without a word.
    expect(
        Format::Coco,
        "d.json",
        &dataset("{\"id\": 11}, {\"id\": 12}, {\"id\": 11}", "2"),
        &o,
        &["images[2]: image 11 is listed twice (also images[0])"],
    );
    expect(
        Format::Coco,
        "d.json",
        &dataset("{\"id\": \"a/11.jpg\"}, {\"id\": \"b/11.jpg\"}", "2"),
        &o,
        &["images[1]: the image ids \"a/11.jpg\" and \"b/11.jpg\" both name image 11"],
    );
    expect(
        Format::Coco,
        "r.json",
        &list(result("\"a/11.jpg\"", &keypoints(51)), result("\"b/11.png\"", &keypoints(51))),
        &o,
        &["result 1: the image ids \"a/11.jpg\" and \"b/11.png\" both name image 11"],
    );
}

#[test]
fn mediapipe_faults_name_the_frame_or_the_line() {
    let mp = Format::MediaPipe;
    let o = Options { image_size: Some([640.0, 480.0]), ..Options::default() };
    let frames = |l: String| {
        format!(
            "{{\"frames\": [{{\"frame\": 2, \"landmarks\": {}}}, {{\"frame\": 4, \"landmarks\": {l}}}]}}",
            landmarks(33, "")
        )
    };
    expect(mp, "m.json", &frames(landmarks(32, "")), &o, &["frame 4: a person has 32 landmarks, expected 33"]);
    expect(mp, "m.json", &frames(landmarks(33, "{\"x\": 0.5}")), &o, &["frame 4: landmark 3 needs x and y"]);
    expect(
        mp,
        "m.json",
        &frames(landmarks(33, "{\"x\": 0.5, \"y\": \"a\"}")),
        &o,
        &["frame 4: landmark 3: y is not a number: \"a\""],
    );
    expect(
        mp,
        "m.json",
        &frames(landmarks(33, "{\"x\": 0.5, \"y\": 0.5, \"visibility\": 2}")),
        &o,
        &["frame 4: landmark 3: presence or visibility must be in [0, 1], got 2.0"],
    );
    expect(
        mp,
        "m.json",
        &frames(format!("[{}, 7]", landmarks(33, ""))),
        &o,
        &["frame 4: person 1: a person must be a list of 33 landmarks, got 7"],
    );
    expect(
        mp,
        "m.json",
        &frames(landmarks(33, "")).replace("\"frame\": 4", "\"frame\": 1"),
        &o,
        &["frame 1: frame numbers must increase, but frame 1 follows frame 2"],
    );
    expect(
        mp,
        "m.json",
        &frames(landmarks(33, "")).replace("\"frame\": 4", "\"frame\": 4.5"),
        &o,
        &["frames[1]: frame must be a non-negative integer, got 4.5"],
    );
    expect(
        mp,
        "m.json",
        "{\"image_size\": [640], \"frames\": []}",
        &Options::default(),
        &["image_size must be [width, height] in pixels"],
    );
    expect(mp, "m.json", &frames(landmarks(33, "")), &Options::default(), &["gives no image_size"]);
    // Once exit 1, blaming the output file for a non-finite coordinate.
    expect(
        mp,
        "m.json",
        &frames(landmarks(33, "").replace("\"x\": 0.11,", "\"x\": 1e308,")),
        &o,
        &["frame 4: landmark 11: x must be within ±1000 image widths or heights, got 1e308"],
    );
    for (field, bad, needle) in [
        ("image_size", "[1e308, 480]", "image_size: the width must be 1 to 100000 px, got 1e308"),
        ("image_size", "[640, 0]", "image_size: the height must be 1 to 100000 px, got 0.0"),
        ("fps", "5e-324", "fps must be 0.1 to 10000 fps, got 5e-324"),
        ("fps", "1e308", "fps must be 0.1 to 10000 fps, got 1e308"),
    ] {
        let text = format!("{{\"{field}\": {bad}, \"frames\": [{{\"landmarks\": {}}}]}}", landmarks(33, ""));
        expect(mp, "m.json", &text, &o, &[needle]);
    }

    let long = "frame,landmark,x,y,z,visibility\n0,11,0.5,0.5,0,0.9\n";
    expect(mp, "l.csv", &format!("{long}0,12,0.5,0.5,0\n"), &o, &["line 3: 5 fields, but the header has 6"]);
    expect(mp, "l.csv", &format!("{long}0,12,nan,0.5,0,0.9\n"), &o, &["line 3: x: not a finite number: \"nan\""]);
    expect(
        mp,
        "l.csv",
        &format!("{long}0,11,0.5,0.5,0,0.9\n"),
        &o,
        &["line 3: landmark 11 of frame 0, person 0 is given twice"],
    );
    expect(mp, "l.csv", &format!("{long}0,40,0.5,0.5,0,0.9\n"), &o, &["line 3: landmark 40 is out of range"]);
    expect(
        mp,
        "l.csv",
        &format!("{long}x,12,0.5,0.5,0,0.9\n"),
        &o,
        &["line 3: frame must be a non-negative integer, got \"x\""],
    );
    expect(
        mp,
        "l.csv",
        &format!("{long}0,12,0.5,0.5,0,-0.5\n"),
        &o,
        &["line 3: the confidence of landmark 12 must be in [0, 1], got -0.5"],
    );
    expect(mp, "l.csv", "frame,landmark,x,y\n", &o, &["the CSV has a header but no rows"]);
    expect(mp, "l.csv", "frame,landmark,x,z\n0,1,2,3\n", &o, &["line 1: a long CSV needs a y column"]);
    expect(mp, "l.csv", "time,a,b\n0,1,2\n", &o, &["line 1: unknown CSV layout"]);
    expect(mp, "l.csv", "", &o, &["the file is empty"]);
    let wide_header: Vec<String> = (0..33).filter(|k| *k != 17).map(|k| format!("x{k},y{k}")).collect();
    expect(
        mp,
        "w.csv",
        &format!("frame,{},x17\n", wide_header.join(",")),
        &o,
        &["line 1: a wide CSV with x0 needs a column y17"],
    );
}

#[test]
fn truncated_and_mangled_fixtures_never_panic() {
    let fixtures = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/import"));
    let o = Options { image_size: Some([640.0, 480.0]), ..Options::default() };
    let files = [
        (Format::OpenPose(None), "openpose-body25/video_000000000001_keypoints.json"),
        (Format::OpenPose(None), "openpose-coco18/clip_000000000007_keypoints.json"),
        (Format::Coco, "coco-results.json"),
        (Format::Coco, "coco-dataset.json"),
        (Format::MediaPipe, "mediapipe.json"),
        (Format::MediaPipe, "mediapipe-long.csv"),
        (Format::MediaPipe, "mediapipe-wide.csv"),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (format, name) in files {
        let text = std::fs::read_to_string(fixtures.join(name)).unwrap();
        let path = dir.path().join(Path::new(name).file_name().unwrap());
        // Cuts at many places, and single characters replaced by ones that change meaning.
        let step = (text.len() / 60).max(1);
        for at in (0..text.len()).step_by(step) {
            for variant in [
                text[..at].to_string(),
                format!("{}{}{}", &text[..at], ["-", ",", "]", "x", "9e9"][at % 5], &text[at + 1..]),
            ] {
                std::fs::write(&path, &variant).unwrap();
                if let Err(e) = import(format, &path, &o) {
                    assert!(e.to_string().contains(path.file_name().unwrap().to_str().unwrap()), "{e}");
                }
            }
        }
    }
}

#[test]
fn faults_have_kinds() {
    use pointlight_skeleton::InputErrorKind::{Io, Parameter, Syntax, Value};
    let kind = |format: Format, text: &str, options: &Options| {
        pointlight_import::import_text(format, text, Path::new("in.json"), options).unwrap_err().kind()
    };
    let mp = Format::MediaPipe;
    let sized = Options { image_size: Some([640.0, 480.0]), ..Options::default() };
    let long = "frame,landmark,x,y,z,visibility\n0,11,0.5,0.5,0,0.9\n";
    assert_eq!(kind(mp, &format!("{long}0,12,nan,0.5,0,0.9\n"), &sized), Value);
    assert_eq!(kind(mp, &format!("{long}0,12,0.5x,0.5,0,0.9\n"), &sized), Syntax);
    assert_eq!(kind(mp, &format!("{long}0,12,0.5,0.5,0\n"), &sized), Syntax);
    // The option's fault is found before the file's.
    let bad_option = Options { min_confidence: Some(1.5), ..sized };
    assert_eq!(kind(mp, &format!("{long}0,12,nan,0.5,0,0.9\n"), &bad_option), Parameter);
    let complete: String = (0..33).map(|k| format!("0,{k},0.5,0.5,0,0.9\n")).collect();
    assert_eq!(kind(mp, &format!("frame,landmark,x,y,z,visibility\n{complete}"), &Options::default()), Parameter);
    let op = Format::OpenPose(None);
    let frame = format!("{{\"version\": 1.3, \"people\": [{{\"pose_keypoints_2d\": [{}]}}]}}", keypoints(75));
    assert_eq!(kind(op, &frame[..frame.len() - 10], &Options::default()), Syntax);
    assert_eq!(kind(op, &frame.replacen("0.9", "1.5", 1), &Options::default()), Value);
    let missing = import(op, Path::new("/nonexistent/v_keypoints.json"), &Options::default()).unwrap_err();
    assert_eq!(missing.kind(), Io, "{missing}");
}
