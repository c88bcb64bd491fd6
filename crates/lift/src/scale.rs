//! Image scale (pixels per metre): the smallest scale at which every segment is feasible.
//!
//! Segment i with image length d_i and bone length L_i needs s ≥ d_i / L_i. A frame's
//! smallest feasible scale is the largest of its ratios. Click noise inflates single ratios, so
//! over several frames a high quantile replaces the maximum; segments still too long are clamped.

use crate::geometry::Points2;
use crate::{BoneLengths, LiftError};
use pointlight_skeleton::ranges::Bounds;
use pointlight_skeleton::{Endpoint, Joint, Pose, Segment, JOINT_COUNT, SEGMENT_COUNT};

/// How scales are estimated over a sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScaleMode {
    /// One scale for the whole sequence: the `quantile` of the frames' feasible scales.
    Sequence,
    /// Each frame its own feasible scale.
    Frame,
    /// Per-frame feasible scales, a running `quantile` over `window` frames, then a moving average.
    Smooth,
}

/// Scale estimation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleOptions {
    /// How the frames' bounds combine into scales.
    pub mode: ScaleMode,
    /// In [0, 1]; 1 is the maximum (no robustness to click noise).
    pub quantile: f64,
    /// Frames in the running windows of [`ScaleMode::Smooth`] (centred, shrunk at the ends).
    pub window: usize,
    /// The segments whose image lengths bound the scale.
    pub segments: ScaleSegments,
}

/// Which segments bound a frame's feasible scale.
///
/// Torso and shoulders bend (spine, clavicles: 46–53 cm and 34–37 cm over one CMU trial) while
/// limbs are rigid, so with lengths measured as means the bent segments push the bound above the
/// true scale; hips are rigid but short, so click noise stretches them most.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScaleSegments {
    /// All 11 segments.
    All,
    /// The 8 limb segments and the hips.
    Rigid,
    /// The 8 limb segments (upper arms, forearms, thighs, shins).
    Limbs,
}

impl ScaleSegments {
    /// The segments of this set.
    pub fn segments(self) -> &'static [Segment] {
        use Segment::*;
        const LIMBS_AND_HIPS: [Segment; 9] =
            [LeftUpperArm, LeftForearm, RightUpperArm, RightForearm, LeftThigh, LeftShin, RightThigh, RightShin, Hips];
        match self {
            ScaleSegments::All => &Segment::ALL,
            ScaleSegments::Rigid => &LIMBS_AND_HIPS,
            ScaleSegments::Limbs => &LIMBS_AND_HIPS[..8],
        }
    }
}

/// Default quantile of the feasible scales in the sequence and smooth modes. Low, because click
/// noise stretches segments in the image far more often than it shrinks the largest ratio: at
/// 2 px, the 0.2 quantile over half a second is closer to the true scale than the maximum (chosen
/// by `eval tune` on the validation subjects, each held out in turn: docs/eval.md).
pub const DEFAULT_SCALE_QUANTILE: f64 = 0.2;
/// Default window of [`ScaleMode::Smooth`]: half a second at 30 fps (chosen with the quantile).
pub const DEFAULT_SCALE_WINDOW: usize = 15;

/// Range of [`ScaleOptions::quantile`] (`--scale-quantile`).
pub const SCALE_QUANTILE: Bounds = Bounds { min: 0.0, max: 1.0, unit: "" };
/// Range of [`ScaleOptions::window`] (`--scale-window`): a frame to an hour at 30 fps.
pub const SCALE_WINDOW: Bounds = Bounds { min: 1.0, max: 108_000.0, unit: "frames" };

impl ScaleOptions {
    /// Refuses a quantile or a window out of its range; [`crate::Options::validate`] runs it.
    pub fn validate(&self) -> Result<(), LiftError> {
        SCALE_QUANTILE.check(self.quantile).map_err(|m| LiftError::parameter(format!("scale quantile {m}")))?;
        SCALE_WINDOW.check(self.window as f64).map_err(|m| LiftError::parameter(format!("scale window {m}")))?;
        Ok(())
    }
}

impl Default for ScaleOptions {
    fn default() -> ScaleOptions {
        // Chosen by `eval tune` on the validation subjects (docs/eval.md).
        ScaleOptions {
            mode: ScaleMode::Smooth,
            quantile: DEFAULT_SCALE_QUANTILE,
            window: DEFAULT_SCALE_WINDOW,
            segments: ScaleSegments::Rigid,
        }
    }
}

