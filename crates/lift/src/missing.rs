//! Joints that were not seen (`null` in the pose2d file).
//!
//! - In a sequence, a joint's 2D track is bridged over its gaps ([`bridge_gaps`]): its offset
//!   from its anchor (the next joint towards the torso, or the other joint of its pair) is
//!   interpolated linearly in frame number between the nearest frames that saw it, so the joint
//!   follows the body, and held before its first and after its last sighting when that end gap
//!   is at most [`MAX_END_HOLD`] frames (a longer one goes to the prior, frame by frame, as
//!   below). The bridged point is then lifted like any click (its depth sign is left to the prior
//!   and the travel cost).
//! - In one frame (single-frame search, a lone frame, a joint never seen in the sequence, or a
//!   long end gap) the missing joint's 2D position comes from the prior ([`infer_missing`]): every
//!   position in the disk of radius L · s around its anchor's point, with both depth signs, is a
//!   direction of the segment on the sphere, and the search keeps the one whose best
//!   configuration has the highest factored log-prior (a coarse grid, then two finer grids around
//!   each of the best few coarse points). Several missing joints are searched one at a time,
//!   parents first, for a few sweeps (coordinate ascent).
//!
//! A frame needs half the body's joints known (seen, or bridged in sequence search),
//! including a shoulder and a hip ([`check_known`]): the searched disks hang off them.

use crate::scale::image_length;
use crate::{
    BoneLengths, Camera, FactoredPrior, FrameCandidates, FrameScores, LiftError, Points2, Projection, ScaleSegments,
};
use pointlight_skeleton::{Endpoint, Joint, Segment, JOINT_COUNT};

/// Fewest joints a frame must know before the prior fills in the rest: half the body.
const MIN_KNOWN_JOINTS: usize = 6;

/// Radius of the searched disk in steps of the finest grid: the coarse grid has spacing
/// 9 steps (radius 4 coarse cells), the two finer grids 3 and 1 step(s). At a typical 80 px
/// forearm (0.26 m at 300 px/m) a step is 2.2 px, about 1.6° of direction in the image plane.
/// Public because it is [`infer_missing`]'s resolution: its result lies on this lattice.
pub const GRID_RADIUS_STEPS: i64 = 36;
/// Spacing of each grid level in finest steps, coarse first.
const LEVEL_STEPS: [i64; 3] = [9, 3, 1];
/// Half-width in cells of the finer grids around the best point of the level before.
const FINE_HALF_WIDTH: i64 = 3;
/// Coarse points refined by the finer grids, best first: the prior is often bimodal over the disk
/// (a limb forward or back), and the best coarse point need not lie in the best mode.
const REFINED_STARTS: usize = 3;
/// Coordinate-ascent sweeps over several missing joints (the search stops early when a sweep
/// moves nothing).
const MAX_SWEEPS: usize = 3;

/// End gaps of at most this many frames (0.8 s at 30 fps) hold the joint's nearest seen offset
/// from its anchor; longer ones are left to the prior in each frame. Holding wins on short gaps
/// and the prior on long ones, because a held limb drifts from the moving body; `eval missing`
/// measures where they cross (`docs/eval-missing.md`), with [`crate::PreparedClip::with_end_hold`].
pub const MAX_END_HOLD: u64 = 25;

/// The joint a missing joint's disk hangs off, and the segment between them: the other joint of
/// a shoulder or hip pair, else the next joint towards the torso.
pub fn anchor(joint: Joint) -> (Joint, Segment) {
    let i = joint.index();
    let parent = match joint {
        Joint::LeftShoulder | Joint::RightShoulder | Joint::LeftHip | Joint::RightHip => joint.mirror(),
        _ => Joint::ALL[i - 2],
    };
    let segment = Segment::ALL
        .into_iter()
        .find(|s| {
            let (a, b) = s.endpoints();
            (a, b) == (Endpoint::Joint(parent), Endpoint::Joint(joint))
                || (a, b) == (Endpoint::Joint(joint), Endpoint::Joint(parent))
        })
        .expect("every joint has a segment to its anchor");
    (parent, segment)
}

/// Steps from the torso: 0 for shoulders and hips, 1 for elbows and knees, 2 for wrists and ankles.
fn depth(joint: Joint) -> usize {
    (joint.index() % 6) / 2
}

