//! `reconstruct` end to end: the binary on the pose2d fixtures, and every kind of bad input.

use pointlight_skeleton::pose2d;
use pointlight_skeleton::{pose3d, Joint, Segment};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures");

fn fixture(name: &str) -> PathBuf {
    Path::new(FIXTURES).join(name)
}

/// A small prior trained (once per test binary) on the CMU pose3d fixtures.
fn model_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let sequences: Vec<_> = ["cmu-002-01-walk.pose3d.json", "cmu-002-05-punch.pose3d.json"]
            .iter()
            .map(|f| pose3d::Document::read(&fixture(&format!("pose3d/{f}"))).unwrap().to_sequence().unwrap())
            .collect();
        let params = pointlight_prior::TrainParams {
            components: 4,
            coupling_components: 2,
            max_iter: 30,
            // Every frame.
            sample_hz: 1000.0,
            ..Default::default()
        };
        let takes: Vec<_> = sequences
            .iter()
            .map(|sequence| pointlight_prior::Take { subject: "002", sequence, lengths: true })
            .collect();
        pointlight_prior::train(&takes, &params, &mut |_| {}).unwrap().prior.to_bytes()
    })
}

struct Run {
    dir: tempfile::TempDir,
}

impl Run {
    fn new() -> Run {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("model.bin"), model_bytes()).unwrap();
        Run { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Runs `reconstruct <input> -o out.json --model model.bin <extra...>`.
    fn run(&self, input: &Path, extra: &[&str]) -> Output {
        self.run_to(input, &self.path("out.json"), extra)
    }

    /// Runs `reconstruct <input> -o <output> --model model.bin <extra...>`.
    fn run_to(&self, input: &Path, output: &Path, extra: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_reconstruct"))
            .arg(input)
            .arg("-o")
            .arg(output)
            .arg("--model")
            .arg(self.path("model.bin"))
            .args(extra)
            .output()
            .unwrap()
    }

    fn output(&self) -> pose3d::Document {
        pose3d::Document::read(&self.path("out.json")).unwrap()
    }

    /// The run must fail with exit code 2, name every `needle`, and leave no output file.
    fn expect_bad_input(&self, input: &Path, extra: &[&str], needles: &[&str]) {
        let out = self.run(input, extra);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        for needle in needles {
            assert!(stderr.contains(needle), "{needle:?} not in {stderr:?}");
        }
        assert!(!self.path("out.json").exists(), "no partial output on failure");
        assert_eq!(
            std::fs::read_dir(self.dir.path()).unwrap().count(),
            std::fs::read_dir(self.dir.path())
                .unwrap()
                .filter(|e| !e.as_ref().unwrap().file_name().to_string_lossy().starts_with('.'))
                .count(),
            "no temporary file left"
        );
    }
}

fn walk_text() -> String {
    std::fs::read_to_string(fixture("pose2d/cmu-002-01-walk.pose2d.json")).unwrap()
}

/// `--unplaced`: each frame's pose as chosen, about its mid-hip at depth 0, its log-prior the
/// model's; placed (the default), the same lengths, with the clip's floor, path and contacts.
#[test]
fn reconstructs_the_walk_fixture_with_extras() {
    let run = Run::new();
    let out = run.run(&fixture("pose2d/cmu-002-01-walk.pose2d.json"), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("placed on a floor found under the feet"), "{stderr}");
    let placed = run.output();
    assert_eq!(placed.extra["root_path"], "feet");
    let floor = placed.floor().unwrap().unwrap();
    assert!(floor.up[1] > 0.9, "{floor:?}");
    let down = placed.frames.iter().filter(|f| !f.extra["contacts"].as_array().unwrap().is_empty()).count();
    assert!(down > 50, "a foot down in {down} of 60 frames of a walk");
    let out = run.run(&fixture("pose2d/cmu-002-01-walk.pose2d.json"), &["--unplaced"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("placed on a floor"));
    let doc = run.output();
    assert!(!doc.extra.contains_key("floor") && !doc.frames[0].extra.contains_key("contacts"));
    assert_eq!(doc.extra["bone_lengths"], placed.extra["bone_lengths"]);
    assert_eq!(doc.frames.len(), 60);
    // The default scale is a low running quantile of the frames' bounds (click noise stretches
    // segments): most frames clamp a stretched segment, some fit every bone.
    let unclamped = doc.frames.iter().filter(|f| f.extra["clamped"] == 0).count();
    assert!((5..60).contains(&unclamped), "{unclamped} of 60 frames fit every bone");
    assert_eq!(doc.fps, 30.0);
    let prior = pointlight_prior::Prior::from_bytes(model_bytes(), "test model").unwrap();
    for f in &doc.frames {
        let signs = f.extra["signs"].as_array().unwrap();
        assert_eq!(signs.len(), 11);
        assert!(signs.iter().all(|s| s.as_i64() == Some(1) || s.as_i64() == Some(-1)));
        let log_prior = f.extra["log_prior"].as_f64().unwrap();
        assert!((log_prior - prior.log_prior(&f.pose)).abs() < 1e-3 * log_prior.abs().max(1.0));
        assert!(f.extra["scale"].as_f64().unwrap() > 0.0);
        assert!(f.pose.mid_hip()[2].abs() < 1e-9, "mid-hip at z = 0");
        // Estimated on the clip (no lengths given), and kept exactly, clamped or not.
        for s in Segment::ALL {
            let used = doc.extra["bone_lengths"][s.name()].as_f64().unwrap();
            assert!((f.pose.segment_length(s) - used).abs() < 1e-9, "{}", s.name());
        }
    }
}

/// Against the fixture's ground truth (the CMU walk it was projected from, see its README), with a
/// prior trained on that subject: a convention error (a flipped axis, a wrong sign meaning) would
/// put the mean joint error at tens of centimetres.
#[test]
fn walk_reconstruction_is_close_to_the_ground_truth() {
    let truth = pose3d::Document::read(&fixture("pose3d/cmu-002-01-walk.pose3d.json")).unwrap();
    let (sin, cos) = 35f64.to_radians().sin_cos();
    let run = Run::new();
    for (flags, bound) in [(&[][..], 0.05), (&["--single"][..], 0.04)] {
        let out = run.run(&fixture("pose2d/cmu-002-01-walk.pose2d.json"), flags);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let doc = run.output();
        let mut total = 0.0;
        for (n, f) in doc.frames.iter().enumerate() {
            let t = truth.frames[2 * n].pose.root_relative();
            let got = f.pose.root_relative();
            for (p, q) in t.points.iter().zip(&got.points) {
                let camera = [cos * p[0] + sin * p[2], p[1], -sin * p[0] + cos * p[2]];
                total += ((camera[0] - q[0]).powi(2) + (camera[1] - q[1]).powi(2) + (camera[2] - q[2]).powi(2)).sqrt();
            }
        }
        let mpjpe = total / (12.0 * doc.frames.len() as f64);
        eprintln!("walk fixture {flags:?}: mean joint error {:.1} cm", 100.0 * mpjpe);
        assert!(mpjpe < bound, "{flags:?}: mean joint error {mpjpe} m");
    }
}

#[test]
fn single_frame_top_k_lists_candidates_best_first() {
    let run = Run::new();
    let out = run.run(&fixture("pose2d/single-frame.pose2d.json"), &["--single", "--top-k", "3"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc = run.output();
    let frame = &doc.frames[0];
    assert_eq!(frame.frame, 10);
    let candidates = frame.extra["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), 3);
    let priors: Vec<f64> = candidates.iter().map(|c| c["log_prior"].as_f64().unwrap()).collect();
    // Best first by prior and sign evidence together: candidates differing only in the sign of a
    // segment in the image plane have one prior, up to its rounding.
    assert!(priors.windows(2).all(|w| w[0] >= w[1] - 1e-9), "{priors:?}");
    assert_eq!(priors[0], frame.extra["log_prior"].as_f64().unwrap(), "the single-frame answer is the top candidate");
    assert_eq!(candidates[0]["signs"], frame.extra["signs"]);
    assert_eq!(candidates[0]["points"].as_array().unwrap().len(), 12);
}

#[test]
fn csv_bone_lengths_height_focal_and_scale_modes() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    // The extension says CSV: --csv may be left out.
    let out = run.run_to(&walk, &run.path("out.csv"), &["--per-frame-scale"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(run.path("out.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "frame,joint,x_m,y_m,z_m,inferred,relabelled,contact");
    assert_eq!(lines.len(), 1 + 60 * 12);
    assert!(lines[1].starts_with("0,left_shoulder,") && lines[1].ends_with(",0,0,0"));
    // The ankles' contact column says which foot is down: some frames each.
    for ankle in [",left_ankle,", ",right_ankle,"] {
        let down = lines.iter().filter(|l| l.contains(ankle) && l.ends_with(",1")).count();
        assert!((5..60).contains(&down), "{ankle}: down in {down} of 60 frames");
    }
    // Metres to the micrometre, as analyze's tables.
    let xyz: Vec<&str> = lines[1].split(',').skip(2).take(3).collect();
    assert!(xyz.iter().all(|v| v.split_once('.').is_some_and(|(_, d)| d.len() == 6)), "{}", lines[1]);

    let lengths = [0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52];
    let names: Vec<String> = Segment::ALL.iter().zip(lengths).map(|(s, l)| format!("\"{}\": {l}", s.name())).collect();
    let file = run.write("lengths.json", &format!("{{\"version\": 1, \"lengths\": {{{}}}}}", names.join(", ")));
    let out = run.run(&walk, &["--bone-lengths", file.to_str().unwrap(), "--scale", "smooth"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in &run.output().frames {
        for s in Segment::ALL {
            assert!((f.pose.segment_length(s) - lengths[s.index()]).abs() < 1e-9);
        }
    }

    // Through a pinhole the placed clip stands at its depth in front of the camera; unplaced, its
    // mid-hips are at depth 0.
    let out = run.run(&walk, &["--focal", "800"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let placed = run.output();
    assert_eq!(placed.extra["root_path"], "scale and feet");
    assert!(placed.frames.iter().all(|f| f.pose.mid_hip()[2] < -0.5), "in front of the camera");
    let out = run.run(&walk, &["--focal", "800", "--unplaced"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(run.output().frames.iter().all(|f| f.pose.mid_hip()[2].abs() < 1e-9));

    let out = run.run(&walk, &["--mean-lengths", "--height=1.9"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let prior = pointlight_prior::Prior::from_bytes(model_bytes(), "test model").unwrap();
    let mean = pointlight_lift::BoneLengths::new(prior.bone_lengths().mean).unwrap();
    let factor = 1.9 / mean.implied_height();
    for f in &run.output().frames {
        assert!((f.pose.segment_length(Segment::Torso) - factor * mean.get(Segment::Torso)).abs() < 1e-9);
    }
}

/// The built-in model is the released file, so the binary needs no model on disk.
#[test]
fn default_model_is_the_released_one() {
    let released = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/prior-v1.bin"));
    let prior = pointlight_prior::Prior::load(released).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("out.json");
    let out = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg(fixture("pose2d/single-frame.pose2d.json"))
        .arg("-o")
        .arg(&out_path)
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let frame = &pose3d::Document::read(&out_path).unwrap().frames[0];
    let log_prior = frame.extra["log_prior"].as_f64().unwrap();
    assert!((log_prior - prior.log_prior(&frame.pose)).abs() < 1e-3 * log_prior.abs().max(1.0));
    // One frame: the model's mean body, exactly.
    assert_eq!(pose3d::Document::read(&out_path).unwrap().extra["bone_lengths_source"], "the model's mean");
    for s in Segment::ALL {
        assert!((frame.pose.segment_length(s) - prior.bone_lengths().mean_of(s)).abs() < 1e-9, "{}", s.name());
    }
}

#[test]
fn bad_annotations_name_file_and_frame_and_leave_no_output() {
    let run = Run::new();
    let text = walk_text();
    let first_point = "[349.27,81.25]";
    assert!(text.contains(first_point));
    let cases: Vec<(String, Vec<&str>)> = vec![
        (text.replacen("\"left_knee\"", "\"left_toe\"", 1), vec!["unknown joint name \"left_toe\""]),
        (text.replacen("\"left_knee\"", "\"left_hip\"", 1), vec!["listed twice"]),
        (text.replacen(&format!("{first_point},"), "", 1), vec!["frame 0", "expected 12 points, got 11"]),
        (text.replacen(first_point, "[NaN,81.25]", 1), vec!["line 2"]),
        (text.replacen("{\"frame\":2,", "{\"frame\":1,", 1), vec!["frame 1", "frame numbers must increase"]),
        (text.split("\"frames\": [").next().unwrap().to_string() + "\"frames\": []}", vec!["frame list is empty"]),
        (text.replacen("\"version\": 1", "\"version\": 7", 1), vec!["version 7"]),
    ];
    for (i, (bad, needles)) in cases.iter().enumerate() {
        let input = run.write(&format!("bad{i}.pose2d.json"), bad);
        let mut needles = needles.clone();
        let name = format!("bad{i}.pose2d.json");
        needles.push(&name);
        run.expect_bad_input(&input, &[], &needles);
    }
    run.expect_bad_input(&run.path("absent.pose2d.json"), &[], &["absent.pose2d.json"]);
}

/// The walk fixture with the points `hide(frame, joint)` set to `null`.
fn walk_with_nulls(run: &Run, name: &str, hide: impl Fn(u64, Joint) -> bool) -> PathBuf {
    let path = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let mut doc = pose2d::Document::read(&path).unwrap();
    for f in &mut doc.frames {
        for j in Joint::ALL {
            if hide(f.frame, j) {
                f.points[j.index()] = None;
            }
        }
    }
    let mut bytes = Vec::new();
    doc.write_json(&mut bytes).unwrap();
    run.write(name, std::str::from_utf8(&bytes).unwrap())
}

/// `null` joints reconstruct in both searches, are flagged by name in the pose3d extras and by a
/// 1 in the CSV's last column, and stay close to the reconstruction from the complete clicks.
#[test]
fn null_joints_reconstruct_and_are_flagged() {
    let run = Run::new();
    let hide =
        |n: u64, j: Joint| (j == Joint::LeftShoulder && n == 0) || (j == Joint::RightWrist && (20..26).contains(&n));
    let input = walk_with_nulls(&run, "nulls.pose2d.json", hide);
    for flags in [&[][..], &["--single"][..]] {
        let complete = {
            let out = run.run(&fixture("pose2d/cmu-002-01-walk.pose2d.json"), flags);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            run.output()
        };
        let out = run.run(&input, flags);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{flags:?}: {stderr}");
        // 1 + 6 hidden joints in 7 frames, said as what happened to them; no swap, so no word of one.
        assert!(
            stderr.contains("7 joints not seen, placed from the neighbouring frames or the prior, in 7 frames"),
            "{stderr}"
        );
        assert!(!stderr.contains("swapped back") && !stderr.contains(" 0 "), "{stderr}");
        let doc = run.output();
        assert_eq!(doc.frames.len(), 60);
        for f in &doc.frames {
            let expected: Vec<&str> = Joint::ALL.iter().filter(|j| hide(f.frame, **j)).map(|j| j.name()).collect();
            match f.extra.get("inferred") {
                Some(names) => assert_eq!(names, &serde_json::json!(expected), "{flags:?} frame {}", f.frame),
                None => assert!(expected.is_empty(), "{flags:?} frame {}: no flag for {expected:?}", f.frame),
            }
        }
        // Inferred joints land near where the clicks put them (a wrong anchor or axis would be metres off).
        for (f, c) in doc.frames.iter().zip(&complete.frames) {
            for j in Joint::ALL.into_iter().filter(|j| hide(f.frame, *j)) {
                let (a, b) = (f.pose.root_relative().joint(j), c.pose.root_relative().joint(j));
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                assert!(d < 0.35, "{flags:?} frame {} {}: {d:.2} m from the complete-input answer", f.frame, j.name());
            }
        }
    }
    let out = run.run_to(&input, &run.path("out.csv"), &["--csv"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(run.path("out.csv")).unwrap();
    let flagged: Vec<&str> = csv.lines().skip(1).filter(|l| l.ends_with(",1,0,0") || l.ends_with(",1,0,1")).collect();
    assert_eq!(flagged.len(), 1 + 6);
    assert!(flagged[0].starts_with("0,left_shoulder,"), "{}", flagged[0]);
}

/// A frame needs six known joints including a shoulder and a hip; in a sequence, bridged joints
/// count, so only `--single` (or a joint never seen) can fall short.
#[test]
fn frames_that_know_too_little_are_input_errors_naming_the_frame() {
    let run = Run::new();
    let no_hips =
        walk_with_nulls(&run, "no-hips.pose2d.json", |n, j| n == 7 && matches!(j, Joint::LeftHip | Joint::RightHip));
    run.expect_bad_input(
        &no_hips,
        &["--single"],
        &["no-hips.pose2d.json", "frame 7", "including a shoulder and a hip"],
    );
    let out = run.run(&no_hips, &[]);
    assert!(out.status.success(), "bridged in sequence search: {}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_file(run.path("out.json")).unwrap();
    let legs_never_seen = walk_with_nulls(&run, "legs.pose2d.json", |_, j| {
        j.index() >= 8 || matches!(j, Joint::LeftElbow | Joint::LeftWrist | Joint::RightWrist)
    });
    run.expect_bad_input(&legs_never_seen, &[], &["legs.pose2d.json", "frame 0", "only 5 of 12 joints are known"]);
}

#[test]
fn bad_lengths_model_and_flags_are_input_errors() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let all: Vec<String> = Segment::ALL.iter().map(|s| format!("\"{}\": 0.3", s.name())).collect();
    let missing = run.write("missing.json", &format!("{{\"version\": 1, \"lengths\": {{{}}}}}", all[1..].join(", ")));
    run.expect_bad_input(
        &walk,
        &["--bone-lengths", missing.to_str().unwrap()],
        &["missing.json", "segment shoulders is missing"],
    );
    let negative = all.join(", ").replacen("\"torso\": 0.3", "\"torso\": -0.3", 1);
    let negative = run.write("negative.json", &format!("{{\"version\": 1, \"lengths\": {{{negative}}}}}"));
    run.expect_bad_input(
        &walk,
        &["--bone-lengths", negative.to_str().unwrap()],
        &["negative.json", "segment torso: the length must be 0.001 to 10 m, got -0.3"],
    );

    let mut bytes = model_bytes().to_vec();
    let newer = pointlight_prior::FORMAT_VERSION + 1;
    bytes[8..12].copy_from_slice(&newer.to_le_bytes());
    std::fs::write(run.path("model.bin"), &bytes).unwrap();
    run.expect_bad_input(&walk, &[], &["model.bin", &format!("version {newer}")]);
    std::fs::write(run.path("model.bin"), model_bytes()).unwrap();

    run.expect_bad_input(&walk, &["--height=-1"], &["--height", "0.5 to 2.5 m"]);
    run.expect_bad_input(&walk, &["--height=1e308"], &["--height", "0.5 to 2.5 m"]);
    run.expect_bad_input(&walk, &["--height=NaN"], &["--height", "0.5 to 2.5 m"]);
    run.expect_bad_input(&walk, &["--focal", "0"], &["'--focal <PX>': must be 1 to 1000000 px, got 0.0"]);
    run.expect_bad_input(&walk, &["--top-k", "5000"], &["--top-k must be at most 2048"]);
    run.expect_bad_input(&walk, &["--scale-quantile", "1.5"], &["--scale-quantile", "must be 0 to 1, got 1.5"]);
    run.expect_bad_input(&walk, &["--smoothing=-1"], &["'--smoothing <FRAMES>': must be 0 to 100 frames"]);
    // Finite but absurd: each once gave garbage or blamed the wrong file; now the flag is named.
    run.expect_bad_input(&walk, &["--focal", "1e-300"], &["'--focal <PX>': must be 1 to 1000000 px, got 1e-300"]);
    run.expect_bad_input(&walk, &["--smoothing", "1e308"], &["'--smoothing <FRAMES>': must be 0 to 100 frames"]);
    run.expect_bad_input(&walk, &["--alpha", "1e308"], &["'--alpha <ALPHA>': must be 0 to 1000, got 1e308"]);
}

#[test]
fn finite_but_absurd_annotations_are_input_errors_naming_the_field() {
    let run = Run::new();
    let text = walk_text();
    let first = text.split("\"points\":[[").nth(1).unwrap().split(',').next().unwrap().to_string();
    let cases = [
        (
            "far.pose2d.json",
            text.replacen(&format!("[[{first},"), "[[1e308,", 1),
            "frame 0: joint left_shoulder: u must be within ±1000000 px, got 1e308",
        ),
        (
            "fps.pose2d.json",
            text.replace("\"fps\": 30.0", "\"fps\": 5e-324"),
            "fps must be 0.1 to 10000 fps, got 5e-324",
        ),
        (
            "fast.pose2d.json",
            text.replace("\"fps\": 30.0", "\"fps\": 1e308"),
            "fps must be 0.1 to 10000 fps, got 1e308",
        ),
        (
            "huge.pose2d.json",
            text.replace("\"image_size\": [640, 480]", "\"image_size\": [1e308, 480]"),
            "image_size: the width must be 1 to 100000 px, got 1e308",
        ),
    ];
    for (name, bad, needle) in cases {
        let path = run.write(name, &bad);
        run.expect_bad_input(&path, &[], &[name, needle]);
    }
}

#[test]
fn the_output_format_follows_the_extension_and_a_mismatch_is_refused() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    // Once written as JSON into a file named .csv.
    let out = run.run_to(&walk, &run.path("motion.CSV"), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read_to_string(run.path("motion.CSV"))
        .unwrap()
        .starts_with("frame,joint,x_m,y_m,z_m,inferred,relabelled,contact\n"));
    run.expect_bad_input(&walk, &["--csv"], &["--csv writes CSV", "out.json", "names a JSON file"]);
    let lengths = run.run_to(&walk, &run.path("lengths.csv"), &["--estimate-lengths-only"]);
    assert_eq!(lengths.status.code(), Some(2), "{}", String::from_utf8_lossy(&lengths.stderr));
    assert!(!run.path("lengths.csv").exists());
}

#[test]
fn an_output_that_is_the_input_is_refused_and_the_input_kept() {
    let run = Run::new();
    let input = run.write("x.pose2d.json", &walk_text());
    let hard = run.path("hard.json");
    std::fs::hard_link(&input, &hard).unwrap();
    let soft = run.path("soft.json");
    std::os::unix::fs::symlink("x.pose2d.json", &soft).unwrap();
    let dotted = run.dir.path().join(".").join("x.pose2d.json");
    let bvh = run.path("x.bvh");
    for (output, extra) in [
        (&input, vec![]),
        (&hard, vec![]),
        (&soft, vec![]),
        (&dotted, vec![]),
        (&bvh, vec!["--bvh", input.to_str().unwrap()]),
    ] {
        let out = run.run_to(&input, output, &extra);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{output:?} {extra:?}: {stderr}");
        assert!(stderr.contains("is the input") && stderr.contains("x.pose2d.json"), "{stderr}");
        assert_eq!(std::fs::read_to_string(&input).unwrap(), walk_text(), "the input survives");
    }
    let model = run.path("model.bin");
    let out = run.run_to(&input, &model, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&model).unwrap(), model_bytes());
}

#[test]
fn outputs_are_written_to_what_the_path_names() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    // `-` is standard output.
    let out = run.run_to(&walk, Path::new("-"), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc = pose3d::Document::from_json_str(std::str::from_utf8(&out.stdout).unwrap(), Path::new("stdout")).unwrap();
    assert_eq!(doc.frames.len(), 60);
    // A symlink stays a link, its target replaced beside it.
    std::fs::create_dir(run.path("real")).unwrap();
    std::fs::write(run.path("real/motion.json"), "old").unwrap();
    std::os::unix::fs::symlink("real/motion.json", run.path("link.json")).unwrap();
    assert!(run.run_to(&walk, &run.path("link.json"), &[]).status.success());
    assert!(std::fs::symlink_metadata(run.path("link.json")).unwrap().file_type().is_symlink());
    assert_eq!(pose3d::Document::read(&run.path("real/motion.json")).unwrap().frames.len(), 60);
    // A FIFO is streamed into, and stays a FIFO.
    let fifo = run.path("out.fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    assert!(run.run_to(&walk, &fifo, &[]).status.success());
    assert!(reader.join().unwrap().starts_with("{\"version\":1"));
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&std::fs::metadata(&fifo).unwrap().file_type()));
    // /dev/null is written through: it stays a character device (as root it once became a file).
    assert!(run.run_to(&walk, Path::new("/dev/null"), &[]).status.success());
    assert!(std::os::unix::fs::FileTypeExt::is_char_device(&std::fs::metadata("/dev/null").unwrap().file_type()));
    // A full device is a write error naming the output (exit 1: the input was fine).
    if Path::new("/dev/full").exists() {
        let out = run.run_to(&walk, Path::new("/dev/full"), &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("/dev/full") && stderr.contains("No space left"), "{stderr}");
        assert!(std::os::unix::fs::FileTypeExt::is_char_device(&std::fs::metadata("/dev/full").unwrap().file_type()));
        // With a BVH beside it: a failed run leaves neither output.
        let bvh = run.dir.path().join("p.bvh");
        let out = run.run_to(&walk, Path::new("/dev/full"), &["--bvh", bvh.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(!bvh.exists(), "the BVH of a failed run is left behind");
    }
    // The BVH and the pose3d may not name one file (the second would replace the first).
    let same = run.dir.path().join("x");
    let out = run.run_to(&walk, &same, &["--bvh", same.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("give each output its own file"));
    assert!(!same.exists());
    // A folder is no output file: bad flag.
    let out = run.run_to(&walk, run.dir.path(), &[]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a folder"));
    // An output in a folder that does not exist is a bad flag, found before the work: its folder
    // is named, not the temporary file's name.
    for (output, extra) in [(run.path("no/such/out.json"), vec![]), (run.path("out.json"), vec!["--bvh", "no/x.bvh"])] {
        let out = run.run_to(&walk, &output, &extra);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("cannot be written") && stderr.contains("does not exist"), "{stderr}");
        assert!(!stderr.contains(".out.json.") && !stderr.contains(".x.bvh."), "{stderr}");
        assert!(!run.path("out.json").exists());
    }
}

/// A reader that closes standard output early (`| head`) ends the run quietly, as a filter's.
#[test]
fn standard_output_closed_by_its_reader_is_no_failure() {
    use std::io::Read;
    let run = Run::new();
    // The example's pose3d (78 KB) overfills a pipe's 64 KB, so the write meets the closed end.
    let mut child = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/walk.pose2d.json"))
        .args(["-o", "-", "--model"])
        .arg(run.path("model.bin"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 10];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("error"), "{stderr}");
}

#[test]
fn smoothing_travel_and_scale_segment_flags() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let signs = |extra: &[&str]| {
        let out = run.run(&walk, extra);
        assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        run.output().frames.iter().map(|f| f.extra["signs"].clone()).collect::<Vec<_>>()
    };
    let points = |extra: &[&str]| {
        assert!(run.run(&walk, extra).status.success());
        run.output().frames.iter().map(|f| f.pose).collect::<Vec<_>>()
    };
    // Single-frame search lifts the clicks as given: the smoothing does not reach it.
    assert_eq!(points(&["--single", "--smoothing", "5"]), points(&["--single", "--smoothing", "0"]));
    // In sequence search it changes the lifted tracks.
    assert_ne!(points(&["--smoothing", "5"]), points(&["--smoothing", "0"]));
    for extra in [
        &["--travel", "distance", "--alpha", "0.01"][..],
        &["--scale-segments", "limbs"],
        &["--scale-segments", "all", "--scale", "sequence"],
    ] {
        assert_eq!(signs(extra).len(), 60);
    }
}

/// `--bvh` writes the same animation as `reconstruct export-bvh` on the pose3d it writes (whose
/// accuracy against our BVH reader and Blender is tested in `export_bvh.rs`), grounded or not.
#[test]
fn bvh_flag_writes_what_export_bvh_writes() {
    let run = Run::new();
    let mut files = Vec::new();
    for (direct_flags, export_flags) in [(&[][..], &[][..]), (&["--bvh-no-ground"][..], &["--no-ground"][..])] {
        let direct = run.path("direct.bvh");
        let mut flags = vec!["--bvh", direct.to_str().unwrap(), "--bvh-units", "m"];
        flags.extend(direct_flags);
        let out = run.run(&fixture("pose2d/cmu-002-01-walk.pose2d.json"), &flags);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let exported = run.path("exported.bvh");
        let status = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
            .args(["export-bvh", run.path("out.json").to_str().unwrap(), "-o", exported.to_str().unwrap()])
            .args(["--units", "m"])
            .args(export_flags)
            .output()
            .unwrap();
        assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
        let bvh = std::fs::read_to_string(&direct).unwrap();
        assert!(bvh.starts_with("HIERARCHY") && bvh.contains("Frames: 60"), "{}", &bvh[..200.min(bvh.len())]);
        assert_eq!(bvh, std::fs::read_to_string(&exported).unwrap());
        files.push(bvh);
    }
    assert_ne!(files[0], files[1], "grounding moves the clip");
}

/// `--estimate-lengths-only` writes a bone-lengths file estimated on the clicks, at `--height`;
/// without lengths, `reconstruct` estimates the same ones and every output pose has exactly those
/// lengths; a wrist never seen is named and filled in from the model's proportions.
#[test]
fn lengths_estimated_on_the_clip_are_written_and_used() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let out = run.run(&walk, &["--estimate-lengths-only", "--height", "1.8"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("bone lengths measured on 60 frame(s), scaled to 1.80 m tall (--height)"), "{stderr}");
    let lengths = pointlight_lift::BoneLengths::read(&run.path("out.json")).unwrap();
    assert!((lengths.implied_height() - 1.8).abs() < 1e-9);
    // The walk is subject 002 on the CMU rig: its estimated proportions are near the truth's.
    let truth = pose3d::Document::read(&fixture("pose3d/cmu-002-01-walk.pose3d.json")).unwrap();
    let true_lengths = Segment::ALL.map(|s| truth.frames[0].pose.segment_length(s));
    let sum = |l: &[f64]| l.iter().sum::<f64>();
    for s in [Segment::LeftThigh, Segment::RightShin, Segment::LeftUpperArm] {
        let share = lengths.get(s) / sum(&lengths.0) / (true_lengths[s.index()] / sum(&true_lengths));
        assert!((share - 1.0).abs() < 0.1, "{}: share {share}", s.name());
    }
    // Without --height, at the mean body's height; the reconstruction uses exactly those lengths,
    // in every frame.
    let out = run.run(&walk, &["--estimate-lengths-only"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let typical = pointlight_lift::BoneLengths::read(&run.path("out.json")).unwrap();
    assert!((typical.implied_height() - 1.8).abs() > 1e-3);
    let out = run.run(&walk, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let document = run.output();
    assert_eq!(document.extra["bone_lengths_source"], "estimated");
    assert!(!document.extra.contains_key("bone_lengths_from_model"));
    assert!(Segment::ALL.iter().all(|s| document.extra["bone_length_sources"][s.name()] == "clip"));
    for s in Segment::ALL {
        assert_eq!(document.extra["bone_lengths"][s.name()], typical.get(s), "{}", s.name());
        for f in &document.frames {
            let error = f.pose.segment_length(s) - typical.get(s);
            assert!(error.abs() < 5e-4, "frame {}: {} is {error:+.4} m off its length", f.frame, s.name());
        }
    }
    let hidden = walk_with_nulls(&run, "no-wrist.pose2d.json", |_, j| j == Joint::LeftWrist || j == Joint::RightWrist);
    let out = run.run(&hidden, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("left_forearm") && stderr.contains("right_forearm"), "{stderr}");
    assert_eq!(run.output().extra["bone_lengths_from_model"], serde_json::json!(["left_forearm", "right_forearm"]));
    // This test's model knows one body, too few for a proportion prior: the mean body's share.
    assert!(stderr.contains("taken from the model's mean body's proportions"), "{stderr}");
    let sources = &run.output().extra["bone_length_sources"];
    for s in Segment::ALL {
        let want = if matches!(s, Segment::LeftForearm | Segment::RightForearm) { "mean body's share" } else { "clip" };
        assert_eq!(sources[s.name()], want, "{}", s.name());
    }
    assert!(!run.output().extra.contains_key("bone_lengths_raised"));
    // A walker seen from the side shows the shoulders and hips at a fifth of their width at most:
    // both are raised to the floor and named.
    let mut profile = pose2d::Document::read(&walk).unwrap();
    for f in &mut profile.frames {
        for (left, right) in [(Joint::LeftShoulder, Joint::RightShoulder), (Joint::LeftHip, Joint::RightHip)] {
            let (Some(l), Some(r)) = (&f.points[left.index()], &f.points[right.index()]) else { continue };
            let mid = [(l.uv[0] + r.uv[0]) / 2.0, (l.uv[1] + r.uv[1]) / 2.0];
            for joint in [left, right] {
                if let Some(p) = &mut f.points[joint.index()] {
                    p.uv = [mid[0] + 0.2 * (p.uv[0] - mid[0]), mid[1] + 0.2 * (p.uv[1] - mid[1])];
                }
            }
        }
    }
    let mut bytes = Vec::new();
    profile.write_json(&mut bytes).unwrap();
    let profile = run.write("profile.pose2d.json", std::str::from_utf8(&bytes).unwrap());
    let out = run.run(&profile, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && stderr.contains("never seen facing the camera"), "{stderr}");
    let document = run.output();
    assert_eq!(document.extra["bone_lengths_raised"], serde_json::json!(["shoulders", "hips"]));
    let width = |d: &pose3d::Document, s: Segment| d.extra["bone_lengths"][s.name()].as_f64().unwrap();
    for s in [Segment::Shoulders, Segment::Hips] {
        // Without the floor, the widths' search reaches 1.5 times the fifth seen, at most.
        let share = width(&document, s) / typical.get(s);
        assert!(share > 0.4, "{}: {share:.2} of the whole walk's", s.name());
    }
    // The other sources, as pose3d names them; a single frame takes the model's proportions.
    for (flags, source) in [
        (&["--height", "1.7"][..], "estimated, size from --height"),
        (&["--mean-lengths"][..], "the model's mean"),
        (&["--mean-lengths", "--height", "1.7"][..], "the model's mean, size from --height"),
        (&["--single", "--height", "1.7"][..], "the model's mean, size from --height"),
    ] {
        let out = run.run(&walk, flags);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(run.output().extra["bone_lengths_source"], source, "{flags:?}");
    }
    std::fs::write(run.path("lengths.json"), typical.to_json()).unwrap();
    let out = run.run(&walk, &["--bone-lengths", run.path("lengths.json").to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let document = run.output();
    assert_eq!(document.extra["bone_lengths_source"], "given");
    assert_eq!(document.extra["bone_lengths"]["torso"], typical.get(Segment::Torso));
    // Given lengths are kept exactly too, also where the clicks are longer than they allow.
    assert!(document.frames.iter().any(|f| f.extra["clamped"] != 0));
    for f in &document.frames {
        for s in Segment::ALL {
            assert!((f.pose.segment_length(s) - typical.get(s)).abs() < 5e-4, "frame {}: {}", f.frame, s.name());
        }
    }
}

/// A detector's left/right swap of the wrists for two frames is found and undone: the poses are
/// those of the unswapped clicks, the frames say which labels were exchanged, in the pose3d, the
/// CSV and the summary line; `--keep-labels` leaves them.
#[test]
fn swapped_wrists_are_relabelled_and_reported() {
    let run = Run::new();
    let clean = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let mut doc = pose2d::Document::read(&clean).unwrap();
    for frame in &mut doc.frames[20..22] {
        frame.points.swap(Joint::LeftWrist.index(), Joint::RightWrist.index());
    }
    let mut text = Vec::new();
    doc.write_json(&mut text).unwrap();
    let swapped = run.write("swapped.pose2d.json", std::str::from_utf8(&text).unwrap());
    assert!(run.run(&clean, &[]).status.success());
    let expected = run.output();
    assert!(expected.frames.iter().all(|f| !f.extra.contains_key("relabelled")), "the clean clicks hold no swap");
    let out = run.run(&swapped, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("4 joints given the other side's name and swapped back, in 2 frames"), "{stderr}");
    let got = run.output();
    for (n, (g, e)) in got.frames.iter().zip(&expected.frames).enumerate() {
        assert_eq!(g.pose, e.pose, "frame {n}");
        let relabelled = g.extra.get("relabelled").cloned();
        if (20..22).contains(&n) {
            assert_eq!(relabelled, Some(serde_json::json!(["left_wrist", "right_wrist"])), "frame {n}");
        } else {
            assert_eq!(relabelled, None, "frame {n}");
        }
    }
    assert!(run.run_to(&swapped, &run.path("out.csv"), &[]).status.success());
    let csv = std::fs::read_to_string(run.path("out.csv")).unwrap();
    assert!(csv.starts_with("frame,joint,x_m,y_m,z_m,inferred,relabelled,contact\n"));
    let relabelled_rows: Vec<&str> = csv.lines().filter(|l| l.ends_with(",1,0") || l.ends_with(",1,1")).collect();
    assert_eq!(relabelled_rows.len(), 4, "{relabelled_rows:?}");
    assert!(relabelled_rows.iter().all(|l| l.contains("_wrist,")));
    let bad = run.run(&swapped, &["--min-confidence", "1.5"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--min-confidence"));
    let out = run.run(&swapped, &["--keep-labels", "-q"]);
    assert!(out.status.success());
    assert!(out.stderr.is_empty(), "-q prints nothing");
    assert!(run.output().frames.iter().all(|f| !f.extra.contains_key("relabelled")));
}

#[test]
fn binary_and_oversized_inputs_are_refused_before_they_are_read_whole() {
    let run = Run::new();
    // Once read to the end before the first check: /dev/zero until memory ran out.
    run.expect_bad_input(Path::new("/dev/zero"), &[], &["/dev/zero", "a NUL byte at offset 0"]);
    let nuls = run.path("nuls.pose2d.json");
    std::fs::write(&nuls, vec![0u8; 1 << 20]).unwrap();
    run.expect_bad_input(&nuls, &[], &["nuls.pose2d.json", "a NUL byte at offset 0"]);
    let huge = run.path("huge.pose2d.json");
    std::fs::File::create(&huge).unwrap().set_len(1 << 30).unwrap();
    run.expect_bad_input(&huge, &[], &["huge.pose2d.json", "larger than 512 MiB"]);
    let bvh = run.write("motion.pose2d.json", "HIERARCHY\nROOT Hips\n");
    run.expect_bad_input(&bvh, &[], &["motion.pose2d.json", "not a JSON document"]);
}

/// `--help` says the actual defaults, and the pose3d says whether its fps was the file's or assumed.
#[test]
fn help_shows_the_defaults_and_the_fps_source_is_recorded() {
    let help = Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(!help.contains("the library's"), "{help}");
    for flag in ["--travel <TRAVEL>", "--scale <SCALE>", "--scale-segments <SCALE_SEGMENTS>"] {
        let text = help.split(flag).nth(1).unwrap_or_default();
        let entry = text.split("\n      --").next().unwrap_or_default();
        assert!(entry.contains("[default: "), "{flag}: {entry}");
    }
    let run = Run::new();
    assert!(run.run(&fixture("pose2d/cmu-002-01-walk.pose2d.json"), &["-q"]).status.success());
    let with_fps = run.output();
    let mut doc = pose2d::Document::read(&fixture("pose2d/cmu-002-01-walk.pose2d.json")).unwrap();
    assert!(doc.fps.is_some());
    doc.fps = None;
    let mut text = Vec::new();
    doc.write_json(&mut text).unwrap();
    let no_fps = run.write("no-fps.pose2d.json", std::str::from_utf8(&text).unwrap());
    let out = run.run(&no_fps, &[]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("assumed: the file has no fps"));
    assert_eq!(with_fps.extra["fps_source"], "file");
    assert_eq!(run.output().extra["fps_source"], "assumed");
}

/// The summary's second line names the commands that take the pose3d further, with its real
/// path quoted for the shell: pasted into `sh`, they run. CSV, `-` and `-q` print no such line.
#[test]
fn the_summary_names_the_next_commands_and_they_run() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let output = run.path("it's a walk.pose3d.json");
    let out = run.run_to(&walk, &output, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let dir = run.dir.path().display();
    let quoted = format!("'{dir}/it'\\''s a walk.pose3d.json'");
    let next = stderr.lines().nth(1).unwrap_or_default();
    assert_eq!(
        next,
        format!(
            "next: reconstruct analyze {quoted} -o '{dir}/it'\\''s a walk-report'   |   \
             reconstruct export-bvh {quoted} -o '{dir}/it'\\''s a walk.bvh'"
        )
    );
    let binaries = Path::new(env!("CARGO_BIN_EXE_reconstruct")).parent().unwrap();
    let path = format!("{}:{}", binaries.display(), std::env::var("PATH").unwrap_or_default());
    for command in next.trim_start_matches("next: ").split("   |   ") {
        let ran = Command::new("sh").args(["-c", command]).env("PATH", &path).output().unwrap();
        assert!(ran.status.success(), "{command}: {}", String::from_utf8_lossy(&ran.stderr));
    }
    assert!(run.path("it's a walk-report/report.html").is_file());
    assert!(run.path("it's a walk.bvh").is_file());

    // With --bvh written already, only analyze is left; a plain name stays unquoted.
    let bvh = run.path("walk.bvh");
    let out = run.run(&walk, &["--bvh", bvh.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let out_json = run.path("out.json");
    assert!(
        stderr.ends_with(&format!("\nnext: reconstruct analyze {} -o {dir}/out-report\n", out_json.display())),
        "{stderr}"
    );
    for (output, extra) in [(run.path("out.csv"), &[][..]), (PathBuf::from("-"), &[][..]), (out_json, &["-q"][..])] {
        let out = run.run_to(&walk, &output, extra);
        assert!(out.status.success());
        assert!(!String::from_utf8_lossy(&out.stderr).contains("next:"), "{}", output.display());
    }
}

#[test]
fn scale_flags_out_of_range_name_the_flag_and_a_descriptor_output_gets_no_next_line() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    for (flag, value, needle) in [
        ("--scale-quantile", "2", "'--scale-quantile <SCALE_QUANTILE>': must be 0 to 1, got 2"),
        ("--scale-window", "0", "'--scale-window <SCALE_WINDOW>': must be 1 to 108000 frames, got 0"),
    ] {
        let out = run.run(&walk, &[flag, value]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle) && !stderr.contains("cmu-002-01-walk"), "{stderr}");
    }
    // `-o /dev/stdout` with standard output sent to a file: the next commands named
    // /dev/stdout-report.
    let captured = run.path("captured.json");
    let out = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg(&walk)
        .args(["-o", "/dev/stdout", "--model"])
        .arg(run.path("model.bin"))
        .stdout(std::fs::File::create(&captured).unwrap())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("next:"), "{stderr}");
    assert!(std::fs::read_to_string(&captured).unwrap().starts_with('{'));
}

#[test]
fn a_top_k_whose_output_could_not_be_read_back_is_refused() {
    let run = Run::new();
    let walk = fixture("pose2d/cmu-002-01-walk.pose2d.json");
    let frames = pointlight_skeleton::pose2d::Document::read(&walk).unwrap().frames.len();
    let out = run.run(&walk, &["--top-k", "2048"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("--top-k 2048 over the {frames} frames")), "{stderr}");
    assert!(!run.path("out.json").exists());
    let most = 100_000 / frames;
    assert!(stderr.contains(&format!("give --top-k {most} or less")), "{stderr}");
}

#[test]
fn an_image_a_video_or_a_pose3d_given_as_clicks_is_named_with_the_command_that_takes_it() {
    let dir = tempfile::tempdir().unwrap();
    let image = dir.path().join("frame.png");
    std::fs::write(&image, b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR").unwrap();
    let video = dir.path().join("clip.mp4");
    std::fs::write(&video, b"\0\0\0\x18ftypmp42").unwrap();
    let pose3d = fixture("pose3d/cmu-002-01-walk.pose3d.json");
    let copied = dir.path().join("walk.json");
    std::fs::copy(&pose3d, &copied).unwrap();
    let cases: [(&Path, &str); 4] = [
        (&image, "this is an image, not clicks: click its joints with `reconstruct annotate "),
        (&video, "this is a video, not clicks: click its joints with `reconstruct annotate "),
        (&pose3d, "this is a pose3d file (3D poses, what reconstruct writes): `reconstruct analyze "),
        // Known by its content, whatever its name.
        (&copied, "`reconstruct export-bvh "),
    ];
    let output = dir.path().join("out.pose3d.json");
    for (input, hint) in cases {
        let run = Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg(input).arg("-o").arg(&output).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(&input.display().to_string()) && stderr.contains(hint), "{input:?}: {stderr}");
        assert!(!output.exists());
    }
    // A pose2d's own errors get no such hint.
    let bad = dir.path().join("bad.pose2d.json");
    std::fs::write(&bad, "{\"version\": 1}").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg(&bad).arg("-o").arg(&output).output().unwrap();
    assert!(!String::from_utf8_lossy(&run.stderr).contains("this is"), "{run:?}");
}

#[test]
fn a_bare_reconstruct_prints_its_help_with_the_subcommands() {
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct")).output().unwrap();
    let text = String::from_utf8_lossy(&run.stderr).to_string() + &String::from_utf8_lossy(&run.stdout);
    assert_eq!(run.status.code(), Some(2), "{text}");
    for word in ["Usage: reconstruct", "annotate", "export-bvh", "analyze", "import", "--output"] {
        assert!(text.contains(word), "{word}: {text}");
    }
    assert!(!text.contains("required arguments were not provided"), "{text}");
}