/// Image length of a segment, pixels (torso between the image midpoints of hips and shoulders).
pub(crate) fn image_length(points: &Points2, segment: Segment) -> f64 {
    let at = |e: Endpoint| match e {
        Endpoint::Joint(j) => points[j.index()],
        Endpoint::MidHip => mid(points, Joint::LeftHip),
        Endpoint::MidShoulder => mid(points, Joint::LeftShoulder),
    };
    let (a, b) = segment.endpoints();
    let (a, b) = (at(a), at(b));
    (b[0] - a[0]).hypot(b[1] - a[1])
}

fn mid(points: &Points2, left: Joint) -> [f64; 2] {
    let (a, b) = (points[left.index()], points[left.mirror().index()]);
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
}

/// Whether both ends of `segment` were seen (a torso end is a midpoint: both joints of its pair).
pub(crate) fn segment_seen(seen: &[bool; JOINT_COUNT], segment: Segment) -> bool {
    let end = |e: Endpoint| match e {
        Endpoint::Joint(j) => seen[j.index()],
        Endpoint::MidHip => seen[Joint::LeftHip.index()] && seen[Joint::RightHip.index()],
        Endpoint::MidShoulder => seen[Joint::LeftShoulder.index()] && seen[Joint::RightShoulder.index()],
    };
    let (a, b) = segment.endpoints();
    end(a) && end(b)
}

/// Per-segment factors on a frame's bounds for perspective: seen through a pinhole, a segment at
/// depth Z looks longer than it would at the root's depth Z_root by Z_root / Z, so its ratio d / L
/// bounds the root's scale only after multiplying by Z / Z_root ([`depth_factors`]).
pub(crate) type DepthFactors = [f64; SEGMENT_COUNT];

/// No correction: every segment at the root's depth (orthographic projection).
pub(crate) const NO_DEPTH_CORRECTION: DepthFactors = [1.0; SEGMENT_COUNT];

/// Z / Z_root of every segment's midpoint for a pose in camera coordinates (z towards the camera,
/// the root's z at 0) whose root lies `root_depth` metres in front of the camera.
pub(crate) fn depth_factors(pose: &Pose, root_depth: f64) -> DepthFactors {
    Segment::ALL.map(|s| {
        let (a, b) = s.endpoints();
        let z = (pose.endpoint(a)[2] + pose.endpoint(b)[2]) / 2.0;
        (root_depth - z) / root_depth
    })
}

/// The smallest scale at which none of `segments` with both ends seen is longer in the image than
/// its bone, each ratio multiplied by its depth factor: a guessed end (interpolated or inferred)
/// must not bound the scale. NaN when none of `segments` was seen.
fn feasible_scale(
    points: &Points2,
    seen: &[bool; JOINT_COUNT],
    factors: &DepthFactors,
    lengths: &BoneLengths,
    segments: ScaleSegments,
) -> f64 {
    let mut bounds = segments.segments().iter().filter(|s| segment_seen(seen, **s)).peekable();
    if bounds.peek().is_none() {
        return f64::NAN;
    }
    bounds.map(|s| image_length(points, *s) / lengths.get(*s) * factors[s.index()]).fold(0.0, f64::max)
}

/// Linear-interpolation quantile (the "type 7" definition) of unsorted values; `q` in [0, 1].
pub(crate) fn quantile(values: &[f64], q: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, frac) = (pos.floor() as usize, pos.fract());
    if lo + 1 < sorted.len() {
        sorted[lo] + frac * (sorted[lo + 1] - sorted[lo])
    } else {
        sorted[lo]
    }
}

