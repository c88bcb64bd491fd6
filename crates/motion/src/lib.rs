//! Placing a reconstructed clip in the scene: which foot is on the ground, where the floor is,
//! the root's path along the camera's axis, and planted feet that do not slide.
//!
//! `reconstruct` recovers each frame's pose about the mid-hip and only the image-plane part of
//! the mid-hip's travel. [`place`] adds the rest, in the camera's frame (x right, y up, z towards
//! the camera): contacts from each ankle's height and speed ([`contacts`]), the floor through the
//! planted ankles ([`floor`]), the root's depth from the planted feet and, through a pinhole, the
//! scale ([`path`]), in a few rounds (each round's contacts are found on the last round's path);
//! then each planted ankle is held at its contact's place, both leg bones kept at their lengths
//! ([`legs`]).
#![warn(missing_docs)]

pub mod banded;
pub mod contacts;
pub mod floor;
pub mod legs;
pub mod path;

pub use contacts::ContactRules;
pub use floor::Floor;
pub use path::PathNoise;

use pointlight_maths::vec3::{add, dot, lerp, norm, normalized, reject, scale, sub};
use pointlight_skeleton::{Joint, Point3, Pose, Segment};

/// Rounds of contacts, then path, then floor.
pub const ROUNDS: usize = 3;

/// Shortest clip whose contacts can be told, seconds.
pub const MIN_CLIP_S: f64 = 0.5;

/// A camera whose axis is within this angle (degrees) of the body's up looks too straight down
/// (or up) for the floor to say anything about depth.
pub const STEEPEST_VIEW_DEG: f64 = 25.0;

/// Frames before and after a contact over which a foot eases onto its planted place.
pub const EASE_FRAMES: usize = 3;

/// A clip to place: each frame's pose in the camera's frame, its mid-hip at z = 0 (as
/// `reconstruct` writes it), and through a pinhole each frame's root depth from the scale.
#[derive(Clone, Copy, Debug)]
pub struct Clip<'a> {
    /// The poses, metres.
    pub poses: &'a [Pose],
    /// Frames per second.
    pub fps: f64,
    /// Each frame's mid-hip depth along z (negative: in front of the camera), when known.
    pub root_depth: Option<&'a [f64]>,
}

/// How the root's path along the camera's axis was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathSource {
    /// From the planted feet (orthographic: the image says nothing of depth).
    Feet,
    /// From the scale's depth and the planted feet.
    ScaleAndFeet,
}

impl PathSource {
    /// As pose3d's `root_path` says it.
    pub fn name(self) -> &'static str {
        match self {
            PathSource::Feet => "feet",
            PathSource::ScaleAndFeet => "scale and feet",
        }
    }
}

/// What placing decides.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// When a foot is on the ground.
    pub contacts: ContactRules,
    /// The path's least squares.
    pub noise: PathNoise,
    /// Whether planted ankles are held on the floor (else only the root moves).
    pub lock_feet: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options { contacts: ContactRules::default(), noise: PathNoise::default(), lock_feet: true }
    }
}

/// A placed clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    /// The poses in the camera's frame with the root's path: orthographic depths relative to the
    /// first frame's root, a pinhole's absolute.
    pub poses: Vec<Pose>,
    /// Each frame's `[left, right]` ankle on the ground.
    pub contacts: Vec<[bool; 2]>,
    /// The floor, in the camera's frame.
    pub floor: Floor,
    /// How the path along the camera's axis was found.
    pub path: PathSource,
}

impl Placed {
    /// The camera's pitch (degrees, positive looking down) and roll relative to the floor.
    pub fn camera_pitch_roll_degrees(&self) -> (f64, f64) {
        let up = self.floor.up;
        (up[2].clamp(-1.0, 1.0).asin().to_degrees(), (-up[0]).atan2(up[1]).to_degrees())
    }
}

