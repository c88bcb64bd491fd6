//! Depth signs fixed in the annotations (pose2d's `depth_signs`): every search keeps them, and
//! one fix carries to the frames around it, on a real clip whose right thigh the defaults point
//! the wrong way for seven frames (tests/fixtures/pose2d/README.md).

use pointlight_lift::{Lengths, Options, Request, Search};
use pointlight_prior::Prior;
use pointlight_skeleton::pose2d::{self, DepthSign};
use pointlight_skeleton::{pose3d, Pose, Segment};
use std::path::Path;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures");

fn clip() -> (pose2d::Document, Vec<Pose>) {
    let clicks = pose2d::Document::read(&Path::new(FIXTURES).join("pose2d/walk-wrong-thigh.pose2d.json")).unwrap();
    let truth = pose3d::Document::read(&Path::new(FIXTURES).join("pose3d/walk-wrong-thigh.truth.pose3d.json")).unwrap();
    (clicks, truth.frames.iter().map(|f| f.pose).collect())
}

fn solve(clicks: &pose2d::Document, options: Options) -> Vec<Pose> {
    let request = Request { annotations: clicks, lengths: Lengths::Estimated { height: None }, options };
    request.run(&Prior::released()).unwrap().reconstruction.frames.iter().map(|f| f.chosen.pose).collect()
}

/// The frames where `segment` points the other way along the camera's axis than in the truth,
/// by more than 5 cm.
fn wrong(poses: &[Pose], truth: &[Pose], segment: Segment) -> Vec<usize> {
    let dz = |p: &Pose| p.segment_vector(segment)[2];
    (0..truth.len()).filter(|&n| dz(&truth[n]).abs() > 0.05 && dz(&poses[n]) * dz(&truth[n]) < 0.0).collect()
}

#[test]
fn one_fixed_sign_puts_a_wrong_stretch_right() {
    let (mut clicks, truth) = clip();
    let thigh = Segment::RightThigh;
    assert_eq!(wrong(&solve(&clicks, Options::default()), &truth, thigh), [2, 3, 4, 5, 6, 7, 8]);
    clicks.frames[3].depth_signs[thigh.index()] = Some(DepthSign::Towards);
    let fixed = solve(&clicks, Options::default());
    assert_eq!(wrong(&fixed, &truth, thigh), [] as [usize; 0]);
    assert!(fixed[3].segment_vector(thigh)[2] > 0.0);
}

#[test]
fn a_fixed_sign_is_kept_by_every_search_whatever_the_prior_and_travel_say() {
    let (mut clicks, _) = clip();
    let thigh = Segment::RightThigh;
    // The truth's sign, against the prior's choice: frames 5 and 6 fixed the wrong way.
    for n in [5, 6] {
        clicks.frames[n].depth_signs[thigh.index()] = Some(DepthSign::Away);
    }
    let searches = [
        Options::default(),
        Options { alpha: 0.0, ..Options::default() },
        Options { sign_weight: 0.0, steadiness: 0.0, ..Options::default() },
        Options { search: Search::Single, ..Options::default() },
    ];
    for options in searches {
        let request = Request { annotations: &clicks, lengths: Lengths::Estimated { height: None }, options };
        let frames = request.run(&Prior::released()).unwrap().reconstruction.frames;
        for n in [5, 6] {
            let chosen = &frames[n].chosen;
            // At the mean body's lengths (the single-frame search) the thigh may lie in the image plane.
            assert_eq!(chosen.config.signs()[thigh.index()], -1, "{:?}: frame {n}", request.options);
            assert!(chosen.pose.segment_vector(thigh)[2] <= 0.0, "{:?}: frame {n}", request.options);
        }
    }
    let outcome = Request {
        annotations: &clicks,
        lengths: Lengths::Estimated { height: None },
        options: Options { top_k: 5, ..Options::default() },
    }
    .run(&Prior::released())
    .unwrap();
    let frame = &outcome.reconstruction.frames[5];
    assert!(frame.fixed[thigh.index()] && frame.fixed.iter().filter(|f| **f).count() == 1);
    // The alternatives keep the fixed sign, each pose once.
    assert_eq!(frame.candidates.len(), 5);
    for (i, c) in frame.candidates.iter().enumerate() {
        assert_eq!(c.config.signs()[thigh.index()], -1);
        assert!(frame.candidates[..i].iter().all(|d| d.config != c.config));
    }
    assert_eq!(frame.candidates[0].config, frame.chosen.config);
    let doc = outcome.to_pose3d();
    assert_eq!(doc.frames[5].extra["depth_signs_fixed"], serde_json::json!(["right_thigh"]));
    assert!(!doc.frames[4].extra.contains_key("depth_signs_fixed"));
}
