mod common;

use common::*;
use pointlight_lift::{
    estimate_scales, smooth_robust, Camera, FrameCandidates, FrameScores, Options, Projection, Robustness, ScaleMode,
    ScaleSegments, Search,
};
use pointlight_skeleton::pose2d;

fn document(frames: usize) -> pose2d::Document {
    let clicks = random_sequence(&mut rng(21), &lengths(), frames);
    pose2d::Document {
        image_size: Some([640.0, 480.0]),
        fps: None,
        frames: clicks.iter().enumerate().map(|(i, p)| pose2d::Frame::clicked(10 + 3 * i as u64, p)).collect(),
    }
}

/// The pipeline must be exactly its building blocks glued together.
#[test]
fn pipeline_matches_its_building_blocks() {
    let prior = QuadraticPrior::random(4);
    let lengths = lengths();
    let doc = document(12);
    let cases = [
        (Search::Sequence, ScaleMode::Sequence, ScaleSegments::All, 0.0),
        (Search::Single, ScaleMode::Smooth, ScaleSegments::Limbs, 2.0),
        (Search::Sequence, ScaleMode::Frame, ScaleSegments::Rigid, 2.0),
    ];
    for (search, mode, segments, smoothing) in cases {
        let scale = pointlight_lift::ScaleOptions { mode, segments, ..Default::default() };
        let options = Options { search, scale, smoothing, top_k: 2, ..Default::default() };
        let got = reconstruct(&doc, &prior, &lengths, &options).unwrap();
        let raw: Vec<_> = doc.frames.iter().map(|f| f.complete().unwrap()).collect();
        let numbers: Vec<u64> = doc.frames.iter().map(|f| f.frame).collect();
        // Single-frame search lifts the clicks as given; sequence search their tracks smoothed
        // robustly (the clicks hold no label swaps).
        let points = match search {
            Search::Sequence => {
                smooth_robust(&raw, &vec![[1.0; 12]; raw.len()], &numbers, smoothing, Robustness::SMOOTHING)
                    .unwrap()
                    .points
            }
            Search::Single => raw.clone(),
        };
        assert_eq!(smoothing == 0.0 || search == Search::Single, points == raw);
        let scales = estimate_scales(&points, None, &numbers, &lengths, &options.scale).unwrap();
        let projection = Projection { camera: Camera::Orthographic, principal: [320.0, 240.0] };
        let frames: Vec<_> =
            points.iter().zip(&scales).map(|(p, s)| FrameCandidates::new(p, &projection, *s, &lengths)).collect();
        let scores: Vec<_> = frames.iter().map(|f| FrameScores::new(&prior, f)).collect();
        let path = match search {
            Search::Sequence => pointlight_lift::steady::sequence_path(&frames, &scores, &options),
            Search::Single => scores.iter().map(|s| s.best().0).collect(),
        };
        assert_eq!(got.fps, pointlight_lift::DEFAULT_FPS);
        for (n, f) in got.frames.iter().enumerate() {
            assert_eq!(f.frame, numbers[n]);
            assert_eq!(f.relabelled, [false; 12]);
            assert_eq!(f.chosen.config, path[n]);
            assert_eq!(f.chosen.pose, frames[n].camera_pose(path[n]));
            assert_eq!(f.chosen.log_prior, scores[n].log_prior(path[n]));
            assert_eq!(f.scale, scales[n]);
            assert_eq!(
                f.candidates.iter().map(|c| c.config).collect::<Vec<_>>(),
                scores[n].top_k(2).iter().map(|c| c.0).collect::<Vec<_>>()
            );
        }
        let pose3d = got.to_pose3d();
        assert_eq!(pose3d.frames[3].extra["signs"], serde_json::json!(path[3].signs()));
        assert_eq!(pose3d.frames[3].extra["candidates"].as_array().unwrap().len(), 2);
        let mut csv = Vec::new();
        got.write_csv(&mut csv).unwrap();
        assert_eq!(String::from_utf8(csv).unwrap().lines().count(), 1 + 12 * 12);
    }
}