/// Why a clip cannot be placed; the caller keeps it unplaced and says why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlaceError {
    /// Too few frames to tell steps.
    #[error("the clip is {frames} frames ({seconds:.2} s) long: contacts need at least {MIN_CLIP_S} s")]
    TooShort {
        /// Frames in the clip.
        frames: usize,
        /// Its length.
        seconds: f64,
    },
    /// No frame has a foot low and still.
    #[error("no foot is ever on the ground (low and still): the clip is too still or too airborne to find a floor")]
    NoContacts,
    /// The camera looks along the body's up (as the mean trunk gives it).
    #[error(
        "the body's mean trunk lies {0:.0}° from the camera's axis (a camera looking down on a standing body, or a \
         body lying along the line of sight): there is no floor to find"
    )]
    Overhead(f64),
    /// The trunk has no mean direction (it cancels out), or the path cannot be solved.
    #[error("{0}")]
    Degenerate(&'static str),
}

/// Each frame's poses with the root's path, contacts and floor, and (with `lock_feet`) the
/// planted feet held.
pub fn place(clip: &Clip, options: &Options) -> Result<Placed, PlaceError> {
    let n = clip.poses.len();
    let seconds = n as f64 / clip.fps;
    if seconds < MIN_CLIP_S || n < 5 {
        return Err(PlaceError::TooShort { frames: n, seconds });
    }
    let up0 = mean_trunk(clip.poses).ok_or(PlaceError::Degenerate("the trunk has no mean direction"))?;
    let off_axis = up0[2].abs().clamp(0.0, 1.0).acos().to_degrees();
    if off_axis < STEEPEST_VIEW_DEG {
        return Err(PlaceError::Overhead(off_axis));
    }
    let measured = clip.root_depth;
    let mut depths: Vec<f64> = measured.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    let mut floor: Option<Floor> = None;
    let mut contacts = Vec::new();
    for _ in 0..ROUNDS {
        let world = at_depths(clip, &depths, 0.0);
        let (heights, speeds): (Vec<[f64; 2]>, _) = match floor {
            // First round: heights about the root (its depth is not known yet), image-plane speeds.
            None => {
                let rel: Vec<[f64; 2]> =
                    clip.poses.iter().map(|p| ankles(p).map(|a| dot(up0, sub(a, p.mid_hip())))).collect();
                let level = low_level(&rel);
                let heights = rel.iter().map(|h| h.map(|v| v - level)).collect();
                let flat: Vec<Pose> = world.iter().map(|p| Pose::new(p.points.map(|q| [q[0], q[1], 0.0]))).collect();
                (heights, ankle_speeds(&flat, up0, clip.fps))
            }
            Some(floor) => (
                world.iter().map(|p| ankles(p).map(|a| floor.height_of(a))).collect(),
                ankle_speeds(&world, floor.up, clip.fps),
            ),
        };
        contacts = contacts::detect(&heights, &speeds, clip.fps, &options.contacts);
        if contacts.iter().all(|c| !c[0] && !c[1]) {
            return Err(PlaceError::NoContacts);
        }
        let ankle_z: Vec<[f64; 2]> = clip.poses.iter().map(|p| ankles(p).map(|a| a[2])).collect();
        let terms = depth_terms(clip, &contacts, floor.as_ref(), &options.noise);
        let mut steps = path::planted_steps(&ankle_z, &contacts, clip.fps, &options.noise);
        let up = floor.map_or(up0, |f| f.up);
        let roots: Vec<Point3> = world.iter().map(Pose::mid_hip).collect();
        let facings: Vec<Point3> = world.iter().map(|p| facing(p, up)).collect();
        for (all, heading) in steps.iter_mut().zip(path::facing_steps(&roots, &facings, up, clip.fps, &options.noise)) {
            all.extend(heading);
        }
        depths = path::root_depths(&steps, &terms, clip.fps, &options.noise)
            .ok_or(PlaceError::Degenerate("the root's path cannot be solved"))?;
        let world = at_depths(clip, &depths, 0.0);
        let planted: Vec<Point3> = world
            .iter()
            .zip(&contacts)
            .flat_map(|(p, c)| ankles(p).into_iter().zip(c).filter(|(_, c)| **c).map(|(a, _)| a))
            .collect();
        floor = floor::fit(&planted, up0);
    }
    let floor = floor.ok_or(PlaceError::NoContacts)?;
    // Orthographic depth is relative: the first frame's root at depth 0, the floor moved with it.
    let offset = if measured.is_some() { 0.0 } else { depths[0] };
    let floor = Floor { up: floor.up, height: floor.height - offset * floor.up[2] };
    let mut poses = at_depths(clip, &depths, offset);
    if options.lock_feet {
        lock_feet(&mut poses, &contacts);
    }
    let path = if measured.is_some() { PathSource::ScaleAndFeet } else { PathSource::Feet };
    Ok(Placed { poses, contacts, floor, path })
}

