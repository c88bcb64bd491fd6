//! The `eval` binary's bad-input paths: exit code 2 and a message naming the file.

use pointlight_skeleton::Joint;
use std::process::Command;

const FRAME_RATES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/frame-rates.txt");

fn eval(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_eval")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_missing_mocap_folder_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere");
    let (code, err) = eval(&["tune", "--mocap", missing.to_str().unwrap(), "--frame-rates", FRAME_RATES]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nowhere") && err.contains("no mocap folder"), "{err}");
    // A missing frame-rates file is bad input too, named.
    let (code, err) = eval(&["tune", "--frame-rates", missing.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nowhere"), "{err}");
}

#[test]
fn compare_rejects_unreadable_and_mismatched_files() {
    let dir = tempfile::tempdir().unwrap();
    let doc = |frames: &[u64]| {
        let rows: Vec<String> = frames
            .iter()
            .map(|f| {
                let points: Vec<String> =
                    (0..12).map(|j| format!("[{}, {}, 0.5]", j as f64 * 0.1, 1.0 - j as f64 * 0.05)).collect();
                format!("{{\"frame\": {f}, \"points\": [{}]}}", points.join(", "))
            })
            .collect();
        let joints = Joint::ALL.map(|j| j.name());
        format!(
            "{{\"version\": 1, \"units\": \"m\", \"joints\": {:?}, \"fps\": 30.0, \"frames\": [{}]}}",
            joints,
            rows.join(", ")
        )
    };
    let truth = dir.path().join("truth.pose3d.json");
    let other = dir.path().join("other.pose3d.json");
    std::fs::write(&truth, doc(&[0, 1, 2])).unwrap();
    std::fs::write(&other, doc(&[0, 1, 3])).unwrap();
    let (code, out) = eval(&["compare", truth.to_str().unwrap(), truth.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    let (code, err) = eval(&["compare", truth.to_str().unwrap(), other.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("other.pose3d.json") && err.contains("same frame numbers"), "{err}");
    assert!(err.contains("(after 2 alike: frame 2 against frame 3)"), "{err}");
    std::fs::write(&other, "{\"version\": 1,").unwrap();
    let (code, err) = eval(&["compare", truth.to_str().unwrap(), other.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("other.pose3d.json"), "{err}");
}
