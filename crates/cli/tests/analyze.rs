//! `reconstruct analyze` end to end, and the HTML report in headless Chromium (skipped without
//! node, Chromium or tests/e2e/node_modules, unless POINTLIGHT_REQUIRE_BROWSER=1).

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "common/browser.rs"]
mod browser;
use browser::WORKSPACE;

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/pose3d")).join(name)
}

fn analyze(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_reconstruct")).arg("analyze").args(args).output().unwrap()
}

#[test]
fn writes_every_report_file_with_the_filter_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let input = fixture("cmu-002-01-walk.pose3d.json");
    let run = analyze(&[
        input.as_os_str(),
        "--mass".as_ref(),
        "70".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
        "--window".as_ref(),
        "9".as_ref(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.ends_with(&format!("next: open {} in a browser\n", out.join("report.html").display())), "{stderr}");
    let kinematics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("kinematics.json")).unwrap()).unwrap();
    assert_eq!(kinematics["savitzky_golay"]["window"], 9);
    assert_eq!(kinematics["savitzky_golay"]["order"], 3);
    let frames = kinematics["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 171);
    let wrist = &frames[80]["joints"]["left_wrist"];
    let speed = wrist["speed"].as_f64().unwrap();
    let v: Vec<f64> = wrist["velocity"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let d: Vec<f64> = wrist["direction"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!((v.iter().map(|x| x * x).sum::<f64>().sqrt() - speed).abs() < 1e-9);
    assert!((0..3).all(|k| (d[k] * speed - v[k]).abs() < 1e-9));
    assert!(frames[80]["angles"]["right_knee_flexion"].is_number());

    let coordination: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("coordination.json")).unwrap()).unwrap();
    // Walking: the legs move in anti-phase, half a stride (about 0.5 s for this subject) apart.
    let ankles = coordination["symmetry"].as_array().unwrap().iter().find(|s| s["pair"] == "ankle_speed").unwrap();
    let lag = ankles["lag_s"].as_f64().unwrap().abs();
    assert!(lag > 0.4 && lag < 0.7, "{ankles}");
    assert_eq!(coordination["sequences"].as_array().unwrap().len(), 4);

    // About 108 steps a minute, 1.2 m strides, 58 % stance (the mocap's world frame, y up).
    let gait: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("gait.json")).unwrap()).unwrap();
    let m = &gait["measures"];
    assert_eq!((m["kind"].as_str(), m["steps"].as_u64()), (Some("walk"), Some(4)), "{gait}");
    assert!((m["cadence_steps_per_min"].as_f64().unwrap() - 108.0).abs() < 3.0, "{gait}");
    assert!((m["stride_length_m"].as_f64().unwrap() - 1.2).abs() < 0.1, "{gait}");
    assert!((m["stance_percent"].as_f64().unwrap() - 58.0).abs() < 5.0, "{gait}");
    let joints = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    assert_eq!(joints.lines().count(), 1 + 171 * 12);
    let frames_csv = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    assert_eq!(frames_csv.lines().count(), 1 + 171);
    let energy: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("energy.json")).unwrap()).unwrap();
    assert_eq!(energy["body_mass_kg"], 70.0);
    assert!(energy["limbs"][2]["positive_work_j"].as_f64().unwrap() > 0.0);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("| left_ankle |") && summary.contains("Table 4.1"));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let rows = |kind: &str| csv.lines().filter(|l| l.starts_with(&format!("{kind},"))).count();
    assert_eq!((rows("speed_m_s"), rows("angle_deg"), rows("positive_work_j")), (12, 14, 4), "{csv}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Self-contained: nothing to fetch (the only URL is the SVG namespace, which is never loaded).
    for fetch in ["src=", "href=", "<link", "@import", "url(", "fetch("] {
        assert!(!html.contains(fetch), "the page would fetch something: {fetch}");
    }
    // Speed, four of angles, energy, and the peak-speed sequence.
    assert!(html.contains("<canvas") && html.matches("<svg").count() == 7);
}

