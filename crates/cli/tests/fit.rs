//! `train-prior fit` and `check-model` end to end, on small synthetic BVH files written here
//! (a Character Creator rig, centimetres, y up), so the test needs no shared data.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// (name, parent index, offset in cm) of a minimal CC rig; every joint rotates (ZXY).
const RIG: [(&str, Option<usize>, [f64; 3]); 14] = [
    ("CC_Base_Hip", None, [0.0, 100.0, 0.0]),
    ("CC_Base_L_Thigh", Some(0), [9.6, -3.0, 0.0]),
    ("CC_Base_L_Calf", Some(1), [0.0, -47.0, 0.0]),
    ("CC_Base_L_Foot", Some(2), [0.0, -49.0, 0.0]),
    ("CC_Base_R_Thigh", Some(0), [-9.6, -3.0, 0.0]),
    ("CC_Base_R_Calf", Some(4), [0.0, -47.0, 0.0]),
    ("CC_Base_R_Foot", Some(5), [0.0, -49.0, 0.0]),
    ("CC_Base_Spine", Some(0), [0.0, 25.0, 0.0]),
    ("CC_Base_L_Clavicle", Some(7), [3.0, 24.0, 0.0]),
    ("CC_Base_L_Upperarm", Some(8), [15.0, 0.0, 0.0]),
    ("CC_Base_L_Forearm", Some(9), [26.0, 0.0, 0.0]),
    ("CC_Base_R_Clavicle", Some(7), [-3.0, 24.0, 0.0]),
    ("CC_Base_R_Upperarm", Some(11), [-15.0, 0.0, 0.0]),
    ("CC_Base_R_Forearm", Some(12), [-26.0, 0.0, 0.0]),
];

/// Hands hang below the forearms as end joints of the chain.
fn bvh_text(frames: usize, phase: f64) -> String {
    let mut text = String::from("HIERARCHY\n");
    fn write_joint(text: &mut String, i: usize, depth: usize) {
        let (name, parent, offset) = RIG[i];
        let pad = "  ".repeat(depth);
        let kind = if parent.is_none() { "ROOT" } else { "JOINT" };
        let channels = if parent.is_none() {
            "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        } else {
            "3 Zrotation Xrotation Yrotation"
        };
        let _ = writeln!(
            text,
            "{pad}{kind} {name}\n{pad}{{\n{pad}  OFFSET {} {} {}\n{pad}  CHANNELS {channels}",
            offset[0], offset[1], offset[2]
        );
        let children: Vec<usize> = (0..RIG.len()).filter(|&c| RIG[c].1 == Some(i)).collect();
        if name.ends_with("Forearm") {
            let side = if name.contains("_L_") { ("L", 25.0) } else { ("R", -25.0) };
            let _ = writeln!(
                text,
                "{pad}  JOINT CC_Base_{}_Hand\n{pad}  {{\n{pad}    OFFSET {} 0 0\n{pad}    CHANNELS 3 Zrotation Xrotation Yrotation\n{pad}    End Site\n{pad}    {{\n{pad}      OFFSET 5 0 0\n{pad}    }}\n{pad}  }}",
                side.0, side.1
            );
        } else if children.is_empty() {
            let _ = writeln!(text, "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET 0 -5 10\n{pad}  }}");
        }
        for c in children {
            write_joint(text, c, depth + 1);
        }
        let _ = writeln!(text, "{pad}}}");
    }
    write_joint(&mut text, 0, 0);
    // Channel order follows the hierarchy walk: depth first, hands right after their forearms.
    let channel_count = 6 + 3 * (RIG.len() - 1) + 3 * 2;
    let _ = writeln!(text, "MOTION\nFrames: {frames}\nFrame Time: 0.0166667");
    for f in 0..frames {
        let t = f as f64 * 0.05 + phase;
        let values: Vec<String> = (0..channel_count)
            .map(|c| {
                let v = match c {
                    0 => t * 10.0,
                    1 | 2 => 0.0,
                    3..=5 => 10.0 * (t + c as f64).sin(),
                    _ => 35.0 * (t * (1.0 + 0.1 * c as f64) + c as f64).sin(),
                };
                format!("{v:.4}")
            })
            .collect();
        let _ = writeln!(text, "{}", values.join(" "));
    }
    text
}

fn mocap_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for (subject, trial, phase) in [("001", "01", 0.0), ("001", "02", 2.0), ("002", "01", 4.0)] {
        let folder = dir.path().join(subject);
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join(format!("{subject}_{trial}.bvh")), bvh_text(240, phase)).unwrap();
    }
    dir
}

