//! Folder walks: which files are read, how AMC files find their ASF, and a deterministic report.

use pointlight_mocap::{extract_tree, find_asf, read_motion_file, ExtractOptions, FrameRates};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/bvh");

fn touch(path: &Path) -> PathBuf {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, "").unwrap();
    path.to_path_buf()
}

#[test]
fn amc_files_pair_with_the_asf_of_their_subject_prefix_or_the_only_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    touch(&d.join("cmu/walk.asf"));
    touch(&d.join("cmu/01.asf"));
    assert_eq!(find_asf(&d.join("cmu/walk_01.amc")).unwrap(), d.join("cmu/walk.asf"));
    assert_eq!(find_asf(&d.join("cmu/01_02.amc")).unwrap(), d.join("cmu/01.asf"));
    let e = find_asf(&d.join("cmu/run_03.amc")).unwrap_err();
    assert!(e.contains("2 ASF skeletons") && e.contains("run.asf"), "{e}");

    touch(&d.join("endorphin/skeleton.ASF"));
    assert_eq!(find_asf(&d.join("endorphin/walking.amc")).unwrap(), d.join("endorphin/skeleton.ASF"));
    std::fs::create_dir(d.join("lonely")).unwrap();
    assert!(find_asf(&d.join("lonely/x.amc")).unwrap_err().contains("no ASF skeleton"));
}

#[test]
fn a_tree_walk_reads_every_motion_file_sorted_and_explains_skips() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("b/c")).unwrap();
    std::fs::copy(Path::new(FIXTURES).join("mb_cm_yup.bvh"), d.join("b/c/z.bvh")).unwrap();
    std::fs::copy(Path::new(FIXTURES).join("max_in_zup.bvh"), d.join("a.bvh")).unwrap();
    std::fs::copy(Path::new(FIXTURES).join("mb_cm_yup.bvh"), d.join("b/m.Bvh")).unwrap();
    std::fs::write(d.join("b/broken.bvh"), "HIERARCHY\nROOT\n").unwrap();
    touch(&d.join("b/orphan.amc"));
    touch(&d.join("readme.txt"));

    let seen = Mutex::new(Vec::new());
    let report = extract_tree(d, &ExtractOptions::default(), &FrameRates::default(), &|p| {
        seen.lock().unwrap().push(p.to_string())
    });
    let extracted: Vec<&Path> = report.extracted.iter().map(|f| f.path.as_path()).collect();
    assert_eq!(extracted, [d.join("a.bvh"), d.join("b/c/z.bvh"), d.join("b/m.Bvh")]);
    let relative: Vec<&str> = report.extracted.iter().map(|f| f.relative.as_str()).collect();
    assert_eq!(relative, ["a.bvh", "b/c/z.bvh", "b/m.Bvh"]);
    let skipped: Vec<&Path> = report.skipped.iter().map(|e| e.path.as_deref().unwrap()).collect();
    assert_eq!(skipped, [d.join("b/broken.bvh"), d.join("b/orphan.amc")]);
    assert!(
        report.skipped[0]
            .to_string()
            .starts_with(&format!("{}:2: ROOT without a name", d.join("b/broken.bvh").display())),
        "{:?}",
        report.skipped
    );
    assert!(report.skipped[1].message.contains("no ASF skeleton"), "{:?}", report.skipped);
    assert_eq!(seen.lock().unwrap().len(), 5, "on_file is called once per motion file");

    // The same sequences as reading each file alone.
    for file in &report.extracted {
        assert_eq!(read_motion_file(&file.path, None, &ExtractOptions::default()).unwrap(), file.sequence);
        assert!(!file.fps_overridden && file.member.is_none());
    }
    let missing = extract_tree(&d.join("nowhere"), &ExtractOptions::default(), &FrameRates::default(), &|_| {});
    assert!(missing.extracted.is_empty() && missing.skipped[0].message.contains("cannot list folder"));
}