#[test]
fn a_lone_frame_in_sequence_mode_is_the_single_frame_answer() {
    let prior = QuadraticPrior::random(8);
    let doc = document(1);
    let seq = reconstruct(&doc, &prior, &lengths(), &Options::default()).unwrap();
    let single =
        reconstruct(&doc, &prior, &lengths(), &Options { search: Search::Single, ..Default::default() }).unwrap();
    assert_eq!(seq, single);
}

#[test]
fn bad_options_are_reported() {
    let prior = QuadraticPrior::random(8);
    let doc = document(2);
    let bad = |options: Options| reconstruct(&doc, &prior, &lengths(), &options).unwrap_err().to_string();
    assert!(bad(Options { alpha: f64::NAN, ..Default::default() }).contains("alpha"));
    assert!(bad(Options { camera: Camera::Pinhole { focal: -3.0 }, ..Default::default() }).contains("focal"));
    assert!(bad(Options { smoothing: -1.0, ..Default::default() }).contains("smoothing"));
}

/// Points below the minimum confidence count as unseen (and are flagged as inferred), in both
/// searches; a frame of which every point is below it is kept and inferred, not dropped.
#[test]
fn points_below_the_minimum_confidence_are_unseen() {
    let prior = QuadraticPrior::random(4);
    let mut doc = document(12);
    for (n, frame) in doc.frames.iter_mut().enumerate() {
        for (j, p) in frame.points.iter_mut().enumerate() {
            let p = p.as_mut().unwrap();
            p.confidence = Some(if n == 5 || (n == 3 && j == 4) { 0.1 } else { 0.9 });
        }
    }
    let tracks = |min_confidence: f64, search: Search| {
        let tracks = pointlight_lift::TrackOptions { min_confidence, ..Default::default() };
        pointlight_lift::input_tracks(&doc, &Options { search, tracks, ..Default::default() }, 25).unwrap()
    };
    assert!(tracks(0.0, Search::Sequence).seen.iter().flatten().all(|s| *s));
    for search in [Search::Sequence, Search::Single] {
        let seen = tracks(0.2, search).seen;
        for (n, seen) in seen.iter().enumerate() {
            for (j, s) in seen.iter().enumerate() {
                assert_eq!(*s, !(n == 5 || (n == 3 && j == 4)), "{search:?} frame {n} joint {j}");
            }
        }
    }
    let options = Options {
        tracks: pointlight_lift::TrackOptions { min_confidence: 0.2, ..Default::default() },
        ..Default::default()
    };
    let result = reconstruct(&doc, &prior, &lengths(), &options).unwrap();
    assert_eq!(result.frames.len(), 12, "the frame below the threshold is kept");
    assert!(result.frames[5].inferred.iter().all(|i| *i));
    assert!(result.frames[3].inferred[4] && result.frames[3].inferred.iter().filter(|i| **i).count() == 1);
    let bad = Options {
        tracks: pointlight_lift::TrackOptions { min_confidence: 1.5, ..Default::default() },
        ..Default::default()
    };
    assert!(reconstruct(&doc, &prior, &lengths(), &bad).unwrap_err().message.contains("minimum confidence"));
}

#[test]
fn a_pose_beyond_the_metres_range_is_refused_naming_the_frame() {
    // A figure a few pixels tall a million pixels from the image centre: a few hundred pixels
    // per metre at most, so metres from the axis by the hundred thousand.
    let prior = QuadraticPrior::random(8);
    let mut doc = document(2);
    for frame in &mut doc.frames {
        for p in frame.points.iter_mut().flatten() {
            p.uv = [1e6 - p.uv[0] * 1e-2, 1e6 - p.uv[1] * 1e-2];
        }
    }
    let e = reconstruct(&doc, &prior, &lengths(), &Options::default()).unwrap_err();
    assert_eq!(e.frame, Some(10));
    assert!(e.message.contains("outside ±10000 m"), "{e}");
}

