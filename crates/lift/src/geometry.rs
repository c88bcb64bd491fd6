//! The 2048 candidate poses of one frame, stored factored: each joint's position for every
//! combination of the signs on its chain to the root (at most 16 per joint).
//!
//! Camera frame: x right, y up, z towards the camera (right-handed). Pixels: u right, v down.
//! Every joint lies on its pixel's camera ray, at its segment's length from its parent: a
//! ray–sphere intersection with two solutions, sign +1 taking the one nearer the camera. When the
//! ray misses the sphere (the image segment is longer than the bone allows) the point is clamped to
//! the sphere's point nearest the ray, so the segment keeps its length (it lies in the image plane
//! under orthographic projection), and the segment is counted as clamped.
//! - Orthographic (default): rays are parallel, through (x, y) = ((u − u0)/s, −(v − v0)/s); the
//!   intersection reduces to Δz = ±sqrt(L² − (d/s)²). The mid-hip sits at z = 0.
//! - Pinhole (`focal` in pixels): rays through the camera centre; the mid-hip is placed on the ray of
//!   the hips' image midpoint at depth f/s, where the body's image size matches its bone lengths.
//! - The torso ends are midpoints, not clicks: the mid-shoulder is put on the ray of the shoulders'
//!   image midpoint. A left–right pair (hips around the mid-hip, shoulders around the mid-shoulder) is
//!   solved on both joints' rays at half the length from the midpoint, then re-centred so the
//!   midpoint and the length are exact (in orthographic both rays are met exactly).
//!
//! Stored poses are root-relative (mid-hip at the origin); [`FrameCandidates::camera_pose`] gives
//! camera coordinates translated along z so that the mid-hip has z = 0.

use crate::pattern::{lower_key, upper_key, FixedSigns, SignPattern, LOWER_COUNT, UPPER_COUNT};
use crate::BoneLengths;
use pointlight_maths::vec3::{add, dot, scale, sub};
use pointlight_skeleton::{Joint, Point3, Pose, Segment, JOINT_COUNT};

pub use pointlight_skeleton::pose2d::Points2;

/// How image points map to camera rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Camera {
    /// Scaled orthographic projection.
    Orthographic,
    /// Pinhole projection.
    Pinhole {
        /// Focal length, pixels.
        focal: f64,
    },
}

/// A camera and its principal point (pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// How the points were projected.
    pub camera: Camera,
    /// Image point of the camera's axis, pixels.
    pub principal: [f64; 2],
}

impl Projection {
    /// Principal point at the image centre when the size is known, else at the centroid of all clicks.
    pub fn new(camera: Camera, image_size: Option<[f64; 2]>, frames: &[Points2]) -> Projection {
        let principal = match image_size {
            Some([w, h]) => [w / 2.0, h / 2.0],
            None => {
                let n = (frames.len() * JOINT_COUNT).max(1) as f64;
                let sum = frames.iter().flatten().fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
                [sum[0] / n, sum[1] / n]
            }
        };
        Projection { camera, principal }
    }

    /// The camera ray of an image point at scale `scale` (pixels per metre): origin and direction.
    /// Directions have z = −1, so a larger ray parameter is farther from the camera.
    fn ray(&self, p: [f64; 2], scale: f64) -> Ray {
        let (x, y) = (p[0] - self.principal[0], -(p[1] - self.principal[1]));
        match self.camera {
            Camera::Orthographic => Ray { origin: [x / scale, y / scale, 0.0], dir: [0.0, 0.0, -1.0] },
            Camera::Pinhole { focal } => Ray { origin: [0.0; 3], dir: [x / focal, y / focal, -1.0] },
        }
    }

    /// Where the mid-hip goes: on its ray at z = 0 (orthographic) or at depth f/s (pinhole).
    fn root(&self, p: [f64; 2], scale: f64) -> Point3 {
        let ray = self.ray(p, scale);
        match self.camera {
            Camera::Orthographic => ray.origin,
            Camera::Pinhole { focal } => ray.at(focal / scale),
        }
    }
}

#[derive(Clone, Copy)]
struct Ray {
    origin: Point3,
    dir: Point3,
}

impl Ray {
    fn at(&self, t: f64) -> Point3 {
        add(self.origin, scale(self.dir, t))
    }