/// The shipped example, reconstructed: some joint is fastest in the clip's first or last 5 frames
/// (window 11), where the filter has no neighbours on one side (the right leg was once judged
/// "proximal to distal" on such a frame). No peak is now taken from those frames, and every limb
/// judged has a true peak for each joint; the walk's gait is measured.
#[test]
fn the_example_walk_is_not_judged_on_its_edge_frames() {
    let dir = tempfile::tempdir().unwrap();
    let pose3d = dir.path().join("walk.pose3d.json");
    let example = Path::new(WORKSPACE).join("examples/walk.pose2d.json");
    // The model's mean body is the walker's own (subject 002 is in the released model's data), so
    // the gait below is a walk's; with lengths estimated on 86 frames it reads as a slow run.
    let lift = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg(&example)
        .args(["--mean-lengths", "-o"])
        .arg(&pose3d)
        .output()
        .unwrap();
    assert!(lift.status.success(), "{}", String::from_utf8_lossy(&lift.stderr));
    let out = dir.path().join("report");
    let run = analyze(&[pose3d.as_os_str(), "-o".as_ref(), out.as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let joints = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    let mut fastest: std::collections::BTreeMap<String, (u64, f64)> = Default::default();
    for row in joints.lines().skip(1).map(|l| l.split(',').collect::<Vec<_>>()) {
        let (frame, speed): (u64, f64) = (row[0].parse().unwrap(), row[9].parse().unwrap());
        let best = fastest.entry(row[2].to_string()).or_insert((frame, speed));
        if speed > best.1 {
            *best = (frame, speed);
        }
    }
    let at_edges = fastest.values().filter(|&&(f, _)| !(5..81).contains(&f)).count();
    assert!(at_edges > 0, "no joint is fastest at the edges, so this test tests nothing: {fastest:?}");
    let coordination: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("coordination.json")).unwrap()).unwrap();
    for s in coordination["sequences"].as_array().unwrap() {
        for p in s["peaks"].as_array().unwrap() {
            let index = p["index"].as_u64().unwrap();
            assert!((5..81).contains(&index), "{} of {} at {index}", p["joint"], s["limb"]);
        }
        let judged = s["proximal_to_distal"].is_boolean();
        let all_peaks = s["peaks"].as_array().unwrap().iter().all(|p| p["is_peak"] == true);
        assert_eq!(judged, all_peaks, "{s}");
        assert_eq!(s["not_judged"].is_null(), judged, "{s}");
    }
    let gait: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("gait.json")).unwrap()).unwrap();
    let cadence = gait["measures"]["cadence_steps_per_min"].as_f64().unwrap();
    assert!((100.0..115.0).contains(&cadence), "{gait}");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("away from the first and last 5 frames"), "{summary}");
}

/// Without a mass, no energy; a punch has no periodic stepping, and the gait says so.
#[test]
fn without_mass_there_is_no_energy_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("cmu-002-05-punch.pose3d.json");
    let run = analyze(&[input.as_os_str(), "-o".as_ref(), dir.path().as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(dir.path().join("report.html").exists() && !dir.path().join("energy.json").exists());
    let gait: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("gait.json")).unwrap()).unwrap();
    assert!(
        gait["measures"].is_null() && gait["not_judged"].as_str().unwrap().starts_with("not a walk or run"),
        "{gait}"
    );
    let frames = std::fs::read_to_string(dir.path().join("frames.csv")).unwrap();
    assert!(!frames.lines().next().unwrap().contains("energy"), "no energy columns without a mass");
}