/// Each option at the edge of its range is taken, and just past it refused as a parameter fault.
#[test]
fn every_option_is_taken_at_its_bound_and_refused_past_it() {
    type Edit = fn(&mut Options, f64);
    let up = f64::next_up;
    let down = f64::next_down;
    let top_k = |o: &mut Options, k: f64| o.top_k = k as usize;
    let count = pointlight_lift::SIGN_PATTERNS as f64;
    let cases: [(&str, Edit, f64, f64); 17] = [
        ("alpha", |o, v| o.alpha = v, 0.0, down(0.0)),
        ("alpha", |o, v| o.alpha = v, 1e3, up(1e3)),
        ("steadiness", |o, v| o.steadiness = v, 0.0, down(0.0)),
        ("steadiness", |o, v| o.steadiness = v, 1e3, up(1e3)),
        ("focal length", |o, v| o.camera = Camera::Pinhole { focal: v }, 1.0, down(1.0)),
        ("focal length", |o, v| o.camera = Camera::Pinhole { focal: v }, 1e6, up(1e6)),
        ("minimum confidence", |o, v| o.tracks.min_confidence = v, 0.0, down(0.0)),
        ("minimum confidence", |o, v| o.tracks.min_confidence = v, 1.0, up(1.0)),
        ("confidence power", |o, v| o.tracks.confidence_power = v, 0.0, down(0.0)),
        ("confidence power", |o, v| o.tracks.confidence_power = v, f64::MAX, f64::INFINITY),
        ("track smoothing", |o, v| o.smoothing = v, 0.0, down(0.0)),
        ("track smoothing", |o, v| o.smoothing = v, 100.0, up(100.0)),
        ("scale quantile", |o, v| o.scale.quantile = v, 0.0, down(0.0)),
        ("scale quantile", |o, v| o.scale.quantile = v, 1.0, up(1.0)),
        ("scale window", |o, v| o.scale.window = v as usize, 1.0, 0.0),
        ("top_k", top_k, count, count + 1.0),
        ("alpha", |o, v| o.alpha = v, 0.5, f64::NAN),
    ];
    for (field, edit, edge, past) in cases {
        let mut options = Options::default();
        edit(&mut options, edge);
        assert_eq!(options.validate(), Ok(()), "{field} = {edge:?}");
        edit(&mut options, past);
        let e = options.validate().unwrap_err();
        assert_eq!(e.kind(), pointlight_skeleton::InputErrorKind::Parameter, "{e}");
        assert!(e.message.contains(field) && e.frame.is_none(), "{field} = {past:?}: {e}");
    }
    assert_eq!(Options::default().validate(), Ok(()));
}

/// An option's fault is found before any frame is looked at: with a frame that fails on its own
/// (no shoulder and no hip seen, single-frame search), the entry points report the option.
#[test]
fn an_invalid_option_is_refused_before_any_frame() {
    use pointlight_skeleton::{InputErrorKind, Joint};
    let prior = QuadraticPrior::random(4);
    let mut doc = document(6);
    for joint in [Joint::LeftShoulder, Joint::RightShoulder, Joint::LeftHip, Joint::RightHip] {
        doc.frames[2].points[joint.index()] = None;
    }
    let lifts = |options: &Options| {
        let measuring = reconstruct_measuring_lengths(&doc, &prior, &lengths(), options, (1.7, 1));
        [reconstruct(&doc, &prior, &lengths(), options).map(|_| ()), measuring.map(|_| ())]
    };
    let single = Options { search: Search::Single, ..Default::default() };
    for e in lifts(&single) {
        let e = e.unwrap_err();
        assert_eq!((e.kind(), e.frame), (InputErrorKind::Value, Some(16)), "{e}");
        assert!(e.message.contains("no shoulder or no hip"), "{e}");
    }
    let mut bad = single;
    bad.scale.quantile = 1.5;
    let others = [
        pointlight_lift::PreparedClip::new(&doc, &bad).map(|_| ()),
        pointlight_lift::input_tracks(&doc, &bad, 25).map(|_| ()),
    ];
    for e in lifts(&bad).into_iter().chain(others) {
        let e = e.unwrap_err();
        assert_eq!((e.kind(), e.frame), (InputErrorKind::Parameter, None), "{e}");
        assert!(e.message.contains("scale quantile"), "{e}");
    }
}