/// The joints further down the same limb (they move with `joint` while it is searched).
fn descendants(joint: Joint) -> impl Iterator<Item = Joint> {
    let i = joint.index();
    let group_end = if joint.is_upper() { 6 } else { 12 };
    (i + 2..group_end).step_by(2).map(|k| Joint::ALL[k])
}

/// Whether a frame knows enough joints for the rest to be inferred; the message says what is short.
pub fn check_known(known: &[bool; JOINT_COUNT]) -> Result<(), String> {
    let count = known.iter().filter(|k| **k).count();
    let any = |a: Joint| known[a.index()] || known[a.mirror().index()];
    if count < MIN_KNOWN_JOINTS || !any(Joint::LeftShoulder) || !any(Joint::LeftHip) {
        return Err(format!(
            "only {count} of {JOINT_COUNT} joints are known{}: a frame needs at least {MIN_KNOWN_JOINTS}, \
             including a shoulder and a hip",
            if any(Joint::LeftShoulder) && any(Joint::LeftHip) { "" } else { " (no shoulder or no hip)" }
        ));
    }
    Ok(())
}

/// Fills each joint's gaps in place and returns which points are now known (seen or bridged).
/// Over a gap between two frames where it was `seen`, the joint's offset from its [`anchor`] is
/// interpolated linearly in frame number and added to the anchor's point, so that the joint
/// follows the body (the anchor is bridged first); where the anchor is not known throughout, the
/// joint's own position is interpolated. End gaps of at most `max_end_hold` frames hold the
/// nearest seen offset (or position) likewise; longer ones, and joints never seen, stay unknown.
pub fn bridge_gaps(
    points: &mut [Points2],
    seen: &[[bool; JOINT_COUNT]],
    numbers: &[u64],
    max_end_hold: u64,
) -> Vec<[bool; JOINT_COUNT]> {
    let mut known = seen.to_vec();
    let n = points.len();
    let mut order = Joint::ALL;
    order.sort_by_key(|j| depth(*j));
    for joint in order {
        let (j, r) = (joint.index(), anchor(joint).0.index());
        let at: Vec<usize> = (0..n).filter(|&i| seen[i][j]).collect();
        let (Some(&first), Some(&last)) = (at.first(), at.last()) else { continue };
        for pair in at.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let span = (numbers[b] - numbers[a]) as f64;
            fill(points, &mut known, (j, r), a + 1..b, (a, b), |i| (numbers[i] - numbers[a]) as f64 / span);
        }
        if numbers[first] - numbers[0] <= max_end_hold {
            fill(points, &mut known, (j, r), 0..first, (first, first), |_| 0.0);
        }
        if numbers[n - 1] - numbers[last] <= max_end_hold {
            fill(points, &mut known, (j, r), last + 1..n, (last, last), |_| 0.0);
        }
    }
    known
}

/// Fills joint `j` over frames `range` from its seen frames `a` and `b` (the same frame for a
/// hold), `t(i)` being the weight of `b`: its offset from joint `r` (its anchor) when that is known
/// throughout, else its position.
fn fill(
    points: &mut [Points2],
    known: &mut [[bool; JOINT_COUNT]],
    (j, r): (usize, usize),
    range: std::ops::Range<usize>,
    (a, b): (usize, usize),
    t: impl Fn(usize) -> f64,
) {
    let relative = range.clone().chain([a, b]).all(|i| known[i][r]);
    let base = |points: &[Points2], i: usize| if relative { points[i][r] } else { [0.0; 2] };
    let offset = |points: &[Points2], i: usize| [0, 1].map(|k| points[i][j][k] - base(points, i)[k]);
    let (p, q) = (offset(points, a), offset(points, b));
    for i in range {
        let (t, base) = (t(i), base(points, i));
        points[i][j] = [0, 1].map(|k| base[k] + p[k] + t * (q[k] - p[k]));
        known[i][j] = true;
    }
}

/// The camera with its principal point: the image centre when the size is known, else the
/// centroid of the seen clicks (the same sum as [`Projection::new`] when every click is seen).
pub fn projection(
    camera: Camera,
    image_size: Option<[f64; 2]>,
    points: &[Points2],
    seen: &[[bool; JOINT_COUNT]],
) -> Projection {
    if image_size.is_some() {
        return Projection::new(camera, image_size, &[]);
    }
    let seen_points = points.iter().zip(seen).flat_map(|(p, s)| p.iter().zip(s).filter(|(_, s)| **s).map(|(p, _)| *p));
    let (sum, count) = seen_points.fold(([0.0, 0.0], 0usize), |(a, n), p| ([a[0] + p[0], a[1] + p[1]], n + 1));
    let n = count.max(1) as f64;
    Projection { camera, principal: [sum[0] / n, sum[1] / n] }
}

