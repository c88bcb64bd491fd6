//! The one entry point of a reconstruction: a typed [`Request`] in, a typed [`Outcome`] out, from
//! which the pose3d is written. The command line, annotate's "reconstruct now" and the evaluation
//! call it, so that they run one policy (where the lengths come from, what a single frame gets).

use crate::{
    BoneLengths, Camera, FactoredPrior, LiftError, Options, PreparedClip, Reconstruction, Scene, Search,
    LENGTH_REFINE_ROUNDS,
};
use pointlight_skeleton::{pose2d, pose3d, Segment, SEGMENT_COUNT};
use std::borrow::Cow;

/// Where the bone lengths come from.
#[derive(Clone, Debug, PartialEq)]
pub enum Lengths {
    /// The person's own (a bone-lengths file).
    Given(BoneLengths),
    /// The model's mean body, scaled to `height` metres when given.
    Mean {
        /// Standing height, metres.
        height: Option<f64>,
    },
    /// Measured on the clip and refined with its depth signs, at `height` metres (else the mean
    /// body's). A single frame, or the single-frame search, cannot show every segment side-on:
    /// it takes the model's mean body instead, as [`Lengths::Mean`].
    Estimated {
        /// Standing height, metres.
        height: Option<f64>,
    },
    /// Measured on the clip as [`Lengths::Estimated`], however few its frames.
    Measured {
        /// Standing height, metres.
        height: Option<f64>,
    },
}

/// A reconstruction to run: the clicks, where the lengths come from, and the options.
#[derive(Clone, Debug)]
pub struct Request<'a> {
    /// The 2D joints.
    pub annotations: &'a pose2d::Document,
    /// Where the bone lengths come from.
    pub lengths: Lengths,
    /// Camera, search and its weights.
    pub options: Options,
}

/// Where the lengths used came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LengthsUsed {
    /// Given by the caller.
    Given,
    /// The model's mean body (`scaled`: to a given height).
    Mean {
        /// Scaled to a given height.
        scaled: bool,
    },
    /// Measured on the clip (`scaled`: to a given height).
    Estimated {
        /// Scaled to a given height.
        scaled: bool,
    },
}

impl LengthsUsed {
    /// As pose3d's `bone_lengths_source` and the summary line say it.
    pub fn describe(self) -> String {
        let sized = |scaled: bool| if scaled { ", size from --height" } else { "" };
        match self {
            LengthsUsed::Given => "given".into(),
            LengthsUsed::Mean { scaled } => format!("the model's mean{}", sized(scaled)),
            LengthsUsed::Estimated { scaled } => format!("estimated{}", sized(scaled)),
        }
    }
}

/// What a reconstruction gives: the motion, the lengths it used and how they were found.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The poses.
    pub reconstruction: Reconstruction,
    /// The bone lengths used.
    pub lengths: BoneLengths,
    /// Where they came from.
    pub lengths_used: LengthsUsed,
    /// Segments the clip never showed whole, whose lengths are the model's: its proportion
    /// prior's given the measured segments (`unmeasured_from_prior`), else the mean body's share.
    pub from_model: [bool; SEGMENT_COUNT],
    /// Segments never seen facing the camera, raised to [`crate::WIDTH_FLOOR`] of the model's proportion.
    pub raised: [bool; SEGMENT_COUNT],
    /// Whether the `from_model` segments take the proportion prior's lengths given the measured
    /// ones (else the mean body's share).
    pub unmeasured_from_prior: bool,
    /// Whether the annotations gave their frame rate (else [`crate::DEFAULT_FPS`] was assumed).
    pub fps_given: bool,
    /// Why the clip was not placed in the scene when [`Outcome::place`] was asked to.
    pub not_placed: Option<String>,
    /// Frames at the clip's start or end with no joint at all (a detector that found nobody),
    /// left out of the reconstruction: the runs of their numbers, first and last of each.
    pub left_out: Vec<[u64; 2]>,
}

