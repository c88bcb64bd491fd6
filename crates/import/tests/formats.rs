//! Each reader on the hand-made fixtures of `tests/fixtures/import` (see its `make_fixtures.py`):
//! every one of our 12 joints must get the coordinates and confidence of its source keypoint.

use pointlight_import::{import, import_text, Format, Imported, OpenPoseModel, Options, Person};
use pointlight_skeleton::pose2d::{self, Point};
use pointlight_skeleton::{Joint, JOINT_COUNT};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures")).join(name)
}

/// Person A: frames 0-2 of the walk fixture.
fn person_a(frame: usize) -> [[f64; 2]; JOINT_COUNT] {
    let walk = pose2d::Document::read(&fixture("pose2d/cmu-002-01-walk.pose2d.json")).unwrap();
    walk.frames[frame].complete().unwrap()
}

/// Person B: 0.6 times A about A's mid-hip, 200 px to the right (as in make_fixtures.py).
fn person_b(frame: usize) -> [[f64; 2]; JOINT_COUNT] {
    let a = person_a(frame);
    let c = [0, 1].map(|k| (a[Joint::LeftHip.index()][k] + a[Joint::RightHip.index()][k]) / 2.0);
    let round = |x: f64| (x * 100.0).round() / 100.0;
    a.map(|p| [round(c[0] + 0.6 * (p[0] - c[0]) + 200.0), round(c[1] + 0.6 * (p[1] - c[1]))])
}

/// The fixtures' confidence of joint j.
fn confidence(j: usize) -> f64 {
    ((0.95 - 0.01 * j as f64) * 100.0).round() / 100.0
}

fn run(format: Format, name: &str, options: Options) -> Imported {
    import(format, &fixture(name), &options).unwrap_or_else(|e| panic!("{e}"))
}

/// Every joint of `frame` at `expected` (within `tol` pixels), the listed joints missing.
fn assert_pose(
    frame: &pose2d::Frame,
    expected: &[[f64; 2]; JOINT_COUNT],
    tol: f64,
    missing: &[Joint],
    confidences: Option<fn(usize) -> f64>,
) {
    for (j, p) in frame.points.iter().enumerate() {
        let joint = Joint::ALL[j];
        if missing.contains(&joint) {
            assert_eq!(*p, None, "frame {}: {} should be missing", frame.frame, joint.name());
            continue;
        }
        let p = p.unwrap_or_else(|| panic!("frame {}: {} missing", frame.frame, joint.name()));
        let e = expected[j];
        assert!(
            (p.uv[0] - e[0]).abs() <= tol && (p.uv[1] - e[1]).abs() <= tol,
            "frame {}: {} at {:?}, expected {e:?}",
            frame.frame,
            joint.name(),
            p.uv
        );
        if let Some(c) = confidences {
            assert!(
                (p.confidence.unwrap() - c(j)).abs() < 1e-12,
                "frame {}: {} confidence {:?}",
                frame.frame,
                joint.name(),
                p.confidence
            );
        }
    }
}

