//! `reconstruct analyze` end to end, and the HTML report in headless Chromium.

use std::path::{Path, PathBuf};
use std::process::Command;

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
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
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

    let energy: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("energy.json")).unwrap()).unwrap();
    assert_eq!(energy["body_mass_kg"], 70.0);
    assert!(energy["limbs"][2]["positive_work_j"].as_f64().unwrap() > 0.0);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("| left_ankle |") && summary.contains("Table 4.1"));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12 + 4);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Self-contained: nothing to fetch (the only URL is the SVG namespace, which is never loaded).
    for fetch in ["src=", "href=", "<link", "@import", "url(", "fetch("] {
        assert!(!html.contains(fetch), "the page would fetch something: {fetch}");
    }
    assert!(html.contains("<canvas") && html.matches("<svg").count() == 4);
}

#[test]
fn without_mass_there_is_no_energy_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("cmu-002-05-punch.pose3d.json");
    let run = analyze(&[input.as_os_str(), "-o".as_ref(), dir.path().as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(dir.path().join("report.html").exists() && !dir.path().join("energy.json").exists());
}

#[test]
fn bad_input_exits_with_code_2_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let input = fixture("cmu-002-01-walk.pose3d.json");
    let cases: [(Vec<&std::ffi::OsStr>, &str); 4] = [
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--window".as_ref(), "8".as_ref()],
            "window must be odd",
        ),
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--mass=-3".as_ref()],
            "--mass: body mass must be a positive number",
        ),
        (vec!["nowhere.pose3d.json".as_ref(), "-o".as_ref(), out.as_os_str()], "nowhere.pose3d.json"),
        (
            vec![input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--window".as_ref(), "201".as_ref()],
            "cmu-002-01-walk.pose3d.json: the sequence has 171 frames",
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

#[test]
fn the_report_loads_in_headless_chromium_without_console_errors() {
    if Command::new("chromium").arg("--version").output().map(|o| !o.status.success()).unwrap_or(true) {
        eprintln!("SKIPPED: Chromium is not installed (apt-get install -y chromium)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("cmu-002-05-punch.pose3d.json");
    let run = analyze(&[input.as_os_str(), "--mass".as_ref(), "75".as_ref(), "-o".as_ref(), dir.path().as_os_str()]);
    assert!(run.status.success());
    let shot = dir.path().join("report.png");
    let check = Command::new("bash")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/chromium_check.sh"))
        .args([dir.path().join("report.html").as_os_str(), shot.as_os_str()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(check.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&check.stderr));
    let png = std::fs::read(&shot).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 20_000, "screenshot of {} bytes", png.len());
}