/// How well a filled-in frame fits: first how far (pixels, summed) the limb segments touching an
/// unknown joint overshoot their bone's image length L · s, then the best configuration's
/// log-prior. Fits compare in that order: feasibility first. Only limbs count: they are rigid,
/// while the torso bends and the shoulder and hip pairs are short and noisy (see
/// [`crate::ScaleSegments`]), so those are often too long in the image whatever the missing joint
/// does; the segment to the anchor always fits (the search stays in its disk).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// Summed image overshoot (pixels) of the limb segments touching an unknown joint: 0 when all fit.
    pub excess: f64,
    /// Log-prior of the frame's best configuration with the joints placed so.
    pub log_prior: f64,
}

impl Fit {
    /// How well `points` fit: unknown joints placed there, lifted at `scale`.
    pub fn of(
        points: &Points2,
        known: &[bool; JOINT_COUNT],
        projection: &Projection,
        scale: f64,
        lengths: &BoneLengths,
        prior: &impl FactoredPrior,
    ) -> Fit {
        let excess = ScaleSegments::Limbs
            .segments()
            .iter()
            .filter(|s| {
                let (a, b) = s.endpoints();
                [a, b].iter().any(|e| matches!(e, Endpoint::Joint(j) if !known[j.index()]))
            })
            .map(|s| (image_length(points, *s) - lengths.get(*s) * scale).max(0.0))
            .sum();
        let candidates = FrameCandidates::new(points, projection, scale, lengths);
        Fit { excess, log_prior: FrameScores::new(prior, &candidates).best().1 }
    }

    /// Strictly better: less overshoot, or as little and a higher log-prior.
    pub fn better_than(&self, other: &Fit) -> bool {
        self.excess < other.excess || (self.excess == other.excess && self.log_prior > other.log_prior)
    }
}

/// `points` with every joint not `known` placed by the prior (see the module notes). Fails when
/// the frame knows too little ([`check_known`]).
pub fn infer_missing(
    points: &Points2,
    known: &[bool; JOINT_COUNT],
    projection: &Projection,
    scale: f64,
    lengths: &BoneLengths,
    prior: &impl FactoredPrior,
) -> Result<Points2, LiftError> {
    check_known(known).map_err(LiftError::value)?;
    let mut missing: Vec<Joint> = Joint::ALL.into_iter().filter(|j| !known[j.index()]).collect();
    missing.sort_by_key(|j| depth(*j));
    let mut out = *points;
    // Start each missing joint on its anchor (its segment along the line of sight), parents first.
    for j in &missing {
        out[j.index()] = out[anchor(*j).0.index()];
    }
    let sweeps = if missing.len() == 1 { 1 } else { MAX_SWEEPS };
    for _ in 0..sweeps {
        let mut moved = false;
        for j in &missing {
            let before = out[j.index()];
            out = search_joint(&out, known, *j, projection, scale, lengths, prior);
            moved |= out[j.index()] != before;
        }
        if !moved {
            break;
        }
    }
    Ok(out)
}