impl Request<'_> {
    /// Runs the request with `prior`. Errors of a frame name it; the caller adds the file.
    pub fn run(&self, prior: &(impl FactoredPrior + Sync)) -> Result<Outcome, LiftError> {
        self.run_reporting(prior, &mut |_| {})
    }

    /// [`Request::run`], naming each step to `stage` before it starts, for a progress display.
    pub fn run_reporting(
        &self,
        prior: &(impl FactoredPrior + Sync),
        stage: &mut dyn FnMut(&str),
    ) -> Result<Outcome, LiftError> {
        let request = self;
        let Request { options, .. } = request;
        let (annotations, left_out) = &without_empty_ends(request.annotations)?;
        let mean = || {
            let mean = prior
                .mean_lengths()
                .ok_or_else(|| LiftError::parameter("the prior knows no mean body: give the bone lengths"))?;
            BoneLengths::new(mean)
                .map_err(|e| LiftError::new(e.kind(), format!("the model's mean lengths: {}", e.message)))
        };
        if let Lengths::Mean { height: Some(h) }
        | Lengths::Estimated { height: Some(h) }
        | Lengths::Measured { height: Some(h) } = &request.lengths
        {
            crate::HEIGHT.check(*h).map_err(|m| LiftError::parameter(format!("the standing height {m}")))?;
        }
        stage("cleaning the tracks");
        let clip = PreparedClip::new(annotations, options)?;
        let single = options.search == Search::Single || annotations.frames.len() < 2;
        let unmeasured = [false; SEGMENT_COUNT];
        let frames = annotations.frames.len();
        let mut at_lengths = |lengths: &BoneLengths| {
            stage(&format!("scoring {frames} frames' candidates and choosing the path"));
            clip.result(&clip.solve(prior, lengths, 0.0, options)?, options)
        };
        let mut with_mean = |height: Option<f64>| -> Result<_, LiftError> {
            let lengths = height.map_or_else(mean, |h| mean()?.scaled_to_height(h))?;
            let used = LengthsUsed::Mean { scaled: height.is_some() };
            Ok((at_lengths(&lengths)?, lengths, used, unmeasured, unmeasured, false))
        };
        let (reconstruction, lengths, lengths_used, from_model, raised, unmeasured_from_prior) = match &request.lengths
        {
            Lengths::Given(lengths) => {
                (at_lengths(lengths)?, *lengths, LengthsUsed::Given, unmeasured, unmeasured, false)
            }
            Lengths::Mean { height } => with_mean(*height)?,
            Lengths::Estimated { height } if single => with_mean(*height)?,
            Lengths::Estimated { height } | Lengths::Measured { height } => {
                let start = mean()?;
                let at = height.unwrap_or_else(|| start.implied_height());
                let (solved, measured) =
                    clip.solve_measuring_lengths(prior, &start, options, (at, LENGTH_REFINE_ROUNDS), stage)?;
                let used = LengthsUsed::Estimated { scaled: height.is_some() };
                let from_model = measured.measured.map(|m| !m);
                (
                    clip.result(&solved, options)?,
                    measured.lengths,
                    used,
                    from_model,
                    measured.raised,
                    measured.unmeasured_from_prior,
                )
            }
        };
        Ok(Outcome {
            reconstruction,
            lengths,
            lengths_used,
            from_model,
            raised,
            unmeasured_from_prior,
            fps_given: annotations.fps.is_some(),
            not_placed: None,
            left_out: left_out.clone(),
        })
    }
}

/// `annotations` without the frames at its start and end that hold no joint, and those frames'
/// numbers; a clip with no joint in any frame is refused.
fn without_empty_ends(annotations: &pose2d::Document) -> Result<(Cow<'_, pose2d::Document>, Vec<[u64; 2]>), LiftError> {
    let holds = |f: &pose2d::Frame| f.points.iter().any(Option::is_some);
    let frames = &annotations.frames;
    if frames.is_empty() {
        return Ok((Cow::Borrowed(annotations), Vec::new()));
    }
    let Some(first) = frames.iter().position(holds) else {
        return Err(LiftError::value(format!("none of the {} frames holds a joint", frames.len())));
    };
    let last = frames.iter().rposition(holds).expect("a frame holds a joint");
    if first == 0 && last == frames.len() - 1 {
        return Ok((Cow::Borrowed(annotations), Vec::new()));
    }
    let run = |run: &[pose2d::Frame]| Some([run.first()?.frame, run.last()?.frame]);
    let left_out = [run(&frames[..first]), run(&frames[last + 1..])].into_iter().flatten().collect();
    let kept = pose2d::Document { frames: frames[first..=last].to_vec(), ..*annotations };
    Ok((Cow::Owned(kept), left_out))
}