fn train_prior(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_train-prior")).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn fit(data: &Path, model: &Path, extra: &[&str]) -> Output {
    let mut args =
        vec!["fit", s(data), "--output", s(model), "--components", "3", "--coupling-components", "2", "--quiet"];
    args.extend_from_slice(extra);
    train_prior(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn fit_writes_model_card_and_table_and_check_model_reproduces_it() {
    let data = mocap_dir();
    let out = tempfile::tempdir().unwrap();
    let model = out.path().join("prior-v1.bin");
    let table = out.path().join("heldout.json");
    let o = fit(data.path(), &model, &["--exclude-subject", "002", "--record-heldout", s(&table)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let prior = pointlight_prior::Prior::load(&model).unwrap();
    let info = prior.info();
    assert_eq!(info.data.origin.files, 2);
    assert_eq!(info.data.origin.excluded_subjects, ["002"]);
    let held_out = info.held_out.as_ref().expect("subject 002 is scored");
    assert_eq!(held_out.poses, 120, "240 frames, every 2nd");
    assert_eq!(info.data.poses, 2 * 2 * 120, "two trials, mirrored");

    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("prior-v1.json")).unwrap()).unwrap();
    assert_eq!(card["checksum_sha256"], pointlight_prior::checksum_hex(&std::fs::read(&model).unwrap()));
    assert_eq!(card["model"]["training"]["components"], 3);
    let rows: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    assert_eq!(rows["rows"].as_array().unwrap().len(), 1);
    assert_eq!(rows["rows"][0]["held_out"]["total"], serde_json::json!(held_out.log_likelihood.total));

    // The same configuration again replaces its row; evidence lands in the card.
    let model2 = out.path().join("again.bin");
    let o = fit(
        data.path(),
        &model2,
        &["--exclude-subject", "002", "--record-heldout", s(&table), "--evidence", s(&table)],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(&model).unwrap(), std::fs::read(&model2).unwrap(), "training is deterministic");
    let card2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("again.json")).unwrap()).unwrap();
    assert_eq!(card2["evidence"]["rows"].as_array().unwrap().len(), 1);

    let o = train_prior(&["check-model", s(&model), "--mocap", s(data.path())]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("bit for bit"));

    // Other data: the digest check fails, naming the model.
    std::fs::write(data.path().join("001/001_02.bvh"), bvh_text(240, 2.5)).unwrap();
    let o = train_prior(&["check-model", s(&model), "--mocap", s(data.path())]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("differs") && stderr(&o).contains("prior-v1.bin"), "{}", stderr(&o));
}

