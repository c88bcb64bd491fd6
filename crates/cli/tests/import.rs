//! `reconstruct import` end to end: detector output to pose2d, then `reconstruct` on the result;
//! bad input exits with code 2, names the file and the place, and writes nothing.

use pointlight_skeleton::pose2d;
use pointlight_skeleton::pose3d;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/import")).join(name)
}

fn reconstruct<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reconstruct")).args(args).output().unwrap()
}

fn import(dir: &Path, from: &str, input: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&OsStr> =
        vec!["import".as_ref(), "--from".as_ref(), from.as_ref(), input.as_os_str(), "-o".as_ref()];
    let out = dir.join("out.pose2d.json");
    args.push(out.as_os_str());
    args.extend(extra.iter().map(OsStr::new));
    reconstruct(&args)
}

fn ok(run: &Output) -> String {
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(run.status.success(), "{stderr}");
    stderr
}

#[test]
fn openpose_import_then_reconstruct() {
    let dir = tempfile::tempdir().unwrap();
    let stderr = ok(&import(
        dir.path(),
        "openpose",
        &fixture("openpose-body25"),
        &["--min-confidence", "0", "--fps", "30", "--image-size", "640", "480"],
    ));
    assert!(stderr.contains("3 frames, 0 without the chosen person, 0 joints below confidence 0"), "{stderr}");
    let annotations = dir.path().join("out.pose2d.json");
    let doc = pose2d::Document::read(&annotations).unwrap();
    assert_eq!((doc.fps, doc.image_size, doc.frames.len()), (Some(30.0), Some([640.0, 480.0]), 3));
    assert!(doc.frames.iter().all(|f| f.complete().is_some()));

    let poses = dir.path().join("out.pose3d.json");
    ok(&reconstruct(&[annotations.as_os_str(), "-o".as_ref(), poses.as_os_str()]));
    assert_eq!(pose3d::Document::read(&poses).unwrap().frames.len(), 3);

    // The default threshold (0.1) drops the faint right wrist of frame 1.
    let stderr = ok(&import(dir.path(), "openpose", &fixture("openpose-body25"), &[]));
    assert!(stderr.contains("1 joints below confidence 0.1"), "{stderr}");
    let doc = pose2d::Document::read(&annotations).unwrap();
    assert!(doc.frames[1].complete().is_none() && doc.frames[0].complete().is_some());
    ok(&reconstruct(&[annotations.as_os_str(), "-o".as_ref(), poses.as_os_str()]));
}

#[test]
fn coco_and_mediapipe_imports_write_pose2d() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.pose2d.json");
    ok(&import(dir.path(), "coco", &fixture("coco-dataset.json"), &["--person", "1"]));
    let doc = pose2d::Document::read(&out).unwrap();
    assert_eq!((doc.image_size, doc.frames.len()), (Some([640.0, 480.0]), 4));
    ok(&import(dir.path(), "mediapipe", &fixture("mediapipe-long.csv"), &["--image-size", "640", "480"]));
    assert_eq!(pose2d::Document::read(&out).unwrap().frames.len(), 3);
}

#[test]
fn bad_input_exits_2_names_the_place_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "frame,landmark,x,y,z,visibility\n0,11,0.5,0.5,0,0.9\n0,12,0.5,NaN,0,0.9\n").unwrap();
    let far = dir.path().join("far.csv");
    std::fs::write(&far, "frame,landmark,x,y,z,visibility\n0,11,1e308,0.5,0,0.9\n").unwrap();
    let sizes = dir.path().join("sizes.json");
    let coco = std::fs::read_to_string(fixture("coco-dataset.json")).unwrap();
    std::fs::write(&sizes, coco.replacen("\"width\": 640, \"height\": 480", "\"width\": -10, \"height\": 0", 1))
        .unwrap();
    let cases: [(&str, &Path, &[&str], &str); 9] = [
        ("mediapipe", &bad, &["--image-size", "640", "480"], "bad.csv: line 3: y: not a finite number"),
        // Once exit 1, blaming the output for a coordinate of inf.
        (
            "mediapipe",
            &far,
            &["--image-size", "640", "480"],
            "far.csv: line 2: landmark 11: x must be within ±1000 image widths or heights, got 1e308",
        ),
        (
            "mediapipe",
            &bad,
            &["--image-size", "640", "1e308"],
            "'--image-size <W> <H>': must be 1 to 100000 px, got 1e308",
        ),
        (
            "mediapipe",
            &bad,
            &["--image-size", "640", "480", "--fps", "5e-324"],
            "'--fps <FPS>': must be 0.1 to 10000 fps",
        ),
        // Once written as "image_size": [-10, 0], for reconstruct to refuse.
        ("coco", &sizes, &[], "sizes.json: images[0]: the width must be 1 to 100000 px, got -10.0"),
        ("mediapipe", &fixture("mediapipe-wide.csv"), &[], "mediapipe-wide.csv: MediaPipe landmarks are normalised"),
        ("coco", &fixture("coco-results.json"), &["--person", "5"], "no frame has a person 5"),
        ("coco", &fixture("coco-results.json"), &["--model", "body25"], "--model applies to --from openpose only"),
        ("openpose", &fixture("openpose-body25"), &["--person", "tallest"], "expected a person index"),
    ];
    for (from, input, extra, needle) in cases {
        let run = import(dir.path(), from, input, extra);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
        assert!(!dir.path().join("out.pose2d.json").exists(), "no output on failure");
        let left = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(left, 3, "no temporary file on failure");
    }
}

#[test]
fn an_output_that_is_the_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("out.pose2d.json");
    std::fs::copy(fixture("coco-results.json"), &input).unwrap();
    let run = import(dir.path(), "coco", &input, &[]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is the input"), "{stderr}");
    assert_eq!(std::fs::read(&input).unwrap(), std::fs::read(fixture("coco-results.json")).unwrap());
    // A file of an input folder, which the import reads.
    let folder = dir.path().join("openpose");
    std::fs::create_dir(&folder).unwrap();
    for entry in std::fs::read_dir(fixture("openpose-body25")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, folder.join(path.file_name().unwrap())).unwrap();
    }
    let frame = std::fs::read_dir(&folder).unwrap().next().unwrap().unwrap().path();
    let original = std::fs::read(&frame).unwrap();
    let run = reconstruct(&[
        OsStr::new("import"),
        OsStr::new("--from"),
        OsStr::new("openpose"),
        folder.as_os_str(),
        OsStr::new("-o"),
        frame.as_os_str(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("inside the input folder"), "{stderr}");
    assert_eq!(std::fs::read(&frame).unwrap(), original);
    // A FIFO among the frame files is refused by name, not opened (it would wait for ever).
    let fifo = folder.join("video_000000000099_keypoints.json");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let out = dir.path().join("out.pose2d.json");
    let _ = std::fs::remove_file(&out);
    let run = import(dir.path(), "openpose", &folder, &[]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("video_000000000099_keypoints.json") && stderr.contains("not a regular file"), "{stderr}");
    assert!(!out.exists());
}
