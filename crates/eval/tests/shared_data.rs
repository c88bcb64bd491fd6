//! Checks on the shared mocap (skipped, with a message, where `../shared/data` is absent).

use pointlight_eval::data::{clips, Subjects, CLIP_FRAMES};
use pointlight_eval::protocol::{make_example, DEFAULT_SEED, TEST_SUBJECT, TRAIN_SUBJECTS};
use std::path::Path;

const MOCAP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");
const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");

fn subjects() -> Option<Subjects> {
    if !Path::new(MOCAP).is_dir() {
        eprintln!("skipped: no shared mocap at {MOCAP}");
        return None;
    }
    Some(Subjects::load(Path::new(MOCAP), &mut |p, r| panic!("{} skipped: {r}", p.display())).unwrap())
}

#[test]
fn split_by_subject_and_committed_example_is_reproducible() {
    let Some(subjects) = subjects() else { return };
    // Every subject of the protocol is present, in files of its own.
    for s in TRAIN_SUBJECTS.iter().chain([&TEST_SUBJECT]) {
        let trials = subjects.trials_of(s).unwrap();
        assert!(trials.iter().all(|t| t.path.file_name().unwrap().to_string_lossy().starts_with(&format!("{s}_"))));
        let all = clips(trials, 1);
        assert!(!all.is_empty(), "subject {s} has no frame");
        assert!(clips(trials, CLIP_FRAMES).iter().all(|c| c.frames.len() == CLIP_FRAMES));
    }
    // `make example` regenerates exactly the committed files.
    let dir = tempfile::tempdir().unwrap();
    for path in make_example(&subjects, DEFAULT_SEED, dir.path()).unwrap() {
        let name = path.file_name().unwrap();
        let committed = std::fs::read(Path::new(EXAMPLES).join(name)).unwrap();
        assert!(
            std::fs::read(&path).unwrap() == committed,
            "examples/{} differs from `make example`",
            name.to_string_lossy()
        );
    }
}