#[test]
fn bad_inputs_exit_2_naming_the_file_and_write_nothing() {
    let data = mocap_dir();
    let out = tempfile::tempdir().unwrap();
    let model = out.path().join("m.bin");

    let o = fit(&data.path().join("nope.bvh"), &model, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.bvh"), "{}", stderr(&o));

    // The card goes beside the model: standard output has no beside.
    let o = fit(data.path(), Path::new("-"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--output -: the model card"), "{}", stderr(&o));
    for absurd in ["5e-324", "1e308"] {
        let o = fit(data.path(), &model, &["--sample-hz", absurd]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("--sample-hz"), "{}", stderr(&o));
    }
    // Counts that would size an allocation or a loop past any use: refused, not a crash.
    for (flag, absurd) in
        [("--sign-epochs", "18446744073709551615"), ("--sign-epochs", "100001"), ("--n-init", "1000000000")]
    {
        let o = fit(data.path(), &model, &[flag, absurd]);
        assert_eq!(o.status.code(), Some(2), "{flag} {absurd}: {}", stderr(&o));
        assert!(stderr(&o).contains("100000") || stderr(&o).contains("n_init must be 1 to 1000"), "{}", stderr(&o));
    }

    let evidence = out.path().join("evidence.json");
    std::fs::write(&evidence, "{ not json").unwrap();
    let o = fit(data.path(), &model, &["--evidence", s(&evidence)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("evidence.json") && stderr(&o).contains("line 1"), "{}", stderr(&o));

    let o = fit(data.path(), &model, &["--exclude-subject", "001", "--exclude-subject", "002"]);
    assert_eq!(o.status.code(), Some(2), "nothing left to train on");
    assert!(!model.exists(), "no output after a failure");
    let leftovers: Vec<PathBuf> = std::fs::read_dir(out.path()).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(leftovers, [evidence]);

    // A corrupt model file: check-model exits 2 and names it.
    let good = out.path().join("good.bin");
    assert!(fit(data.path(), &good, &[]).status.success());
    let mut bytes = std::fs::read(&good).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&good, &bytes).unwrap();
    let o = train_prior(&["check-model", s(&good)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("good.bin") && stderr(&o).contains("checksum"), "{}", stderr(&o));
}

mod common;

#[test]
fn fit_reads_a_zip_and_stops_on_a_bad_file_unless_skip_bad() {
    let dir = tempfile::tempdir().unwrap();
    let (one, two) = (bvh_text(240, 0.0), bvh_text(240, 2.0));
    let good: Vec<(&str, &[u8])> = vec![("001/001_01.bvh", one.as_bytes()), ("001/001_02.bvh", two.as_bytes())];
    let zip = dir.path().join("dump.zip");
    common::write_zip(&zip, &good, false);
    let model = dir.path().join("zip.bin");
    let o = fit(&zip, &model, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The digest names files relative to the zip, as it names them relative to a folder.
    let folder = dir.path().join("folder");
    for (name, bytes) in &good {
        std::fs::create_dir_all(folder.join(name).parent().unwrap()).unwrap();
        std::fs::write(folder.join(name), bytes).unwrap();
    }
    let from_folder = dir.path().join("folder.bin");
    assert!(fit(&folder, &from_folder, &[]).status.success());
    let digest = |m: &Path| pointlight_prior::Prior::load(m).unwrap().info().data.origin.digest.clone();
    assert_eq!(digest(&model), digest(&from_folder));

    let mut members = good.clone();
    members.push(("001/001_03.bvh", b"HIERARCHY\nROOT\n"));
    common::write_zip(&zip, &members, false);
    std::fs::remove_file(&model).unwrap();
    let o = fit(&zip, &model, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let why = format!("{}:001/001_03.bvh:2: ROOT without a name", zip.display());
    assert!(stderr(&o).contains(&why) && stderr(&o).contains("--skip-bad"), "{}", stderr(&o));
    assert!(!model.exists());

    let args = ["fit", s(&zip), "--output", s(&model), "--components", "3", "--coupling-components", "2", "--skip-bad"];
    let o = train_prior(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("2 sequences (1 files skipped)"), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("  skipped {why}")), "{}", stderr(&o));
    assert_eq!(digest(&model), digest(&from_folder), "the skipped file is not in the digest");
}

#[test]
fn frame_rate_rules_are_counted_and_bad_rules_name_their_line() {
    let data = mocap_dir();
    let out = tempfile::tempdir().unwrap();
    let model = out.path().join("m.bin");
    let rates = out.path().join("rates.txt");
    std::fs::write(&rates, "001/*.bvh 30\n**/*.bvh 60\n").unwrap();
    let args = ["fit", s(data.path()), "--output", s(&model), "--components", "3", "--coupling-components", "2"];
    let o = train_prior(&[&args[..], &["--frame-rates", s(&rates)]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("3 files had their frame rate overridden (by 2 --frame-rates rules)"),
        "{}",
        stderr(&o)
    );
    let o = train_prior(&args);
    assert!(!stderr(&o).contains("overridden"), "{}", stderr(&o));

    std::fs::write(&rates, "001/*.bvh 30\n\n001/*.bvh 30 fps\n").unwrap();
    let o = train_prior(&[&args[..], &["--frame-rates", s(&rates)]].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(&format!("{}:3: expected `<glob> <fps>`", rates.display())), "{}", stderr(&o));
}

#[test]
fn lengths_from_is_recorded_and_retrained_with_and_must_match_some_file() {
    let data = mocap_dir();
    let out = tempfile::tempdir().unwrap();
    let model = out.path().join("m.bin");
    let o = fit(data.path(), &model, &["--lengths-from", "001/**"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = pointlight_prior::Prior::load(&model).unwrap().info().clone();
    assert_eq!(info.data.origin.lengths_from, ["001/**"]);
    assert_eq!(info.data.origin.files, 3, "every file still trains the prior");
    let check = train_prior(&["check-model", s(&model), "--mocap", s(data.path())]);
    assert!(check.status.success(), "{}", stderr(&check));
    // No file for the lengths, or a glob that does not parse: bad input, named.
    let none = fit(data.path(), &model, &["--lengths-from", "nowhere/**"]);
    assert_eq!(none.status.code(), Some(2), "{}", stderr(&none));
    assert!(stderr(&none).contains("bone-length"), "{}", stderr(&none));
    let bad = fit(data.path(), &model, &["--lengths-from", "a/["]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    assert!(stderr(&bad).contains("--lengths-from"), "{}", stderr(&bad));
}

#[test]
fn fit_never_writes_over_its_inputs_or_one_output_over_the_other() {
    let data = mocap_dir();
    let take = data.path().join("001/001_01.bvh");
    let original = std::fs::read(&take).unwrap();
    // The model over the BVH it trains on.
    let o = fit(&take, &take, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&take).unwrap(), original);
    // The model over a take that the walk of an input folder reads.
    let o = fit(data.path(), &take, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("inside the input folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&take).unwrap(), original);
    // A model named .json, whose card would be itself.
    let out = tempfile::tempdir().unwrap();
    let json = out.path().join("fm.json");
    let o = fit(data.path(), &json, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("would be the model"), "{}", stderr(&o));
    assert!(!json.exists());
    // A device: its card would land beside it, at /dev/null.json.
    let o = fit(data.path(), Path::new("/dev/null"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a plain file"), "{}", stderr(&o));
    assert!(!Path::new("/dev/null.json").exists());
    // The card over an input: the frame-rate rules file.
    let rates = out.path().join("m.json");
    std::fs::write(&rates, "*.bvh 60\n").unwrap();
    let o = fit(data.path(), &out.path().join("m.bin"), &["--frame-rates", s(&rates)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&rates).unwrap(), "*.bvh 60\n");
}

#[test]
fn extract_names_outputs_apart_and_refuses_writing_over_its_joint_map() {
    let data = mocap_dir();
    let take = data.path().join("001/001_01.bvh");
    let map = data.path().join("jm.json");
    let names = [
        ("left_shoulder", "CC_Base_L_Upperarm"),
        ("right_shoulder", "CC_Base_R_Upperarm"),
        ("left_elbow", "CC_Base_L_Forearm"),
        ("right_elbow", "CC_Base_R_Forearm"),
        ("left_wrist", "CC_Base_L_Hand"),
        ("right_wrist", "CC_Base_R_Hand"),
        ("left_hip", "CC_Base_L_Thigh"),
        ("right_hip", "CC_Base_R_Thigh"),
        ("left_knee", "CC_Base_L_Calf"),
        ("right_knee", "CC_Base_R_Calf"),
        ("left_ankle", "CC_Base_L_Foot"),
        ("right_ankle", "CC_Base_R_Foot"),
    ];
    let text = serde_json::to_string(&names.iter().copied().collect::<std::collections::BTreeMap<_, _>>()).unwrap();
    std::fs::write(&map, &text).unwrap();
    let o = train_prior(&["extract", s(&take), "--joint-map", s(&map), "-o", s(&map), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&map).unwrap(), text, "the joint map is kept");
    // A map naming an End Site the rig lacks, or one joint twice: exit 2, naming the file and the joint.
    let bad = text.replace("CC_Base_R_Hand", "CC_Base_R_Forearm/End Site");
    std::fs::write(&map, &bad).unwrap();
    let o = train_prior(&["extract", s(&take), "--joint-map", s(&map), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("right_wrist (CC_Base_R_Forearm/End Site)"), "{}", stderr(&o));
    std::fs::write(&map, text.replace("CC_Base_R_Hand", "CC_Base_L_Hand")).unwrap();
    let o = train_prior(&["extract", s(&take), "--joint-map", s(&map), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("jm.json") && stderr(&o).contains("both name \"CC_Base_L_Hand\""), "{}", stderr(&o));
    std::fs::remove_file(&map).unwrap();
    // walk_01.bvh beside walk_01.amc: two outputs, not one over the other.
    let folder = tempfile::tempdir().unwrap();
    std::fs::copy(&take, folder.path().join("walk_01.bvh")).unwrap();
    std::fs::copy(&take, folder.path().join("run.bvh")).unwrap();
    let fixtures = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/asf-amc"));
    std::fs::copy(fixtures.join("cmu-walk_01.amc"), folder.path().join("walk_01.amc")).unwrap();
    std::fs::copy(fixtures.join("cmu-walk.asf"), folder.path().join("walk.asf")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let o = train_prior(&["extract", s(folder.path()), "-o", s(out.path()), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut written: Vec<String> =
        std::fs::read_dir(out.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    written.sort();
    assert_eq!(written, ["run.pose3d.json", "walk_01.amc.pose3d.json", "walk_01.bvh.pose3d.json"]);
}

#[cfg(unix)]
#[test]
fn links_to_folders_already_walked_are_not_walked_again() {
    let data = mocap_dir();
    // Two links to the folder itself made the walk exponential; one made each take read 41 times.
    std::os::unix::fs::symlink(".", data.path().join("a")).unwrap();
    std::os::unix::fs::symlink(".", data.path().join("b")).unwrap();
    std::os::unix::fs::symlink("001", data.path().join("001-again")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let model = out.path().join("m.bin");
    let start = std::time::Instant::now();
    let o =
        train_prior(&["fit", s(data.path()), "--output", s(&model), "--components", "3", "--coupling-components", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(start.elapsed().as_secs() < 60);
    assert!(stderr(&o).starts_with("3 sequences"), "each take once: {}", stderr(&o));
    assert!(stderr(&o).contains("3 folder(s) reached again through a link"), "{}", stderr(&o));
    let o = train_prior(&["extract", s(data.path()), "-o", s(&out.path().join("poses"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("extracted 3 files"), "{}", stderr(&o));
}