/// One scale per frame, pixels per metre: each frame's smallest feasible scale over
/// `options.segments`, combined over frames as `options.mode` says ([`ScaleMode::Frame`] with one
/// frame is a single image's bound).
///
/// With `seen` (one mask per frame), a frame's bound comes only from its segments with both ends
/// seen; a frame with none takes no part in the quantiles and borrows its window's scale (sequence
/// and smooth modes). `None`: every point was seen. `numbers` are the frames' numbers as written,
/// for errors. Fails, naming the frame, where no bound is left (per-frame mode, or a whole window
/// without one) or every segment has zero length in the image.
pub fn estimate_scales(
    frames: &[Points2],
    seen: Option<&[[bool; JOINT_COUNT]]>,
    numbers: &[u64],
    lengths: &BoneLengths,
    options: &ScaleOptions,
) -> Result<Vec<f64>, LiftError> {
    let all_seen;
    let seen = match seen {
        Some(seen) => seen,
        None => {
            all_seen = vec![[true; JOINT_COUNT]; frames.len()];
            &all_seen
        }
    };
    estimate_scales_corrected(frames, seen, &vec![NO_DEPTH_CORRECTION; frames.len()], numbers, lengths, options)
}

/// [`estimate_scales`] with each frame's bounds corrected for perspective by `factors`
/// (one per frame, [`depth_factors`]).
pub(crate) fn estimate_scales_corrected(
    frames: &[Points2],
    seen: &[[bool; JOINT_COUNT]],
    factors: &[DepthFactors],
    numbers: &[u64],
    lengths: &BoneLengths,
    options: &ScaleOptions,
) -> Result<Vec<f64>, LiftError> {
    options.validate()?;
    let feasible: Vec<f64> = frames
        .iter()
        .zip(seen)
        .zip(factors)
        .map(|((p, seen), f)| feasible_scale(p, seen, f, lengths, options.segments))
        .collect();
    let scales = match options.mode {
        ScaleMode::Sequence => vec![bounded(&feasible, |v| quantile(v, options.quantile)); frames.len()],
        ScaleMode::Frame => feasible,
        ScaleMode::Smooth => {
            let robust = running(&feasible, options.window, |w| bounded(w, |v| quantile(v, options.quantile)));
            running(&robust, options.window, |w| bounded(w, |v| v.iter().sum::<f64>() / v.len() as f64))
        }
    };
    if let Some(i) = scales.iter().position(|s| s.is_nan()) {
        let names: Vec<&str> = options.segments.segments().iter().map(|s| s.name()).collect();
        let message = format!(
            "no scale segment ({}) has both ends seen here or nearby: the image scale cannot be estimated",
            names.join(", ")
        );
        return Err(LiftError::value(message).at_frame(numbers[i]));
    }
    if let Some(i) = scales.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        let message = "every segment has zero length in the image: no scale can be estimated";
        return Err(LiftError::value(message).at_frame(numbers[i]));
    }
    Ok(scales)
}

/// `f` of the values that are bounds (not NaN), or NaN when there are none.
fn bounded(values: &[f64], f: impl Fn(&[f64]) -> f64) -> f64 {
    if values.iter().all(|v| !v.is_nan()) {
        return f(values);
    }
    let kept: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    if kept.is_empty() {
        f64::NAN
    } else {
        f(&kept)
    }
}