#[test]
fn bad_input_exits_with_code_2_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let input = fixture("cmu-002-01-walk.pose3d.json");
    let walk = std::fs::read_to_string(&input).unwrap();
    let fps = "\"fps\":59.998800023999515";
    let absurd_fps = dir.path().join("fast.pose3d.json");
    std::fs::write(&absurd_fps, walk.replace(fps, "\"fps\":1e308")).unwrap();
    let absurd_point = dir.path().join("far.pose3d.json");
    std::fs::write(&absurd_point, walk.replacen("[0.156924,", "[1e308,", 1)).unwrap();
    let mut document: serde_json::Value = serde_json::from_str(&walk).unwrap();
    document["frames"].as_array_mut().unwrap().truncate(4);
    let short = dir.path().join("short.pose3d.json");
    std::fs::write(&short, document.to_string()).unwrap();
    // Every joint at the origin: the report had NaN and ±inf in it.
    let mut collapsed: serde_json::Value = serde_json::from_str(&walk).unwrap();
    for frame in collapsed["frames"].as_array_mut().unwrap() {
        frame["points"] = serde_json::json!(vec![[0.0, 0.0, 0.0]; 12]);
    }
    let origin = dir.path().join("origin.pose3d.json");
    std::fs::write(&origin, collapsed.to_string()).unwrap();
    // Every joint on one vertical line, every segment of some length: NaN and ±inf again.
    let mut line: serde_json::Value = serde_json::from_str(&walk).unwrap();
    for frame in line["frames"].as_array_mut().unwrap() {
        frame["points"] = serde_json::json!((0..12).map(|j| [0.0, 0.1 * j as f64, 0.0]).collect::<Vec<_>>());
    }
    let upright = dir.path().join("line.pose3d.json");
    std::fs::write(&upright, line.to_string()).unwrap();
    // A placed clip's floor and contacts, malformed.
    let mut placed: serde_json::Value = serde_json::from_str(&walk).unwrap();
    placed["floor"] = serde_json::json!({ "up": [0.0, 2.0, 0.0], "height": 0.0 });
    let tilted = dir.path().join("floor.pose3d.json");
    std::fs::write(&tilted, placed.to_string()).unwrap();
    let mut placed: serde_json::Value = serde_json::from_str(&walk).unwrap();
    for frame in placed["frames"].as_array_mut().unwrap() {
        frame["contacts"] = serde_json::json!(["left"]);
    }
    placed["frames"][3]["contacts"] = serde_json::json!(["middle"]);
    let feet = dir.path().join("feet.pose3d.json");
    std::fs::write(&feet, placed.to_string()).unwrap();
    let cases: [(Vec<&std::ffi::OsStr>, &str); 15] = [
        (
            vec![upright.as_os_str(), "-o".as_ref(), out.as_os_str()],
            "line.pose3d.json: frame 0: the hip line lies along the trunk",
        ),
        (
            vec![tilted.as_os_str(), "-o".as_ref(), out.as_os_str()],
            "floor.pose3d.json: floor must be {\"up\": [x, y, z] (a unit vector)",
        ),
        (
            vec![feet.as_os_str(), "-o".as_ref(), out.as_os_str()],
            "feet.pose3d.json, frame 3: contacts must be a list of \"left\" and \"right\", each at most once, got [\"middle\"]",
        ),
        (
            vec![origin.as_os_str(), "-o".as_ref(), out.as_os_str()],
            "origin.pose3d.json: frame 0: segment shoulders has no length",
        ),
        // A degree-84 fit followed the noise: 21 km/s.
        (
            vec![
                input.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
                "--window".as_ref(),
                "85".as_ref(),
                "--order".as_ref(),
                "84".as_ref(),
            ],
            "order must be 2 (for accelerations) to 6 and below the window 85, got 84",
        ),
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--window".as_ref(), "8".as_ref()],
            "--window, --order: Savitzky-Golay window must be odd, 3 to 1001, got 8",
        ),
        // A kernel of window² weights: once an allocation abort.
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--window".as_ref(), "1000000001".as_ref()],
            "window must be odd, 3 to 1001, got 1000000001",
        ),
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--mass=-3".as_ref()],
            "'--mass <MASS>': must be 1 to 1000 kg, got -3.0",
        ),
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--mass=1e308".as_ref()],
            "'--mass <MASS>': must be 1 to 1000 kg, got 1e308",
        ),
        // Once exit 0 with inf and NaN in the tables.
        (
            vec![absurd_fps.as_os_str(), "-o".as_ref(), out.as_os_str()],
            "fast.pose3d.json: fps must be 0.1 to 10000 fps",
        ),
        (
            vec![absurd_point.as_os_str(), "-o".as_ref(), out.as_os_str()],
            "far.pose3d.json, frame 0: joint left_shoulder: x must be within ±10000 m, got 1e308",
        ),
        (vec![input.as_os_str(), "-o".as_ref(), "-".as_ref()], "a folder cannot be standard output"),
        (vec!["nowhere.pose3d.json".as_ref(), "-o".as_ref(), out.as_os_str()], "nowhere.pose3d.json"),
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--window".as_ref(), "201".as_ref()],
            "cmu-002-01-walk.pose3d.json: the sequence has 171 frames, fewer than the Savitzky-Golay window of 201; \
             try --window 171 (odd, at most the clip's frames)",
        ),
        (
            vec![short.as_os_str(), "-o".as_ref(), out.as_os_str(), "--window".as_ref(), "5".as_ref()],
            "the sequence has 4 frames, fewer than the Savitzky-Golay window of 5; try --window 3 --order 2",
        ),
    ];
    for (args, needle) in cases {
        let run = analyze(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle), "{needle}: {stderr}");
    }
    assert!(!out.exists(), "nothing is written for bad input");
}