/// The names of the segments flagged in `flags`.
pub fn segment_names(flags: [bool; SEGMENT_COUNT]) -> Vec<&'static str> {
    Segment::ALL.iter().filter(|s| flags[s.index()]).map(|s| s.name()).collect()
}

impl Outcome {
    /// Places the clip in the scene seen by `camera` ([`pointlight_motion::place`]): each frame's
    /// pose gets the root's path along the camera's axis and its planted feet held (with
    /// `lock_feet`), and the reconstruction its [`Scene`]. A clip that cannot be placed (too short,
    /// no foot ever on the ground, a camera looking down the body) is kept as it is, with the
    /// reason in [`Outcome::not_placed`].
    pub fn place(&mut self, camera: Camera, lock_feet: bool) {
        let reconstruction = &mut self.reconstruction;
        let poses: Vec<pointlight_skeleton::Pose> = reconstruction.frames.iter().map(|f| f.chosen.pose).collect();
        let depths = reconstruction.root_depths(camera);
        let clip = pointlight_motion::Clip { poses: &poses, fps: reconstruction.fps, root_depth: depths.as_deref() };
        let options = pointlight_motion::Options { lock_feet, ..pointlight_motion::Options::default() };
        match pointlight_motion::place(&clip, &options) {
            Ok(placed) => {
                for (frame, pose) in reconstruction.frames.iter_mut().zip(&placed.poses) {
                    frame.chosen.pose = *pose;
                }
                let camera_pitch_roll = placed.camera_pitch_roll_degrees();
                reconstruction.scene = Some(Scene {
                    floor: placed.floor,
                    path: placed.path,
                    contacts: placed.contacts,
                    camera_pitch_roll,
                });
                self.not_placed = None;
            }
            Err(e) => self.not_placed = Some(e.to_string()),
        }
    }

    /// The pose3d document: [`Reconstruction::to_pose3d`] with the lengths used
    /// (`bone_lengths`, `bone_lengths_source`, and `bone_lengths_from_model` and
    /// `bone_lengths_raised` where any) and `fps_source` (`file` or `assumed`).
    pub fn to_pose3d(&self) -> pose3d::Document {
        let mut document = self.reconstruction.to_pose3d();
        document.extra.insert("bone_lengths".into(), self.lengths.by_name().into());
        document.extra.insert("bone_lengths_source".into(), self.lengths_used.describe().into());
        document.extra.insert("fps_source".into(), if self.fps_given { "file" } else { "assumed" }.into());
        for (key, flags) in [("bone_lengths_from_model", self.from_model), ("bone_lengths_raised", self.raised)] {
            let names = segment_names(flags);
            if !names.is_empty() {
                document.extra.insert(key.into(), names.into());
            }
        }
        let sources: serde_json::Map<String, serde_json::Value> =
            Segment::ALL.iter().map(|s| (s.name().to_string(), self.length_source(*s).into())).collect();
        document.extra.insert("bone_length_sources".into(), sources.into());
        document
    }

