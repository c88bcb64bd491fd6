//! `reconstruct detect` end to end: MediaPipe Pose on a rendered figure, against the figure's
//! projected joints; then the failures a user meets (no detector, a broken model, a folder with
//! no images, a file that is not an image or a video), each exit 2 with nothing written.

use pointlight_skeleton::pose2d;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/detect")).join(name)
}

fn detect<S: AsRef<OsStr>>(input: &Path, output: &Path, extra: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg("detect")
        .arg(input)
        .arg("-o")
        .arg(output)
        .args(extra)
        .output()
        .unwrap()
}

fn refused(run: &Output, output: &Path) -> String {
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(!output.exists(), "nothing is written on failure");
    stderr
}

/// Four frames of the shipped example's truth, rendered by scripts/render_figure.py (the
/// fixture's scene.json) and saved as JPEG; truth.pose2d.json is their joints projected.
#[test]
fn the_detector_finds_the_rendered_figure_where_its_joints_project() {
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    let run = detect(
        &fixture("frames"),
        &out,
        &[OsStr::new("--python"), python.as_os_str(), OsStr::new("--fps"), OsStr::new("30")],
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("4 frames detected, 0 without a person"), "{stderr}");
    let (got, truth) =
        (pose2d::Document::read(&out).unwrap(), pose2d::Document::read(&fixture("truth.pose2d.json")).unwrap());
    assert_eq!(got.fps, Some(30.0));
    assert_eq!(got.image_size, Some([960.0, 540.0]));
    assert_eq!(got.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [0, 1, 2, 3]);
    let mut errors = Vec::new();
    for (g, t) in got.frames.iter().zip(&truth.frames) {
        for (p, q) in g.points.iter().zip(&t.points) {
            if let (Some(p), Some(q)) = (p, q) {
                assert!(p.confidence.is_some_and(|c| (0.5..=1.0).contains(&c)), "{p:?}");
                errors.push(((p.uv[0] - q.uv[0]).powi(2) + (p.uv[1] - q.uv[1]).powi(2)).sqrt());
            }
        }
    }
    // MediaPipe's hips sit ~3 cm below a mocap hip joint; the figure is ~330 px tall.
    // The legs cross in these frames: an occluded ankle or wrist falls below the confidence.
    assert!(errors.len() >= 40, "{} of 48 joints found", errors.len());
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean < 20.0, "mean 2D error {mean:.1} px");
    // `reconstruct` takes the detections as they are.
    let motion = dir.path().join("motion.pose3d.json");
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg(&out).arg("-o").arg(&motion).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
}