/// The page in headless Chromium (tests/e2e/report.mjs): the charts' cursor follows the slider,
/// the values under the pointer are the page's, no chart text overlaps, nothing overflows at
/// 480 px, the figure has a legend and a head and zooms. Screenshots go to the report folder (or
/// to $REPORT_SHOTS, to look at).
#[test]
fn the_report_works_in_headless_chromium() {
    if !pointlight_testkit::browser() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("cmu-002-01-walk.pose3d.json");
    let run = analyze(&[input.as_os_str(), "--mass".as_ref(), "75".as_ref(), "-o".as_ref(), dir.path().as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let shots = std::env::var_os("REPORT_SHOTS").map_or_else(|| dir.path().to_owned(), PathBuf::from);
    let check = Command::new("node")
        .arg(Path::new(WORKSPACE).join("tests/e2e/report.mjs"))
        .arg(dir.path().join("report.html"))
        .arg(&shots)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&check.stderr));
    assert!(stdout.starts_with("ok\n"), "{stdout}");
    for shot in ["report-1280.png", "report-480.png"] {
        let png = std::fs::read(shots.join(shot)).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 20_000, "{shot}: {} bytes", png.len());
    }
}

#[test]
fn the_report_folder_is_written_whole_and_only_over_an_earlier_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let input = fixture("cmu-002-05-punch.pose3d.json");
    let run = |extra: &[&str]| {
        let mut args: Vec<&std::ffi::OsStr> = vec![input.as_os_str(), "-o".as_ref(), out.as_os_str()];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        analyze(&args)
    };
    assert!(run(&["--mass", "70"]).status.success());
    assert!(out.join("energy.json").exists());
    // A rerun replaces the earlier report whole: its energy file goes with it.
    assert!(run(&[]).status.success());
    assert!(out.join("report.html").exists() && !out.join("energy.json").exists());
    let beside: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(beside, ["report"], "no temporary folder is left beside it");

    // A folder with other files in it is not replaced.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let refused = run(&[]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("report") && stderr.contains("notes.txt"), "{stderr}");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    std::fs::remove_file(out.join("notes.txt")).unwrap();

    // An input that is one of the report's files would go with the folder.
    let inside = out.join("kinematics.json");
    std::fs::copy(&input, &inside).unwrap();
    let refused = analyze(&[inside.as_os_str(), "-o".as_ref(), out.as_os_str()]);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is the input"), "{stderr}");
    assert_eq!(std::fs::read(&inside).unwrap(), std::fs::read(&input).unwrap());

    // A folder that cannot be made is a bad -o, found before the analysis, as exit 2.
    let file = dir.path().join("file");
    std::fs::write(&file, "x").unwrap();
    for (bad, needle) in [(file.join("report"), "lies under a file"), ("/proc/self/report".into(), "/proc/self")] {
        let refused = analyze(&[input.as_os_str(), "-o".as_ref(), bad.as_os_str()]);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("cannot be written") && stderr.contains(needle) && !stderr.contains(".report."),
            "{stderr}"
        );
    }
}