/// The clip's poses with each mid-hip at its depth less `offset`: moved along z (orthographic),
/// or through a pinhole along the mid-hip's ray from the depth its pose was made at.
fn at_depths(clip: &Clip, depths: &[f64], offset: f64) -> Vec<Pose> {
    (0..clip.poses.len())
        .map(|t| {
            let (pose, z) = (&clip.poses[t], depths[t]);
            let k = clip.root_depth.map_or(0.0, |made_at| z / made_at[t] - 1.0);
            let root = pose.mid_hip();
            Pose::new(pose.points.map(|p| [p[0] + root[0] * k, p[1] + root[1] * k, p[2] + z - offset]))
        })
        .collect()
}

/// Each frame's direct terms on its root depth: through a pinhole the scale's depth, and once a
/// floor is known each planted ankle on it (its height along the floor's normal is linear in the
/// root's depth, with slope the normal's z: nothing when the camera looks level).
fn depth_terms(clip: &Clip, contacts: &[[bool; 2]], floor: Option<&Floor>, noise: &PathNoise) -> Vec<Vec<(f64, f64)>> {
    (0..clip.poses.len())
        .map(|t| {
            let mut terms = Vec::new();
            if let Some(m) = clip.root_depth {
                terms.push((m[t], 1.0 / (noise.depth_share * m[t]).powi(2)));
            }
            if let Some(floor) = floor.filter(|f| f.up[2].abs() > 1e-3) {
                let slope = floor.up[2];
                for (a, planted) in ankles(&clip.poses[t]).into_iter().zip(contacts[t]) {
                    if planted {
                        // up · (a + z ẑ) = height  ⇒  z = (height − up · a) / up_z.
                        terms.push(((floor.height - dot(floor.up, a)) / slope, (slope / noise.ankle_height).powi(2)));
                    }
                }
            }
            terms
        })
        .collect()
}

/// The level of the lower ankle in the lowest tenth of the frames: a first floor, before contacts.
fn low_level(heights: &[[f64; 2]]) -> f64 {
    let mut lows: Vec<f64> = heights.iter().map(|h| h[0].min(h[1])).collect();
    lows.sort_by(f64::total_cmp);
    lows.get(lows.len() / 10).copied().unwrap_or(0.0)
}

/// The contacts of poses already in the scene, `up` the floor's normal: the floor first at the
/// low ankles' level (the lower ankle's in the lowest tenth of the frames), then at the mean level of the contacts found there.
pub fn contacts_in_scene(poses: &[Pose], up: Point3, fps: f64, rules: &ContactRules) -> Vec<[bool; 2]> {
    let speeds = ankle_speeds(poses, up, fps);
    let levels: Vec<[f64; 2]> = poses.iter().map(|p| ankles(p).map(|a| dot(up, a))).collect();
    let above = |level: f64| -> Vec<[f64; 2]> { levels.iter().map(|h| h.map(|v| v - level)).collect() };
    let first = contacts::detect(&above(low_level(&levels)), &speeds, fps, rules);
    let planted: Vec<f64> =
        levels.iter().zip(&first).flat_map(|(h, c)| [0, 1].into_iter().filter(|f| c[*f]).map(|f| h[f])).collect();
    if planted.is_empty() {
        return first;
    }
    contacts::detect(&above(planted.iter().sum::<f64>() / planted.len() as f64), &speeds, fps, rules)
}