    /// The point on the ray at distance `radius` from `centre`: nearer the camera for `sign` +1.
    /// Returns the sphere's point nearest the ray and `true` (clamped) when the ray misses it: every
    /// output segment keeps its length.
    /// With `spread` > 0, the radius is uncertain by that share of it: the point's distance along
    /// the ray from the closest approach is the expected chord half-length, and it is then moved onto
    /// the sphere from its centre (off its click by a fraction of the spread).
    fn meet_sphere(&self, centre: Point3, radius: f64, sign: i8, spread: f64) -> (Point3, bool) {
        let oc = sub(self.origin, centre);
        let a = dot(self.dir, self.dir);
        let half_b = dot(self.dir, oc);
        let disc = half_b * half_b - a * (dot(oc, oc) - radius * radius);
        let sigma = spread * radius;
        if sigma > 0.0 {
            let t0 = -half_b / a;
            let closest = sub(self.at(t0), centre);
            let h = dot(closest, closest).sqrt();
            let chord = expected_half_chord(radius, h, sigma);
            let p = add(closest, scale(self.dir, -f64::from(sign) * chord / a.sqrt()));
            let n = dot(p, p).sqrt();
            return (add(centre, scale(p, radius / n)), disc < 0.0);
        }
        if disc < 0.0 {
            let out = sub(self.at(-half_b / a), centre);
            return (add(centre, scale(out, radius / dot(out, out).sqrt())), true);
        }
        let t = (-half_b - f64::from(sign) * disc.sqrt()) / a;
        (self.at(t), false)
    }
}

/// E[sqrt(max(0, r² − H²))] for H ~ N(h, σ²), by five-point Gauss–Hermite quadrature: the
/// expected half-chord of a sphere whose distance from the ray is uncertain. Unlike
/// sqrt(r² − h²), it is not steep where the ray grazes the sphere; five nodes are cheap enough for
/// every candidate and only rough at that kink (the tests bound the error).
pub fn expected_half_chord(r: f64, h: f64, sigma: f64) -> f64 {
    const NODES: [(f64, f64); 5] = [
        (0.0, 0.533_333_333_333_333_3),
        (1.355_626_179_974_266, 0.222_075_922_005_612_6),
        (-1.355_626_179_974_266, 0.222_075_922_005_612_6),
        (2.856_970_013_872_806, 0.011_257_411_327_720_69),
        (-2.856_970_013_872_806, 0.011_257_411_327_720_69),
    ];
    NODES.iter().map(|(x, w)| w * (r * r - (h + sigma * x).powi(2)).max(0.0).sqrt()).sum()
}

/// Every joint's root-relative position for each sign combination on its chain.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameCandidates {
    /// Camera coordinates of the mid-hip.
    root: Point3,
    /// Upper joints ([`crate::pattern::UPPER_JOINTS`] order) by [`upper_key`]; unused rows stay zero.
    pub(crate) upper: [[Point3; 16]; 6],
    /// Lower joints ([`crate::pattern::LOWER_JOINTS`] order) by [`lower_key`].
    pub(crate) lower: [[Point3; 8]; 6],
    /// Clamped segments ending in each table entry; a pair's clamp is counted on its left joint,
    /// the torso's on `torso_clamped[torso bit]`.
    upper_clamped: [[u8; 16]; 6],
    lower_clamped: [[u8; 8]; 6],
    torso_clamped: [u8; 2],
}

impl FrameCandidates {
    /// Lifts one frame's clicks at `scale` pixels per metre.
    pub fn new(points: &Points2, projection: &Projection, scale: f64, lengths: &BoneLengths) -> FrameCandidates {
        FrameCandidates::with_spread(points, projection, scale, lengths, 0.0)
    }