/// A pose2d file given to analyze or export-bvh by mistake is named as one, with what to run.
#[test]
fn a_pose2d_input_is_named_as_such() {
    let pose2d =
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/pose2d/cmu-002-01-walk.pose2d.json"));
    let dir = tempfile::tempdir().unwrap();
    for command in [&["analyze"][..], &["export-bvh"][..]] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_reconstruct"))
            .args(command)
            .arg(pose2d)
            .arg("-o")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("this is a pose2d (2D) file; run `reconstruct"), "{command:?}: {stderr}");
    }
}

/// The walk's clicks as annotate writes them with `--every 2`: frames 0, 2, 4, ... at 30 fps.
fn annotated_every_second_frame(dir: &Path) -> PathBuf {
    use pointlight_annotate::{JointState, Session, Source};
    let walk =
        pointlight_skeleton::pose2d::Document::read(&Path::new(WORKSPACE).join("examples/walk.pose2d.json")).unwrap();
    let images = dir.join("frames");
    std::fs::create_dir(&images).unwrap();
    for f in &walk.frames {
        std::fs::write(images.join(format!("{:04}.png", f.frame)), b"png").unwrap();
    }
    let output = dir.join("every2.pose2d.json");
    let mut session = Session::open(&Source::open(&images).unwrap(), &output, Some(2), Some(30.0)).unwrap();
    session.set_media([640.0, 480.0], None).unwrap();
    for f in walk.frames.iter().filter(|f| f.frame % 2 == 0) {
        let joints = f.points.map(|p| p.map_or(JointState::Hidden, |p| JointState::Clicked(p.uv)));
        session.set_frame(f.frame, joints).unwrap();
    }
    session.save().unwrap();
    output
}