/// `points` with `joint` moved to the best point of the grids in its disk (its missing
/// descendants shifted with it), all else fixed.
fn search_joint(
    points: &Points2,
    known: &[bool; JOINT_COUNT],
    joint: Joint,
    projection: &Projection,
    scale: f64,
    lengths: &BoneLengths,
    prior: &impl FactoredPrior,
) -> Points2 {
    let (parent, segment) = anchor(joint);
    let centre = points[parent.index()];
    let step = lengths.get(segment) * scale / GRID_RADIUS_STEPS as f64;
    let followers: Vec<Joint> = descendants(joint).filter(|d| !known[d.index()]).collect();
    // The frame with `joint` at lattice point (a, b) of the disk.
    let place = |(a, b): (i64, i64)| {
        let target = [centre[0] + a as f64 * step, centre[1] + b as f64 * step];
        let shift = [target[0] - points[joint.index()][0], target[1] - points[joint.index()][1]];
        let mut p = *points;
        for k in std::iter::once(joint).chain(followers.iter().copied()) {
            p[k.index()] = [p[k.index()][0] + shift[0], p[k.index()][1] + shift[1]];
        }
        p[joint.index()] = target;
        p
    };
    let inside = |(a, b): (i64, i64)| a * a + b * b <= GRID_RADIUS_STEPS * GRID_RADIUS_STEPS;
    // Fits by lattice cell, so that grids sharing a cell score it once.
    let mut cache: Vec<((i64, i64), Fit)> = Vec::new();
    let mut fit_at = |cell: (i64, i64)| -> Option<Fit> {
        if !inside(cell) {
            return None;
        }
        if let Some((_, fit)) = cache.iter().find(|(c, _)| *c == cell) {
            return Some(*fit);
        }
        let fit = Fit::of(&place(cell), known, projection, scale, lengths, prior);
        cache.push((cell, fit));
        Some(fit)
    };
    let coarse = GRID_RADIUS_STEPS / LEVEL_STEPS[0];
    let mut starts: Vec<((i64, i64), Fit)> = (-coarse..=coarse)
        .flat_map(|a| (-coarse..=coarse).map(move |b| (a * LEVEL_STEPS[0], b * LEVEL_STEPS[0])))
        .filter_map(|cell| fit_at(cell).map(|fit| (cell, fit)))
        .collect();
    // Best first, in the order of `Fit::better_than`; the sort is stable, so ties keep grid order.
    starts.sort_by(|x, y| x.1.excess.total_cmp(&y.1.excess).then(y.1.log_prior.total_cmp(&x.1.log_prior)));
    let mut best = starts[0];
    for start in starts.into_iter().take(REFINED_STARTS) {
        let mut local = start;
        for &spacing in &LEVEL_STEPS[1..] {
            let c = local.0;
            for a in -FINE_HALF_WIDTH..=FINE_HALF_WIDTH {
                for b in -FINE_HALF_WIDTH..=FINE_HALF_WIDTH {
                    let cell = (c.0 + a * spacing, c.1 + b * spacing);
                    if let Some(fit) = fit_at(cell).filter(|f| f.better_than(&local.1)) {
                        local = (cell, fit);
                    }
                }
            }
        }
        if local.1.better_than(&best.1) {
            best = local;
        }
    }
    place(best.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchors_descendants_and_depths_follow_the_chains() {
        use Joint::*;
        assert_eq!(anchor(LeftShoulder), (RightShoulder, Segment::Shoulders));
        assert_eq!(anchor(RightHip), (LeftHip, Segment::Hips));
        assert_eq!(anchor(LeftWrist), (LeftElbow, Segment::LeftForearm));
        assert_eq!(anchor(RightKnee), (RightHip, Segment::RightThigh));
        assert_eq!(anchor(RightAnkle), (RightKnee, Segment::RightShin));
        assert_eq!(descendants(LeftShoulder).collect::<Vec<_>>(), [LeftElbow, LeftWrist]);
        assert_eq!(descendants(RightKnee).collect::<Vec<_>>(), [RightAnkle]);
        assert_eq!(descendants(LeftWrist).count(), 0);
        assert_eq!([LeftHip, RightElbow, LeftAnkle].map(depth), [0, 1, 2]);
    }

    #[test]
    fn gaps_interpolate_the_offset_from_the_anchor_and_ends_hold_it() {
        // One joint (left wrist) seen at frames 2, 4 and 10 (numbers with a gap), hand values.
        let numbers = [0, 1, 2, 3, 4, 6, 8, 10, 11];
        let mut points = vec![[[f64::NAN; 2]; JOINT_COUNT]; numbers.len()];
        let mut seen = vec![[true; JOINT_COUNT]; numbers.len()];
        for (i, s) in seen.iter_mut().enumerate() {
            s[Joint::LeftWrist.index()] = [2, 4, 7].contains(&i);
            for (j, p) in points[i].iter_mut().enumerate() {
                *p = [j as f64, i as f64];
            }
        }
        let w = Joint::LeftWrist.index();
        points[2][w] = [10.0, 20.0];
        points[4][w] = [30.0, 0.0];
        points[7][w] = [0.0, 60.0];
        let raw = points.clone();
        let wrist_track_is = |track: &[[[f64; 2]; JOINT_COUNT]], expected: [[f64; 2]; 9]| {
            for (i, e) in expected.iter().enumerate() {
                let p = track[i][w];
                assert!((p[0] - e[0]).abs() < 1e-12 && (p[1] - e[1]).abs() < 1e-12, "frame {i}: {p:?}");
            }
        };
        let known = bridge_gaps(&mut points, &seen, &numbers, u64::MAX);
        assert!(known.iter().all(|k| k.iter().all(|k| *k)));
        // The wrist's offsets from its elbow (at [2, i]) at the seen frames are [8, 18], [28, -4] and
        // [-2, 53]: interpolated by frame number (frame 6 is a third of the way from 4 to 10) and
        // held at the ends, then put back on the elbow.
        let expected = [
            [10.0, 18.0],
            [10.0, 19.0],
            [10.0, 20.0],
            [20.0, 10.0],
            [30.0, 0.0],
            [20.0, 20.0],
            [10.0, 40.0],
            [0.0, 60.0],
            [0.0, 61.0],
        ];
        wrist_track_is(&points, expected);
        assert_eq!(points[3][0], [0.0, 3.0], "seen joints are untouched");
        // With its elbow never seen the wrist's own position is interpolated and held.
        let mut no_elbow = raw.clone();
        let mut seen_no_elbow = seen.clone();
        seen_no_elbow.iter_mut().for_each(|s| s[Joint::LeftElbow.index()] = false);
        let known = bridge_gaps(&mut no_elbow, &seen_no_elbow, &numbers, u64::MAX);
        assert!(known.iter().all(|k| k[w] && !k[Joint::LeftElbow.index()]));
        let absolute = [
            [10.0, 20.0],
            [10.0, 20.0],
            [10.0, 20.0],
            [20.0, 10.0],
            [30.0, 0.0],
            [20.0, 20.0],
            [10.0, 40.0],
            [0.0, 60.0],
            [0.0, 60.0],
        ];
        wrist_track_is(&no_elbow, absolute);
        // With a hold of one frame the two-frame start gap is left unknown, the one-frame end gap held.
        let mut again = points.clone();
        let known = bridge_gaps(&mut again, &seen, &numbers, 1);
        assert_eq!(
            (0..numbers.len()).map(|i| known[i][w]).collect::<Vec<_>>(),
            [false, false, true, true, true, true, true, true, true]
        );
        // A joint never seen stays unknown.
        let none = vec![[false; JOINT_COUNT]; numbers.len()];
        assert!(bridge_gaps(&mut again, &none, &numbers, u64::MAX).iter().all(|k| k.iter().all(|k| !*k)));
    }

    #[test]
    fn the_rule_asks_for_half_the_joints_with_a_shoulder_and_a_hip() {
        let mut known = [true; JOINT_COUNT];
        assert!(check_known(&known).is_ok());
        for j in [
            Joint::LeftWrist,
            Joint::RightWrist,
            Joint::LeftElbow,
            Joint::RightElbow,
            Joint::LeftShoulder,
            Joint::LeftAnkle,
        ] {
            known[j.index()] = false;
        }
        assert!(check_known(&known).is_ok(), "six known, with a shoulder and a hip");
        known[Joint::RightAnkle.index()] = false;
        assert!(check_known(&known).unwrap_err().contains("only 5 of 12"));
        let mut no_hips = [true; JOINT_COUNT];
        no_hips[Joint::LeftHip.index()] = false;
        no_hips[Joint::RightHip.index()] = false;
        assert!(check_known(&no_hips).unwrap_err().contains("no shoulder or no hip"));
    }

    #[test]
    fn centroid_of_seen_clicks_matches_projection_new_when_all_are_seen() {
        let frames: Vec<Points2> =
            (0..3).map(|n| std::array::from_fn(|j| [j as f64 * 3.3 + n as f64, 7.0 - j as f64])).collect();
        let all = vec![[true; JOINT_COUNT]; 3];
        assert_eq!(
            projection(Camera::Orthographic, None, &frames, &all),
            Projection::new(Camera::Orthographic, None, &frames)
        );
        let mut some = all.clone();
        some[1] = [false; JOINT_COUNT];
        let mut holes = frames.clone();
        holes[1] = [[f64::NAN; 2]; JOINT_COUNT];
        let two = [frames[0], frames[2]];
        assert_eq!(
            projection(Camera::Orthographic, None, &holes, &some),
            Projection::new(Camera::Orthographic, None, &two)
        );
        let sized = projection(Camera::Orthographic, Some([640.0, 480.0]), &holes, &some);
        assert_eq!(sized.principal, [320.0, 240.0]);
    }
}
