//! Checks on the shared mocap (skipped, with a message, where `../shared/data` is absent; under
//! POINTLIGHT_REQUIRE_DATA=1, as in CI, they fail instead).

use pointlight_eval::data::{clips, Subjects, CLIP_FRAMES};
use pointlight_eval::example::make_example;
use pointlight_eval::protocol::{DEFAULT_SEED, VALIDATION_SUBJECTS};
use pointlight_eval::unlike::UNLIKE_SUBJECTS;
use pointlight_mocap::FrameRates;
use std::path::Path;

const FRAME_RATES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/frame-rates.txt");
const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");

fn subjects() -> Option<Subjects> {
    let mocap = pointlight_testkit::shared_data()?;
    let rates = FrameRates::read(Path::new(FRAME_RATES)).unwrap();
    Some(Subjects::load(&mocap, &rates, &mut |p, r| panic!("{} skipped: {r}", p.display())).unwrap())
}

#[test]
fn split_by_subject_and_committed_example_is_reproducible() {
    let Some(subjects) = subjects() else { return };
    // Every subject of the shared folder, CMU numbers from the file names, others from their folders.
    let names: Vec<&str> = subjects.trials.keys().map(String::as_str).collect();
    let people: Vec<String> =
        [0, 1, 2, 3, 4, 7, 8, 9, 10, 11, 12, 13, 14, 15].map(|n| format!("reactidle-{n:03}")).into();
    let mut expected = vec![
        "001",
        "002",
        "003",
        "005",
        "006",
        "008",
        "009",
        "010",
        "012",
        "014",
        "016",
        "135",
        "Female1",
        "Male2",
        "backflip",
        "charleston",
        "cmu-vicon-walk",
        "endorphin-walk",
        "indian-dance",
        "lambada",
        "martial-arts",
    ];
    expected.extend(people.iter().map(String::as_str));
    expected.extend(["salsa", "zombie"]);
    assert_eq!(names, expected);
    assert!(VALIDATION_SUBJECTS.iter().chain(&UNLIKE_SUBJECTS).all(|v| names.contains(v)));
    for s in names {
        let trials = subjects.trials_of(s).unwrap();
        // ReActIdle's person NNN is `reactidle-NNN`, their takes `NNN_acted` and `NNN_genuine`.
        let person = s.strip_prefix("reactidle-").unwrap_or(s);
        let own = |t: &pointlight_eval::data::Trial| {
            let name = t.path.file_name().unwrap().to_string_lossy().into_owned();
            name.starts_with(&format!("{person}_")) || t.path.parent().unwrap().ends_with(s)
        };
        assert!(trials.iter().all(own), "{s}");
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