    /// [`FrameCandidates::new`] for lengths known to within `spread` (a share of each length, 0 for
    /// exact lengths): each depth is the one expected under that uncertainty, and every segment
    /// keeps its length.
    pub fn with_spread(
        points: &Points2,
        projection: &Projection,
        scale: f64,
        lengths: &BoneLengths,
        spread: f64,
    ) -> FrameCandidates {
        use Joint::*;
        let ray = |j: Joint| projection.ray(points[j.index()], scale);
        let mid = |a: Joint, b: Joint| {
            let (pa, pb) = (points[a.index()], points[b.index()]);
            [(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0]
        };
        let root = projection.root(mid(LeftHip, RightHip), scale);
        let rel = |p: Point3| sub(p, root);
        let mut c = FrameCandidates {
            root,
            upper: [[[0.0; 3]; 16]; 6],
            lower: [[[0.0; 3]; 8]; 6],
            upper_clamped: [[0; 16]; 6],
            lower_clamped: [[0; 8]; 6],
            torso_clamped: [0; 2],
        };
        let sign = |bits: usize, bit: usize| if bits >> bit & 1 == 1 { -1 } else { 1 };
        let shoulder_ray = projection.ray(mid(LeftShoulder, RightShoulder), scale);

        // Each joint is placed once per value of its own chain key (4 shoulder, 8 elbow, 16 wrist
        // keys; 2 hip, 4 knee, 8 ankle keys), from its parent's entry for the key's lower bits.
        // Upper keys: bit 0 torso, bit 1 shoulders, bit 2 upper arm, bit 3 forearm.
        let shoulder_pairs: [(Point3, Point3, bool, bool); 4] = std::array::from_fn(|key| {
            let (mid_shoulder, torso_clamp) =
                shoulder_ray.meet_sphere(root, lengths.get(Segment::Torso), sign(key, 0), spread);
            let (left, right, pair_clamp) = place_pair(
                mid_shoulder,
                ray(LeftShoulder),
                ray(RightShoulder),
                lengths.get(Segment::Shoulders),
                sign(key, 1),
                spread,
            );
            (left, right, pair_clamp, torso_clamp)
        });
        for (key, &(left, right, pair_clamp, torso_clamp)) in shoulder_pairs.iter().enumerate() {
            (c.upper[0][key], c.upper[1][key]) = (rel(left), rel(right));
            c.upper_clamped[0][key] = u8::from(pair_clamp);
            c.torso_clamped[key & 1] = u8::from(torso_clamp);
        }
        let shoulders = [shoulder_pairs.map(|p| p.0), shoulder_pairs.map(|p| p.1)];
        let arms = [
            (Segment::LeftUpperArm, Segment::LeftForearm, LeftElbow, LeftWrist),
            (Segment::RightUpperArm, Segment::RightForearm, RightElbow, RightWrist),
        ];
        let (elbows, wrists) = c.upper.split_at_mut(4);
        let (elbows_clamped, wrists_clamped) = c.upper_clamped.split_at_mut(4);
        for (side, &(upper_arm, forearm, elbow, wrist)) in arms.iter().enumerate() {
            place_limb(
                &shoulders[side],
                [ray(elbow), ray(wrist)],
                [lengths.get(upper_arm), lengths.get(forearm)],
                rel,
                spread,
                (&mut elbows[2 + side], &mut elbows_clamped[2 + side]),
                (&mut wrists[side], &mut wrists_clamped[side]),
            );
        }
        // Lower keys: bit 0 hips, bit 1 thigh, bit 2 shin.
        let hip_pairs: [(Point3, Point3, bool); 2] = std::array::from_fn(|key| {
            place_pair(root, ray(LeftHip), ray(RightHip), lengths.get(Segment::Hips), sign(key, 0), spread)
        });
        for (key, &(left, right, pair_clamp)) in hip_pairs.iter().enumerate() {
            (c.lower[0][key], c.lower[1][key]) = (rel(left), rel(right));
            c.lower_clamped[0][key] = u8::from(pair_clamp);
        }
        let hips = [hip_pairs.map(|p| p.0), hip_pairs.map(|p| p.1)];
        let legs = [
            (Segment::LeftThigh, Segment::LeftShin, LeftKnee, LeftAnkle),
            (Segment::RightThigh, Segment::RightShin, RightKnee, RightAnkle),
        ];
        let (knees, ankles) = c.lower.split_at_mut(4);
        let (knees_clamped, ankles_clamped) = c.lower_clamped.split_at_mut(4);
        for (side, &(thigh, shin, knee, ankle)) in legs.iter().enumerate() {
            place_limb(
                &hips[side],
                [ray(knee), ray(ankle)],
                [lengths.get(thigh), lengths.get(shin)],
                rel,
                spread,
                (&mut knees[2 + side], &mut knees_clamped[2 + side]),
                (&mut ankles[side], &mut ankles_clamped[side]),
            );
        }
        c
    }

    /// Root-relative upper joint `j` (in [`crate::pattern::UPPER_JOINTS`] order) under upper configuration `u`.
    #[inline]
    pub(crate) fn upper_joint(&self, j: usize, u: usize) -> Point3 {
        self.upper[j][upper_key(j, u)]
    }

    /// Root-relative lower joint `j` under lower configuration `l`.
    #[inline]
    pub(crate) fn lower_joint(&self, j: usize, l: usize) -> Point3 {
        self.lower[j][lower_key(j, l)]
    }

    /// The root-relative pose (mid-hip at the origin) of a configuration.
    pub fn pose(&self, config: SignPattern) -> Pose {
        let mut pose = Pose::new([[0.0; 3]; JOINT_COUNT]);
        self.fill_pose(config, &mut pose);
        pose
    }

    /// [`FrameCandidates::pose`] written into `pose` in place: the per-frame scoring fills 136
    /// poses, and returning each by value cost a 288-byte copy that stalled on its fresh stores.
    #[inline]
    pub(crate) fn fill_pose(&self, config: SignPattern, pose: &mut Pose) {
        debug_assert!(config.upper < UPPER_COUNT && config.lower < LOWER_COUNT);
        for j in 0..6 {
            pose.points[crate::pattern::UPPER_JOINTS[j].index()] = self.upper_joint(j, config.upper);
            pose.points[crate::pattern::LOWER_JOINTS[j].index()] = self.lower_joint(j, config.lower);
        }
    }

    /// Camera coordinates (metres) shifted along z so that the mid-hip has z = 0.
    pub fn camera_pose(&self, config: SignPattern) -> Pose {
        let mut pose = self.pose(config);
        for p in &mut pose.points {
            p[0] += self.root[0];
            p[1] += self.root[1];
        }
        pose
    }

    /// Gives both signs of each segment `fixed` holds the positions of its fixed sign, so that
    /// every search over the candidates (one frame's, the programme's, the steady pass) keeps
    /// it, whatever the prior or the travel would choose; [`FixedSigns::apply`] then names the
    /// configuration found by its fixed bits.
    pub fn fix_signs(&mut self, fixed: FixedSigns) {
        for u in 0..UPPER_COUNT {
            let to = fixed.apply(SignPattern { upper: u, lower: 0 }).upper;
            for j in 0..6 {
                let (from, into) = (upper_key(j, to), upper_key(j, u));
                self.upper[j][into] = self.upper[j][from];
                self.upper_clamped[j][into] = self.upper_clamped[j][from];
            }
            self.torso_clamped[u & 1] = self.torso_clamped[to & 1];
        }
        for l in 0..LOWER_COUNT {
            let to = fixed.apply(SignPattern { upper: 0, lower: l }).lower;
            for j in 0..6 {
                let (from, into) = (lower_key(j, to), lower_key(j, l));
                self.lower[j][into] = self.lower[j][from];
                self.lower_clamped[j][into] = self.lower_clamped[j][from];
            }
        }
    }

    /// How many of the configuration's segments had to be clamped (image longer than the bone).
    pub fn clamped(&self, config: SignPattern) -> usize {
        let (u, l) = (config.upper, config.lower);
        let upper: usize = (0..6).map(|j| usize::from(self.upper_clamped[j][upper_key(j, u)])).sum();
        let lower: usize = (0..6).map(|j| usize::from(self.lower_clamped[j][lower_key(j, l)])).sum();
        upper + lower + usize::from(self.torso_clamped[u & 1])
    }
}

/// One limb's chain for every chain key, the arms' and legs' alike: with `n` keys of the base
/// joint (shoulder, hip), the middle joint (elbow, knee) for each of `2n` keys from the base's entry
/// for the key's lower bits, its own sign in bit log2(n), then the end joint (wrist, ankle) for
/// each of `4n` keys from the middle joint's, its sign in the next bit. Positions are written
/// through `rel`, with whether each was clamped.
fn place_limb(
    base: &[Point3],
    rays: [Ray; 2],
    lengths: [f64; 2],
    rel: impl Fn(Point3) -> Point3,
    spread: f64,
    middle_out: (&mut [Point3], &mut [u8]),
    end_out: (&mut [Point3], &mut [u8]),
) {
    let n = base.len();
    let bit = n.trailing_zeros() as usize;
    let sign = |key: usize, bit: usize| if key >> bit & 1 == 1 { -1 } else { 1 };
    let mut middle = [[0.0; 3]; 8];
    for key in 0..2 * n {
        let (m, clamp) = rays[0].meet_sphere(base[key % n], lengths[0], sign(key, bit), spread);
        middle[key] = m;
        (middle_out.0[key], middle_out.1[key]) = (rel(m), u8::from(clamp));
    }
    for key in 0..4 * n {
        let (e, clamp) = rays[1].meet_sphere(middle[key % (2 * n)], lengths[1], sign(key, bit + 1), spread);
        (end_out.0[key], end_out.1[key]) = (rel(e), u8::from(clamp));
    }
}

/// A left–right pair around its midpoint `centre`: sign +1 puts the right joint nearer the camera.
fn place_pair(
    centre: Point3,
    left_ray: Ray,
    right_ray: Ray,
    length: f64,
    sign: i8,
    spread: f64,
) -> (Point3, Point3, bool) {
    let (left, left_clamp) = left_ray.meet_sphere(centre, length / 2.0, -sign, spread);
    let (right, right_clamp) = right_ray.meet_sphere(centre, length / 2.0, sign, spread);
    let half = scale(sub(right, left), 0.5);
    let n = dot(half, half).sqrt();
    let half = if n > 0.0 { scale(half, length / 2.0 / n) } else { half };
    (sub(centre, half), add(centre, half), left_clamp || right_clamp)
}