/// `f` over a centred window of `window` values, shrunk at the ends.
fn running(values: &[f64], window: usize, f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    let half = window / 2;
    (0..values.len()).map(|i| f(&values[i.saturating_sub(half)..(i + half + 1).min(values.len())])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lengths() -> BoneLengths {
        BoneLengths::new([0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52]).unwrap()
    }

    const ALL_SEEN: [bool; JOINT_COUNT] = [true; JOINT_COUNT];

    /// A frame's bound over `segments` with those of `seen`, without perspective correction.
    fn bound(points: &Points2, seen: &[bool; JOINT_COUNT], lengths: &BoneLengths, segments: ScaleSegments) -> f64 {
        feasible_scale(points, seen, &NO_DEPTH_CORRECTION, lengths, segments)
    }

    #[test]
    fn depth_factors_undo_perspective_exactly_for_segments_parallel_to_the_image() {
        // Right arm and legs at the root's depth 4 m, the left arm held out 0.5 m towards the
        // camera, every limb segment parallel to the image: its image length is f L / Z exactly.
        let b = lengths();
        let (focal, root_depth) = (1000.0, 4.0);
        let (ua, fa, th, sh) = (
            b.get(Segment::LeftUpperArm),
            b.get(Segment::LeftForearm),
            b.get(Segment::LeftThigh),
            b.get(Segment::LeftShin),
        );
        let pose = Pose::new([
            [-0.18, 0.5, 0.5],
            [0.18, 0.5, 0.0],
            [-0.18 - ua, 0.5, 0.5],
            [0.18, 0.5 - ua, 0.0],
            [-0.18 - ua - fa, 0.5, 0.5],
            [0.18, 0.5 - ua - fa, 0.0],
            [-0.11, 0.0, 0.0],
            [0.11, 0.0, 0.0],
            [-0.11, -th, 0.0],
            [0.11, -th, 0.0],
            [-0.11, -th - sh, 0.0],
            [0.11, -th - sh, 0.0],
        ]);
        let points: Points2 =
            pose.points.map(|[x, y, z]| [focal * x / (root_depth - z), -focal * y / (root_depth - z)]);
        let factors = depth_factors(&pose, root_depth);
        assert_eq!(factors[Segment::RightForearm.index()], 1.0);
        assert!((factors[Segment::LeftForearm.index()] - 3.5 / 4.0).abs() < 1e-12);
        let options = ScaleOptions { mode: ScaleMode::Frame, quantile: 1.0, window: 1, segments: ScaleSegments::Limbs };
        let seen = [[true; JOINT_COUNT]];
        let plain = estimate_scales_corrected(&[points], &seen, &[NO_DEPTH_CORRECTION], &[0], &b, &options).unwrap()[0];
        let corrected = estimate_scales_corrected(&[points], &seen, &[factors], &[0], &b, &options).unwrap()[0];
        assert!((plain - focal / 3.5).abs() < 1e-9, "the near arm bounds the plain estimate: {plain}");
        assert!((corrected - focal / root_depth).abs() < 1e-9, "corrected: the root's true scale, got {corrected}");
        assert_eq!(plain, estimate_scales(&[points], Some(&seen), &[0], &b, &options).unwrap()[0]);
        assert_eq!(plain, estimate_scales(&[points], None, &[0], &b, &options).unwrap()[0]);
    }

    #[test]
    fn quantile_matches_closed_form() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert!((quantile(&v, 0.9) - 4.6).abs() < 1e-12);
        assert_eq!(quantile(&[7.0], 0.3), 7.0);
    }

    #[test]
    fn feasible_scale_is_the_largest_ratio_and_makes_every_segment_fit() {
        let mut points = [[0.0; 2]; JOINT_COUNT];
        for (i, p) in points.iter_mut().enumerate() {
            *p = [100.0 + 37.0 * (i as f64 * 1.3).sin() * i as f64, 50.0 + 23.0 * i as f64];
        }
        let b = lengths();
        let s = bound(&points, &ALL_SEEN, &b, ScaleSegments::All);
        let brute = Segment::ALL.iter().map(|seg| image_length(&points, *seg) / b.get(*seg)).fold(0.0, f64::max);
        assert_eq!(s, brute);
        for seg in Segment::ALL {
            assert!(image_length(&points, seg) / s <= b.get(seg) * (1.0 + 1e-12));
        }
        // Doubling the image doubles the scale.
        let doubled = points.map(|p| [2.0 * p[0], 2.0 * p[1]]);
        assert!((bound(&doubled, &ALL_SEEN, &b, ScaleSegments::All) - 2.0 * s).abs() < 1e-9 * s);
    }

    #[test]
    fn modes_follow_their_definitions() {
        let b = lengths();
        let base: Points2 = std::array::from_fn(|i| [10.0 * i as f64, 13.0 * (i % 3) as f64]);
        let s0 = bound(&base, &ALL_SEEN, &b, ScaleSegments::All);
        // Frame 5 is an outlier twice as large.
        let frames: Vec<Points2> =
            (0..11).map(|i| base.map(|p| if i == 5 { [p[0] * 2.0, p[1] * 2.0] } else { p })).collect();
        let numbers: Vec<u64> = (0..11).collect();
        let get = |mode, quantile, window| {
            estimate_scales(
                &frames,
                None,
                &numbers,
                &b,
                &ScaleOptions { mode, quantile, window, segments: ScaleSegments::All },
            )
            .unwrap()
        };
        let seq = get(ScaleMode::Sequence, 0.9, 1);
        assert!(seq.iter().all(|s| (s - s0).abs() < 1e-9 * s0), "the 90% quantile ignores one outlier in 11");
        assert!((get(ScaleMode::Sequence, 1.0, 1)[0] - 2.0 * s0).abs() < 1e-9 * s0);
        let frame = get(ScaleMode::Frame, 0.5, 1);
        assert!((frame[5] - 2.0 * s0).abs() < 1e-9 * s0 && (frame[4] - s0).abs() < 1e-9 * s0);
        let smooth = get(ScaleMode::Smooth, 0.5, 5);
        assert!(smooth.iter().all(|s| (s - s0).abs() < 1e-9 * s0), "a running median removes a single spike");
    }

    #[test]
    fn segment_sets_bound_the_scale_by_their_own_ratios_only() {
        let b = lengths();
        let base: Points2 = std::array::from_fn(|i| [10.0 * i as f64, 13.0 * (i % 3) as f64]);
        let ratio = |s: Segment| image_length(&base, s) / b.get(s);
        for set in [ScaleSegments::All, ScaleSegments::Rigid, ScaleSegments::Limbs] {
            let brute =
                Segment::ALL.iter().filter(|s| set.segments().contains(s)).map(|s| ratio(*s)).fold(0.0, f64::max);
            assert_eq!(bound(&base, &ALL_SEEN, &b, set), brute);
        }
        assert_eq!(ScaleSegments::Limbs.segments().len(), 8);
        assert!(!ScaleSegments::Rigid.segments().contains(&Segment::Torso));
        assert!(ScaleSegments::Rigid.segments().contains(&Segment::Hips));
        assert!(!ScaleSegments::Limbs.segments().contains(&Segment::Hips));
    }

    #[test]
    fn unseen_ends_do_not_bound_and_frames_without_a_bound_borrow_their_window() {
        let b = lengths();
        let base: Points2 = std::array::from_fn(|i| [10.0 * i as f64, 13.0 * (i % 3) as f64]);
        let ratio = |s: Segment| image_length(&base, s) / b.get(s);
        let mut seen = [true; JOINT_COUNT];
        seen[Joint::LeftElbow.index()] = false;
        // Brute force: the largest ratio over the segments that do not touch the left elbow.
        let touching = [Segment::LeftUpperArm, Segment::LeftForearm];
        let brute = Segment::ALL.iter().filter(|s| !touching.contains(s)).map(|s| ratio(*s)).fold(0.0, f64::max);
        assert_eq!(bound(&base, &seen, &b, ScaleSegments::All), brute);
        // A hidden hip hides both hips' segment, the thigh and the torso (its end is the mid-hip).
        let mut no_hip = [true; JOINT_COUNT];
        no_hip[Joint::RightHip.index()] = false;
        for s in Segment::ALL {
            let expected = !matches!(s, Segment::Hips | Segment::RightThigh | Segment::Torso);
            assert_eq!(segment_seen(&no_hip, s), expected, "{s:?}");
        }
        assert!(bound(&base, &[false; JOINT_COUNT], &b, ScaleSegments::Rigid).is_nan());

        let frames = vec![base; 9];
        let numbers: Vec<u64> = (10..19).collect();
        let mut masks = vec![[true; JOINT_COUNT]; 9];
        masks[4] = [false; JOINT_COUNT];
        let options = |mode| ScaleOptions { mode, quantile: 0.5, window: 5, segments: ScaleSegments::All };
        let s0 = bound(&base, &ALL_SEEN, &b, ScaleSegments::All);
        for mode in [ScaleMode::Smooth, ScaleMode::Sequence] {
            let scales = estimate_scales(&frames, Some(&masks), &numbers, &b, &options(mode)).unwrap();
            assert!(scales.iter().all(|s| (s - s0).abs() < 1e-12 * s0), "{mode:?}: {scales:?}");
        }
        let e = estimate_scales(&frames, Some(&masks), &numbers, &b, &options(ScaleMode::Frame)).unwrap_err();
        assert_eq!(e.frame, Some(14));
        assert!(e.message.contains("both ends seen"), "{}", e.message);
    }

    #[test]
    fn degenerate_frames_are_reported_with_their_number() {
        let frames = vec![[[3.0, 4.0]; JOINT_COUNT]];
        let e = estimate_scales(&frames, None, &[17], &lengths(), &ScaleOptions::default()).unwrap_err();
        assert_eq!(e.frame, Some(17));
    }
}