#[test]
fn openpose_body25_tracks_the_largest_person_and_drops_faint_joints() {
    let out = run(Format::OpenPose(None), "import/openpose-body25", Options::default());
    let doc = &out.document;
    assert_eq!(doc.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!((doc.fps, doc.image_size), (None, None));
    // Frame 0 lists B first, yet A (the larger) is chosen and followed.
    assert_pose(&doc.frames[0], &person_a(0), 0.0, &[], Some(confidence));
    // A's right wrist has confidence 0.05 in frame 1: below OpenPose's default 0.1.
    assert_pose(&doc.frames[1], &person_a(1), 0.0, &[Joint::RightWrist], Some(confidence));
    assert_pose(&doc.frames[2], &person_a(2), 0.0, &[], Some(confidence));
    assert_eq!((out.empty_frames, out.dropped_points), (0, 1));

    // With no threshold the faint joint stays, with its confidence.
    let all = run(
        Format::OpenPose(None),
        "import/openpose-body25",
        Options { min_confidence: Some(0.0), ..Options::default() },
    );
    assert_eq!(all.document.frames[1].points[Joint::RightWrist.index()].unwrap().confidence, Some(0.05));

    // --person 1: the second detection of each frame, whoever it is; (0, 0, 0) is missing.
    let second = run(
        Format::OpenPose(Some(OpenPoseModel::Body25)),
        "import/openpose-body25",
        Options { person: Person::Index(1), ..Options::default() },
    );
    assert_pose(&second.document.frames[0], &person_a(0), 0.0, &[], None);
    assert_pose(&second.document.frames[1], &person_b(1), 0.0, &[], None);
    assert_pose(&second.document.frames[2], &person_b(2), 0.0, &[Joint::LeftAnkle], None);
}

#[test]
fn openpose_coco18_single_file_takes_its_frame_number_from_the_name() {
    let out =
        run(Format::OpenPose(None), "import/openpose-coco18/clip_000000000007_keypoints.json", Options::default());
    assert_eq!(out.document.frames.len(), 1);
    assert_eq!(out.document.frames[0].frame, 7);
    assert_pose(&out.document.frames[0], &person_a(0), 0.0, &[], Some(confidence));
    // Forcing the other model is an error naming the person and the counts.
    let e =
        import(Format::OpenPose(Some(OpenPoseModel::Body25)), &fixture("import/openpose-coco18"), &Options::default())
            .unwrap_err()
            .to_string();
    assert!(
        e.contains("clip_000000000007_keypoints.json: person 0: pose_keypoints_2d has 54 numbers, BODY_25 needs 75"),
        "{e}"
    );
}

#[test]
fn coco_results_order_images_by_id_and_use_scores() {
    let out = run(Format::Coco, "import/coco-results.json", Options { fps: Some(30.0), ..Options::default() });
    let doc = &out.document;
    assert_eq!(doc.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [11, 12, 13]);
    assert_eq!((doc.fps, doc.image_size), (Some(30.0), None));
    for f in 0..3 {
        assert_pose(&doc.frames[f], &person_a(f), 0.0, &[], Some(confidence));
    }
    let b = run(Format::Coco, "import/coco-results.json", Options { person: Person::Index(1), ..Options::default() });
    assert_pose(&b.document.frames[0], &person_a(0), 0.0, &[], None);
    assert_pose(&b.document.frames[2], &person_b(2), 0.0, &[], None);
}

#[test]
fn coco_dataset_maps_visibility_and_keeps_images_without_people() {
    let out = run(Format::Coco, "import/coco-dataset.json", Options::default());
    let doc = &out.document;
    assert_eq!(doc.image_size, Some([640.0, 480.0]));
    assert_eq!(doc.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [11, 12, 13, 14]);
    let visible = |_: usize| 1.0;
    assert_pose(&doc.frames[0], &person_a(0), 0.0, &[], Some(visible));
    // v = 1 (occluded) is confidence 0.5.
    assert_eq!(doc.frames[1].points[Joint::LeftElbow.index()].unwrap().confidence, Some(0.5));
    assert_pose(&doc.frames[2], &person_a(2), 0.0, &[], Some(visible));
    // Image 14 has no annotation: a frame of nulls keeps the timing.
    assert_eq!(doc.frames[3].points, [None; JOINT_COUNT]);
    assert_eq!(out.empty_frames, 1);
    // v = 0 (not labelled) is missing: B's right knee in image 13.
    let b = run(Format::Coco, "import/coco-dataset.json", Options { person: Person::Index(1), ..Options::default() });
    assert_pose(&b.document.frames[2], &person_b(2), 0.0, &[Joint::RightKnee], None);
    // A threshold above 0.5 drops the occluded joint.
    let strict =
        run(Format::Coco, "import/coco-dataset.json", Options { min_confidence: Some(0.6), ..Options::default() });
    assert_eq!(strict.document.frames[1].points[Joint::LeftElbow.index()], None);
}

#[test]
fn mediapipe_json_and_both_csv_layouts_give_the_same_pixels() {
    let json = run(Format::MediaPipe, "import/mediapipe.json", Options::default());
    assert_eq!((json.document.fps, json.document.image_size), (Some(30.0), Some([640.0, 480.0])));
    let size = Options { image_size: Some([640.0, 480.0]), ..Options::default() };
    let long = run(Format::MediaPipe, "import/mediapipe-long.csv", size.clone());
    let wide = run(Format::MediaPipe, "import/mediapipe-wide.csv", size);
    for out in [&json, &long, &wide] {
        assert_eq!(out.document.frames.len(), 3);
        for f in 0..3 {
            assert_pose(&out.document.frames[f], &person_a(f), 1e-9, &[], Some(confidence));
        }
    }
    // Frame 1 of the JSON has two people: B is person 1.
    let b = run(Format::MediaPipe, "import/mediapipe.json", Options { person: Person::Index(1), ..Options::default() });
    assert_pose(&b.document.frames[1], &person_b(1), 1e-9, &[], None);
    assert_eq!(b.empty_frames, 2);
    // The Tasks API's and protobuf's names for the same lists.
    let text = std::fs::read_to_string(fixture("import/mediapipe.json")).unwrap();
    let renamed = text
        .replace("\"landmarks\": [[", "\"pose_landmarks\": [{\"landmark\": [")
        .replace("}], [{\"x\"", "}]}, {\"landmark\": [{\"x\"")
        .replace("}]]}", "}]}]}");
    assert_ne!(renamed, text);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tasks.json"), renamed).unwrap();
    let tasks = import(
        Format::MediaPipe,
        &dir.path().join("tasks.json"),
        &Options { person: Person::Index(1), ..Options::default() },
    )
    .unwrap();
    assert_eq!(tasks, b);
    // Quoted headers and cells, CRLF line ends and blank lines read the same; a row wider than
    // any MediaPipe CSV is refused at its line.
    let text = std::fs::read_to_string(fixture("import/mediapipe-long.csv")).unwrap();
    let mut lines: Vec<String> =
        text.lines().map(|l| l.split(',').map(|c| format!("\"{c}\"")).collect::<Vec<_>>().join(",")).collect();
    lines.insert(2, String::new());
    std::fs::write(dir.path().join("quoted.csv"), lines.join("\r\n")).unwrap();
    let size = Options { image_size: Some([640.0, 480.0]), ..Options::default() };
    assert_eq!(import(Format::MediaPipe, &dir.path().join("quoted.csv"), &size).unwrap(), long);
    lines.insert(4, vec!["1"; 5000].join(","));
    std::fs::write(dir.path().join("wide-row.csv"), lines.join("\n")).unwrap();
    let e = import(Format::MediaPipe, &dir.path().join("wide-row.csv"), &size).unwrap_err().to_string();
    assert!(e.contains("wide-row.csv") && e.contains("line 5") && e.contains("more than 1024 fields"), "{e}");
    // CSV carries no image size.
    let e =
        import(Format::MediaPipe, &fixture("import/mediapipe-wide.csv"), &Options::default()).unwrap_err().to_string();
    assert!(e.contains("mediapipe-wide.csv") && e.contains("image_size"), "{e}");
}

fn confidence_of(p: &Option<Point>) -> Option<f64> {
    p.and_then(|p| p.confidence)
}

#[test]
fn the_image_size_option_overrides_and_scales_mediapipe() {
    let out = run(
        Format::MediaPipe,
        "import/mediapipe.json",
        Options { image_size: Some([1280.0, 960.0]), ..Options::default() },
    );
    assert_eq!(out.document.image_size, Some([1280.0, 960.0]));
    let p = out.document.frames[0].points[Joint::LeftAnkle.index()].unwrap();
    let a = person_a(0)[Joint::LeftAnkle.index()];
    assert!((p.uv[0] - 2.0 * a[0]).abs() < 1e-9 && (p.uv[1] - 2.0 * a[1]).abs() < 1e-9);
    assert_eq!(confidence_of(&out.document.frames[0].points[0]), Some(confidence(0)));
}

/// Importing a file's text from memory gives what importing the file gives.
#[test]
fn text_in_memory_imports_as_the_file_does() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/import");
    let cases = [
        (Format::Coco, dir.join("coco-results.json"), Options::default()),
        (Format::Coco, dir.join("coco-dataset.json"), Options::default()),
        (Format::MediaPipe, dir.join("mediapipe.json"), Options::default()),
        (
            Format::MediaPipe,
            dir.join("mediapipe-long.csv"),
            Options { image_size: Some([640.0, 480.0]), ..Options::default() },
        ),
        (Format::OpenPose(None), dir.join("openpose-body25/video_000000000000_keypoints.json"), Options::default()),
    ];
    for (format, path, options) in cases {
        let from_file = import(format, &path, &options).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let from_text = import_text(format, &text, &path, &options).unwrap();
        assert_eq!(from_text.document, from_file.document, "{}", path.display());
    }
}
