//! `train-prior gmm` end to end: a small CSV fits and reports JSON; bad CSV exits 2 naming file and line.

use std::process::Command;

fn train_prior() -> Command {
    Command::new(env!("CARGO_BIN_EXE_train-prior"))
}

#[test]
fn fits_a_csv_and_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("vectors.csv");
    let mut text = String::new();
    for i in 0..400 {
        let (cx, cy) = if i % 2 == 0 { (0.0, 0.0) } else { (8.0, 3.0) };
        let t = i as f64 * 0.37;
        text.push_str(&format!("{},{}\n", cx + t.sin(), cy + (1.7 * t).cos() * 0.5));
    }
    std::fs::write(&path, text).unwrap();
    let out = train_prior()
        .args([
            "gmm",
            "--input",
            path.to_str().unwrap(),
            "--components",
            "2",
            "--seed",
            "3",
            "--threads",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["samples"], 400);
    assert_eq!(report["dim"], 2);
    assert_eq!(report["threads"], 1);
    assert!(report["iterations"].as_u64().unwrap() >= 1);
    assert!(report["mean_log_likelihood"].as_f64().unwrap().is_finite());
    assert!(report["seconds_per_iteration"].as_f64().unwrap() >= 0.0);
}

#[test]
fn bad_csv_exits_2_with_path_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, "1,2\n3,4\n5,oops\n").unwrap();
    let out = train_prior().args(["gmm", "--input", path.to_str().unwrap(), "--components", "1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&format!("{}:3:", path.display())), "{stderr}");
    // More components than rows is bad input too.
    std::fs::write(&path, "1,2\n3,4\n").unwrap();
    let out = train_prior().args(["gmm", "--input", path.to_str().unwrap(), "--components", "5"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.csv"));
}

/// A setting out of its range is the flag's fault, named as such, not the data file's.
#[test]
fn a_setting_out_of_range_names_its_flag() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ok.csv");
    std::fs::write(&path, "1,2\n3,4\n5,6\n").unwrap();
    for (flag, value) in
        [("--max-iter", "0"), ("--n-init", "1001"), ("--tol", "-1"), ("--reg-covar", "nan"), ("--components", "0")]
    {
        let out = train_prior()
            .args(["gmm", "--input", path.to_str().unwrap(), &format!("{flag}={value}")])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(flag) && !stderr.contains("ok.csv"), "{flag} {value}: {stderr}");
    }
}