    /// Where `segment`'s length came from, as pose3d's `bone_length_sources` says it.
    pub fn length_source(&self, segment: Segment) -> &'static str {
        let i = segment.index();
        match self.lengths_used {
            LengthsUsed::Given => "given",
            LengthsUsed::Mean { .. } => "mean body",
            LengthsUsed::Estimated { .. } if self.from_model[i] && self.unmeasured_from_prior => {
                "proportion prior given the measured segments"
            }
            LengthsUsed::Estimated { .. } if self.from_model[i] => "mean body's share",
            LengthsUsed::Estimated { .. } if self.raised[i] => "clip, raised to the width floor",
            LengthsUsed::Estimated { .. } => "clip",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_prior::Prior;
    use std::path::Path;

    fn walk(frames: usize) -> pose2d::Document {
        let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/walk.pose2d.json"));
        let mut doc = pose2d::Document::read(path).unwrap();
        doc.frames.truncate(frames);
        doc
    }

    fn run(annotations: &pose2d::Document, lengths: Lengths, options: Options) -> Outcome {
        Request { annotations, lengths, options }.run(&Prior::released()).unwrap()
    }

    #[test]
    fn the_lengths_come_from_where_the_request_says() {
        let prior = Prior::released();
        let mean = BoneLengths::new(prior.bone_lengths().mean).unwrap();
        let clip = walk(12);
        let given = mean.scaled_to_height(1.6).unwrap();
        let outcome = run(&clip, Lengths::Given(given), Options::default());
        assert_eq!((outcome.lengths, outcome.lengths_used), (given, LengthsUsed::Given));
        let outcome = run(&clip, Lengths::Mean { height: None }, Options::default());
        assert_eq!((outcome.lengths, outcome.lengths_used), (mean, LengthsUsed::Mean { scaled: false }));
        let outcome = run(&clip, Lengths::Estimated { height: Some(1.7) }, Options::default());
        assert_eq!(outcome.lengths_used, LengthsUsed::Estimated { scaled: true });
        assert!((outcome.lengths.implied_height() - 1.7).abs() < 1e-9);
        assert_ne!(outcome.lengths, mean.scaled_to_height(1.7).unwrap());
    }

    #[test]
    fn a_height_at_its_bound_is_taken_and_one_beyond_refused() {
        let clip = walk(10);
        for kind in [|h| Lengths::Estimated { height: Some(h) }, |h| Lengths::Mean { height: Some(h) }] {
            for h in [crate::HEIGHT.min, crate::HEIGHT.max] {
                let outcome = run(&clip, kind(h), Options::default());
                assert!((outcome.lengths.implied_height() - h).abs() < 1e-9, "{h}");
            }
            let refused = Request { annotations: &clip, lengths: kind(0.49), options: Options::default() }
                .run(&Prior::released())
                .unwrap_err();
            assert!(refused.to_string().contains("the standing height must be 0.5 to 2.5 m, got 0.49"), "{refused}");
        }
    }

    /// A detector that found nobody at the clip's start and end: those frames are left out and
    /// named, the rest reconstructed under their own numbers; a clip of empty frames is refused.
    #[test]
    fn empty_frames_at_the_ends_are_left_out_and_named() {
        let mut clip = walk(12);
        for n in [0, 1, 2, 11] {
            clip.frames[n].points = [None; pointlight_skeleton::JOINT_COUNT];
        }
        let outcome = run(&clip, Lengths::Mean { height: None }, Options::default());
        assert_eq!(outcome.left_out, [[0, 2], [11, 11]]);
        let numbers: Vec<u64> = outcome.reconstruction.frames.iter().map(|f| f.frame).collect();
        assert_eq!(numbers, (3..11).collect::<Vec<_>>());
        assert!(run(&walk(12), Lengths::Mean { height: None }, Options::default()).left_out.is_empty());
        for frame in &mut clip.frames {
            frame.points = [None; pointlight_skeleton::JOINT_COUNT];
        }
        let refused =
            Request { annotations: &clip, lengths: Lengths::Mean { height: None }, options: Options::default() }
                .run(&Prior::released())
                .unwrap_err();
        assert!(refused.to_string().contains("none of the 12 frames holds a joint"), "{refused}");
    }

    #[test]
    fn a_single_frame_takes_the_mean_body_unless_measuring_is_asked_for() {
        let one = walk(1);
        let outcome = run(&one, Lengths::Estimated { height: None }, Options::default());
        assert_eq!(outcome.lengths_used, LengthsUsed::Mean { scaled: false });
        let single = Options { search: Search::Single, ..Options::default() };
        assert_eq!(run(&walk(12), Lengths::Estimated { height: None }, single).lengths_used, outcome.lengths_used);
        let measured = run(&one, Lengths::Measured { height: None }, Options::default());
        assert_eq!(measured.lengths_used, LengthsUsed::Estimated { scaled: false });
    }

    #[test]
    fn the_pose3d_records_the_lengths_and_the_frame_rates_source() {
        let outcome = run(&walk(12), Lengths::Estimated { height: Some(1.7) }, Options::default());
        let doc = outcome.to_pose3d();
        assert_eq!(doc.extra["bone_lengths_source"], "estimated, size from --height");
        assert_eq!(doc.extra["fps_source"], "file");
        assert_eq!(doc.extra["bone_lengths"], serde_json::Value::Object(outcome.lengths.by_name()));
        assert_eq!(doc.frames.len(), 12);
    }
}