#[test]
fn every_second_frame_annotated_gives_the_same_speeds_and_bvh_timing() {
    let dir = tempfile::tempdir().unwrap();
    let lift = |input: &Path, name: &str| {
        let pose3d = dir.path().join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
            .arg(input)
            .args(["--mean-lengths", "-q", "-o"])
            .arg(&pose3d)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        pose3d
    };
    let every2 = lift(&annotated_every_second_frame(dir.path()), "every2.pose3d.json");
    let full = lift(&Path::new(WORKSPACE).join("examples/walk.pose2d.json"), "full.pose3d.json");
    let mean_ankle_speed = |pose3d: &Path, name: &str| {
        let out = dir.path().join(name);
        let run = analyze(&[pose3d.as_os_str(), "-o".as_ref(), out.as_os_str()]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let joints = std::fs::read_to_string(out.join("joints.csv")).unwrap();
        let header: Vec<&str> = joints.lines().next().unwrap().split(',').collect();
        let (time, speed) = (header.iter().position(|h| *h == "time_s").unwrap(), 9);
        let rows: Vec<Vec<f64>> = joints
            .lines()
            .skip(1)
            .filter(|l| l.contains(",left_ankle,"))
            .map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect())
            .collect();
        let mean = rows.iter().map(|r| r[speed]).sum::<f64>() / rows.len() as f64;
        (mean, rows.iter().find(|r| r[0] == 60.0).map(|r| r[time]))
    };
    let (full_speed, full_t60) = mean_ankle_speed(&full, "full-report");
    let (every2_speed, every2_t60) = mean_ankle_speed(&every2, "every2-report");
    assert!((every2_speed / full_speed - 1.0).abs() < 0.15, "left ankle {every2_speed} against {full_speed} m/s");
    assert_eq!(full_t60, Some(2.0));
    assert_eq!(every2_t60, Some(2.0), "frame 60 is at 2 s however many frames were annotated");
    // The BVH plays at the annotated frames' own rate.
    let bvh = dir.path().join("every2.bvh");
    let out = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg("export-bvh")
        .arg(&every2)
        .arg("-o")
        .arg(&bvh)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read_to_string(&bvh).unwrap().contains("Frame Time: 0.066666667"));
    // Uneven spacing is refused by both, naming the frames.
    let text = std::fs::read_to_string(&every2).unwrap().replace("{\"frame\":4,", "{\"frame\":5,");
    let uneven = dir.path().join("uneven.pose3d.json");
    std::fs::write(&uneven, text).unwrap();
    let run = analyze(&[uneven.as_os_str(), "-o".as_ref(), dir.path().join("r").as_os_str()]);
    assert_eq!(run.status.code(), Some(2), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("frames 2 and 5 are 3 apart"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let out = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .arg("export-bvh")
        .arg(&uneven)
        .arg("-o")
        .arg(&bvh)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The shipped example, reconstructed as a user would (lengths estimated), reads as the walk its
/// truth is, with the truth's cadence and stance within 10 %, once placed on its floor; unplaced
/// (`--unplaced`: no travel along the camera's axis) it measures a stance near half the stride,
/// where contacts cannot tell a walk from a run, and the report names neither and says why.
#[test]
fn the_placed_example_reads_as_a_walk_and_a_gait_the_contacts_cannot_tell_is_not_named() {
    let dir = tempfile::tempdir().unwrap();
    let lift = |name: &str, extra: &[&str]| {
        let pose3d = dir.path().join(name);
        let run = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
            .arg(Path::new(WORKSPACE).join("examples/walk.pose2d.json"))
            .arg("-o")
            .arg(&pose3d)
            .args(extra)
            .output()
            .unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        pose3d
    };
    let (placed, unplaced) = (lift("walk.pose3d.json", &[]), lift("unplaced.pose3d.json", &["--unplaced"]));
    let truth = Path::new(WORKSPACE).join("examples/walk.truth.pose3d.json");
    let mut measured = Vec::new();
    for (input, kind) in [(unplaced.as_path(), "walk or run"), (placed.as_path(), "walk"), (truth.as_path(), "walk")] {
        let out = dir.path().join(kind.replace(' ', "-"));
        let run = analyze(&[input.as_os_str(), "-o".as_ref(), out.as_os_str()]);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let gait: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("gait.json")).unwrap()).unwrap();
        assert_eq!(gait["measures"]["kind"], kind, "{input:?}: {gait}");
        let number = |key: &str| gait["measures"][key].as_f64().unwrap();
        measured.push((number("cadence_steps_per_min"), number("stance_percent")));
        let html = std::fs::read_to_string(out.join("report.html")).unwrap();
        let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
        let explained = "from these contacts the gait cannot be named";
        assert_eq!(html.contains("id=\"gait-unnamed\""), kind == "walk or run", "{input:?}");
        assert_eq!(summary.contains(explained), kind == "walk or run", "{summary}");
        // Reconstructed motion says what its figures rest on; motion capture needs no such note.
        let reconstructed = input != truth;
        assert_eq!(html.contains("id=\"reconstructed\""), reconstructed, "{input:?}");
        let note = "Its bone lengths are estimated: distances, speeds, stride lengths and energies scale with them";
        let travel = if input == placed {
            "is found from its feet"
        } else {
            "travel towards or away from the camera is missing"
        };
        assert_eq!(summary.contains(note) && summary.contains(travel), reconstructed, "{summary}");
        // summary.csv holds the gait, the peak sequences and the symmetry too.
        let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
        assert!(csv.contains(&format!("\ngait,kind: {kind},")) && csv.contains("\ngait_percent,stance,"), "{csv}");
        for row in
            ["\npeak_lag_ms,left_arm left_shoulder>left_elbow,", "\nproximal_to_distal,left_leg,", "\nsymmetry_lag_s,"]
        {
            assert!(csv.contains(row), "{row}: {csv}");
        }
        assert!(csv.lines().all(|l| l.split(',').count() == 9), "every row has the header's 9 columns: {csv}");
    }
    let [(cadence, stance), (truth_cadence, truth_stance)] = [measured[1], measured[2]];
    assert!((cadence / truth_cadence - 1.0).abs() <= 0.1, "cadence {cadence} against the truth's {truth_cadence}");
    assert!((stance / truth_stance - 1.0).abs() <= 0.1, "stance {stance} % against the truth's {truth_stance} %");
}