/// The way `pose` faces along the floor of normal `up`: (left hip − right hip) × up, unit
/// (zero for hips along `up`).
pub fn facing(pose: &Pose, up: Point3) -> Point3 {
    let f = pointlight_maths::vec3::cross(sub(pose.joint(Joint::LeftHip), pose.joint(Joint::RightHip)), up);
    normalized(reject(f, up)).unwrap_or([0.0; 3])
}

/// The `[left, right]` ankles of a pose.
pub fn ankles(pose: &Pose) -> [Point3; 2] {
    [pose.joint(Joint::LeftAnkle), pose.joint(Joint::RightAnkle)]
}

/// The clip's mean trunk direction (mid-hip to mid-shoulder, unit per frame): the first guess
/// at up.
pub fn mean_trunk(poses: &[Pose]) -> Option<Point3> {
    let sum = poses.iter().filter_map(|p| normalized(p.segment_vector(Segment::Torso))).fold([0.0; 3], add);
    normalized(sum)
}

/// Each ankle's speed along the floor (its velocity less the part along `up`), central
/// differences, metres per second.
pub fn ankle_speeds(poses: &[Pose], up: Point3, fps: f64) -> Vec<[f64; 2]> {
    let n = poses.len();
    (0..n)
        .map(|t| {
            let (a, b) = (t.saturating_sub(1), (t + 1).min(n - 1));
            let dt = (b - a).max(1) as f64 / fps;
            let (pa, pb) = (ankles(&poses[a]), ankles(&poses[b]));
            [0, 1].map(|f| {
                let v = scale(sub(pb[f], pa[f]), 1.0 / dt);
                norm(reject(v, up))
            })
        })
        .collect()
}

/// Holds each contact's ankle at one place (its mean place in the contact), easing in and out
/// over [`EASE_FRAMES`]; knees move, every bone keeps its length. The place is not moved onto the
/// floor: an ankle rises as the heel comes off the ground, and holding it lower moves the leg
/// away from the truth (docs/eval-motion.md).
fn lock_feet(poses: &mut [Pose], contacts: &[[bool; 2]]) {
    let legs =
        [(Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle), (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle)];
    for (foot, &(hip, knee, ankle)) in legs.iter().enumerate() {
        let mut start = 0;
        while start < poses.len() {
            if !contacts[start][foot] {
                start += 1;
                continue;
            }
            let end = start + contacts[start..].iter().take_while(|c| c[foot]).count();
            let target = poses[start..end]
                .iter()
                .fold([0.0; 3], |s, p| add(s, scale(p.joint(ankle), 1.0 / (end - start) as f64)));
            let before = start.saturating_sub(EASE_FRAMES);
            let after = (end + EASE_FRAMES).min(poses.len());
            for (t, pose) in poses.iter_mut().enumerate().take(after).skip(before) {
                let weight = if t < start {
                    1.0 - (start - t) as f64 / (EASE_FRAMES + 1) as f64
                } else if t >= end {
                    1.0 - (t + 1 - end) as f64 / (EASE_FRAMES + 1) as f64
                } else {
                    1.0
                };
                let (h, k, a) = (pose.joint(hip), pose.joint(knee), pose.joint(ankle));
                let bones = (norm(sub(k, h)), norm(sub(a, k)));
                let (k2, a2) = legs::reach(h, k, lerp(a, target, weight), bones);
                pose.points[knee.index()] = k2;
                pose.points[ankle.index()] = a2;
            }
            start = end;
        }
    }
}