/// Frame 1 of the fixture at half size on an empty 960 × 540 picture (at 40, 100): too small
/// for the detector's view of the whole picture, found in a part of it.
#[test]
fn a_small_figure_is_found_in_part_of_the_picture() {
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    let run = detect(&fixture("small"), &out, &[OsStr::new("--python"), python.as_os_str(), OsStr::new("-q")]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(String::from_utf8_lossy(&run.stderr), "", "-q prints nothing on success");
    let truth = pose2d::Document::read(&fixture("truth.pose2d.json")).unwrap();
    let got = pose2d::Document::read(&out).unwrap();
    let mut errors = Vec::new();
    for (p, q) in got.frames[0].points.iter().zip(&truth.frames[1].points) {
        let (p, q) = (p.expect("every joint found").uv, q.unwrap().uv);
        errors.push((p[0] - (q[0] / 2.0 + 40.0)).hypot(p[1] - (q[1] / 2.0 + 100.0)));
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean < 10.0, "mean 2D error {mean:.1} px: {errors:?}");
}

/// Two people side by side (`two/`): `--person` at either one's hips follows them in every
/// frame; without it MediaPipe takes one of them throughout. A pixel outside the picture is
/// refused.
#[test]
fn person_follows_the_person_at_the_pixel_and_no_one_else() {
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let truth = pose2d::Document::read(&fixture("truth.pose2d.json")).unwrap();
    // The mean 2D error of each frame's joints against the person on the left or the right.
    let errors = |person: &[&str]| -> Vec<[f64; 2]> {
        let out = dir.path().join("clicks.pose2d.json");
        let mut args = vec![OsStr::new("--python"), python.as_os_str()];
        args.extend(person.iter().map(OsStr::new));
        let run = detect(&fixture("two"), &out, &args);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let got = pose2d::Document::read(&out).unwrap();
        assert_eq!(got.frames.len(), 4);
        got.frames
            .iter()
            .enumerate()
            .map(|(i, frame)| {
                [(&truth.frames[i], 0.0), (&truth.frames[3 - i], 960.0)].map(|(t, shift)| mean_error(frame, t, shift))
            })
            .collect()
    };
    for [left, right] in errors(&["--person", "1440,245"]) {
        assert!(right < 15.0 && left > 500.0, "followed the wrong one: left {left:.1}, right {right:.1} px");
    }
    for [left, right] in errors(&["--person", "480,245"]) {
        assert!(left < 15.0 && right > 500.0, "followed the wrong one: left {left:.1}, right {right:.1} px");
    }
    // Without it, one of the two throughout.
    let default = errors(&[]);
    assert!(default.iter().all(|[l, _]| *l < 20.0) || default.iter().all(|[_, r]| *r < 20.0), "{default:?}");
    let out = dir.path().join("outside.pose2d.json");
    let args = [OsStr::new("--python"), python.as_os_str(), OsStr::new("--person"), OsStr::new("2000,10")];
    let stderr = refused(&detect(&fixture("two"), &out, &args), &out);
    assert!(stderr.contains("frame 0") && stderr.contains("outside the 1920x540 picture"), "{stderr}");
}

/// The mean distance, pixels, of `frame`'s joints from `truth`'s moved `shift` px right (at
/// least 8 joints found).
fn mean_error(frame: &pose2d::Frame, truth: &pose2d::Frame, shift: f64) -> f64 {
    let pairs = frame.points.iter().zip(&truth.points).filter_map(|(p, q)| Some((p.as_ref()?, q.as_ref()?)));
    let d: Vec<f64> = pairs.map(|(p, q)| (p.uv[0] - q.uv[0] - shift).hypot(p.uv[1] - q.uv[1])).collect();
    assert!(d.len() >= 8, "frame {}: {} joints", frame.frame, d.len());
    d.iter().sum::<f64>() / d.len() as f64
}

/// Two people, the other at 0.75 (`big-left/`) or 0.6 (`big-right/`) of the larger's size:
/// without `--person` the larger is followed, on either side. MediaPipe's own choice was the
/// smaller in both.
#[test]
fn without_person_the_largest_is_followed() {
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let truth = pose2d::Document::read(&fixture("truth.pose2d.json")).unwrap();
    // The larger person's truth frame for each of the two frames, and how far right it lies.
    for (folder, truth_frames, shift) in [("big-left", [0, 1], 0.0), ("big-right", [3, 2], 960.0)] {
        let out = dir.path().join(format!("{folder}.pose2d.json"));
        let run = detect(&fixture(folder), &out, &[OsStr::new("--python"), python.as_os_str()]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let got = pose2d::Document::read(&out).unwrap();
        assert_eq!(got.frames.len(), 2);
        for (i, frame) in got.frames.iter().enumerate() {
            let error = mean_error(frame, &truth.frames[truth_frames[i]], shift);
            assert!(error < 15.0, "{folder}, frame {i}: {error:.1} px from the larger person");
        }
    }
}

/// The shipped example's video (`make example`) from detect through `reconstruct`, against its
/// truth: every frame lifted, and the root-aligned error where the README's figures have it
/// (87.2 mm on this code; the clicks give 40.3).
#[test]
fn the_shipped_video_goes_through_detect_and_reconstruct() {
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let workspace = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let dir = tempfile::tempdir().unwrap();
    let (clicks, motion) = (dir.path().join("detected.pose2d.json"), dir.path().join("detected.pose3d.json"));
    let run = detect(&workspace.join("examples/walk.webm"), &clicks, &[OsStr::new("--python"), python.as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let detected = pose2d::Document::read(&clicks).unwrap();
    assert_eq!((detected.fps, detected.frames.len()), (Some(30.0), 86), "the video's rate and frames");
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg(&clicks).arg("-o").arg(&motion).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let got = pointlight_skeleton::pose3d::Document::read(&motion).unwrap();
    let truth =
        pointlight_skeleton::pose3d::Document::read(&workspace.join("examples/walk.truth.pose3d.json")).unwrap();
    assert_eq!(got.frames.len(), truth.frames.len());
    let mut error = 0.0;
    for (g, t) in got.frames.iter().zip(&truth.frames) {
        let (g, t) = (g.pose.root_relative(), t.pose.root_relative());
        let d: f64 = g
            .points
            .iter()
            .zip(&t.points)
            .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt())
            .sum();
        error += d / 12.0 / got.frames.len() as f64;
    }
    assert!(error < 0.11, "MPJPE {:.1} mm", 1000.0 * error);
}

#[test]
fn a_missing_interpreter_says_how_to_install_the_detector() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    let run = detect(&fixture("frames"), &out, &["--python", "/nonexistent/python3"]);
    let stderr = refused(&run, &out);
    assert!(stderr.contains("pip install mediapipe==0.10.21"), "{stderr}");
}

/// An output that cannot be written is refused before the detector starts, not after it.
#[test]
fn an_output_in_a_missing_folder_is_refused_before_detecting() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/clicks.pose2d.json");
    let run = detect(&fixture("frames"), &out, &["--python", "/nonexistent/python3"]);
    let stderr = refused(&run, &out);
    assert!(stderr.contains("cannot be written") && stderr.contains("does not exist"), "{stderr}");
    assert!(!stderr.contains("pip install"), "the detector ran first: {stderr}");
}

/// A stand-in `cv2` and `mediapipe` on PYTHONPATH: a package that imports but whose model does
/// not load, as a damaged install would, or that does not import at all.
fn fake_packages(dir: &Path, pose: &str) -> PathBuf {
    let root = dir.join("site");
    std::fs::create_dir_all(root.join("mediapipe")).unwrap();
    std::fs::write(root.join("cv2.py"), "").unwrap();
    let init = format!(
        "class _Pose:\n    def __init__(self, **kw):\n        {pose}\nclass _Ns:\n    pass\nsolutions = _Ns()\nsolutions.pose = _Ns()\nsolutions.pose.Pose = _Pose\n"
    );
    std::fs::write(root.join("mediapipe/__init__.py"), init).unwrap();
    root
}

#[test]
fn a_broken_model_or_package_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    for (pose, says) in [
        ("raise RuntimeError('Failed to load model: pose_landmark_full.tflite is corrupt')", "model does not load"),
        ("import nonexistent_dependency", "model does not load"),
    ] {
        let site = fake_packages(dir.path(), pose);
        let run = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
            .args([OsStr::new("detect"), fixture("frames").as_os_str(), OsStr::new("-o"), out.as_os_str()])
            .args(["--python", "python3"])
            .env("PYTHONPATH", &site)
            .output()
            .unwrap();
        let stderr = refused(&run, &out);
        assert!(stderr.contains(says), "{stderr}");
    }
    std::fs::write(dir.path().join("site/mediapipe/__init__.py"), "raise ImportError('no tflite runtime')").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .args([OsStr::new("detect"), fixture("frames").as_os_str(), OsStr::new("-o"), out.as_os_str()])
        .env("PYTHONPATH", dir.path().join("site"))
        .output()
        .unwrap();
    let stderr = refused(&run, &out);
    assert!(stderr.contains("not installed") && stderr.contains("no tflite runtime"), "{stderr}");
}

/// A detector that crashes, or answers for frames that are not there, is no fault of the input:
/// exit 1, saying how it ended, nothing written.
#[test]
fn a_crashed_detector_is_exit_1_and_says_how_it_ended() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    for (body, says) in [
        ("kill -SEGV $$", "stopped unexpectedly (killed by signal 11)"),
        ("echo boom >&2; exit 1", "stopped unexpectedly (exit code 1): boom"),
        // A frame the folder does not have ($3: where the landmarks go).
        (
            r#"echo '{"image_size": [960, 540], "frames": [{"frame": 9, "landmarks": []}]}' > "$3""#,
            "it reported frame 9 of a folder of 4 images",
        ),
    ] {
        let python = dir.path().join("python");
        std::fs::write(&python, format!("#!/bin/sh\n{body}\n")).unwrap();
        std::fs::set_permissions(&python, std::fs::Permissions::from_mode(0o755)).unwrap();
        let run = detect(&fixture("frames"), &out, &[OsStr::new("--python"), python.as_os_str()]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(says), "{stderr}");
        assert!(!out.exists());
    }
}

/// Ctrl-C while the detector runs, sent as a terminal sends it (to the whole process group),
/// ends the run with no output and no temporary folder left behind.
#[test]
fn ctrl_c_during_detection_leaves_nothing_behind() {
    use std::os::unix::process::CommandExt;
    let dir = tempfile::tempdir().unwrap();
    let (out, tmp) = (dir.path().join("clicks.pose2d.json"), dir.path().join("tmp"));
    std::fs::create_dir(&tmp).unwrap();
    let site = fake_packages(dir.path(), "import time; time.sleep(30)");
    let mut child = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .args([OsStr::new("detect"), fixture("frames").as_os_str(), OsStr::new("-o"), out.as_os_str()])
        .args(["--python", "python3"])
        .env("PYTHONPATH", &site)
        .env("TMPDIR", &tmp)
        .process_group(0)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let scratch_holds_the_script =
        || std::fs::read_dir(&tmp).unwrap().flatten().any(|e| e.path().join("request.json").exists());
    while !scratch_holds_the_script() {
        assert!(start.elapsed().as_secs() < 20, "the detector's folder never appeared in {}", tmp.display());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let group = format!("-{}", child.id());
    assert!(Command::new("kill").args(["-INT", "--", &group]).status().unwrap().success());
    let status = child.wait().unwrap();
    assert_eq!(std::os::unix::process::ExitStatusExt::signal(&status), Some(2), "{status:?}");
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().flatten().map(|e| e.path()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    assert!(!out.exists());
}

#[test]
fn inputs_without_frames_are_named() {
    let Some(python) = pointlight_testkit::detector_python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clicks.pose2d.json");
    let py = ["--python".as_ref(), python.as_os_str()];
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let stderr = refused(&detect(&empty, &out, &py), &out);
    assert!(stderr.contains("empty") && stderr.contains("no images"), "{stderr}");
    // A folder whose second image is not one.
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    std::fs::copy(fixture("frames/00000.jpg"), frames.join("a.jpg")).unwrap();
    std::fs::write(frames.join("b.jpg"), b"not a jpeg").unwrap();
    let stderr = refused(&detect(&frames, &out, &py), &out);
    assert!(stderr.contains("b.jpg") && stderr.contains("frame 1"), "{stderr}");
    // A file that is no video.
    let video = dir.path().join("clip.mp4");
    std::fs::write(&video, b"\0\0\0\x18ftypmp42 truncated").unwrap();
    let stderr = refused(&detect(&video, &out, &py), &out);
    assert!(stderr.contains("clip.mp4") && stderr.contains("video"), "{stderr}");
    let stderr = refused(&detect(&fixture("frames"), &out, &["--every", "0"]), &out);
    assert!(stderr.contains("--every"), "{stderr}");
}
