//! Synthetic cameras that turn world poses (metres, y up) into clicks (pixels, u right, v down).
//!
//! The camera frame is the one `reconstruct` writes: x right, y up, z towards the camera
//! (right-handed). World to camera is `R = Rz(roll) · Rx(pitch) · Ry(yaw)`: a positive pitch
//! is a camera above the subject looking down (the head comes closer than the feet).

use pointlight_maths::mat3::{apply, from_euler_zxy, Mat3};
use pointlight_skeleton::pose2d::Points2;
use pointlight_skeleton::{Point3, Pose};
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// Image size of every synthetic view, in pixels (the pinhole's principal point is its centre).
pub const IMAGE_SIZE: [f64; 2] = [1920.0, 1080.0];
/// Pitch range (degrees) of the random cameras, and the roll's half-range.
pub const PITCH_DEG: (f64, f64) = (-10.0, 30.0);
/// Half-range of the roll, degrees.
pub const ROLL_DEG: f64 = 5.0;
/// Orthographic scale range, pixels per metre.
pub const ORTHO_SCALE: (f64, f64) = (200.0, 500.0);
/// Pinhole: focal length (pixels) and distance range (metres) from the clip's mean mid-hip.
pub const FOCAL_PX: f64 = 1000.0;
/// Distance range, metres.
pub const DISTANCE_M: (f64, f64) = (3.0, 6.0);
/// Pinhole cameras are redrawn until every frame's mid-hip is at least this far in front.
const MIN_DEPTH_M: f64 = 1.5;

/// One frame of clicks: the 12 joints in canonical order, pixels (pose2d's points).
pub type Clicks = Points2;

/// How a synthetic camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// u = u0 + scale · x, v = v0 − scale · y, with x, y relative to `centre` (a world point).
    Orthographic {
        /// Pixels per metre.
        scale: f64,
        /// World point at the image centre.
        centre: Point3,
    },
    /// A camera at `position` (world); u = u0 + f · x / (−z), v = v0 − f · y / (−z).
    Pinhole {
        /// Focal length, pixels.
        focal: f64,
        /// Camera centre, world coordinates.
        position: Point3,
    },
}

/// A synthetic camera: its orientation and projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyntheticCamera {
    /// World to camera rotation.
    pub rotation: Mat3,
    /// How it projects camera coordinates to pixels.
    pub projection: Projection,
}

impl SyntheticCamera {
    /// A world point in camera coordinates.
    pub fn to_camera(&self, p: Point3) -> Point3 {
        let origin = match self.projection {
            Projection::Orthographic { centre, .. } => centre,
            Projection::Pinhole { position, .. } => position,
        };
        apply(&self.rotation, [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]])
    }

    /// The pose in the camera frame, mid-hip at the origin: what a perfect reconstruction returns.
    pub fn truth(&self, pose: &Pose) -> Pose {
        Pose::new(pose.points.map(|p| self.to_camera(p))).root_relative()
    }

    /// Pixels per metre at the pose's mid-hip: the scale a perfect estimator would find.
    pub fn scale_at(&self, pose: &Pose) -> f64 {
        match self.projection {
            Projection::Orthographic { scale, .. } => scale,
            Projection::Pinhole { focal, .. } => focal / -self.to_camera(pose.mid_hip())[2],
        }
    }

    /// Noise-free clicks of a world pose.
    pub fn project(&self, pose: &Pose) -> Clicks {
        let (u0, v0) = (IMAGE_SIZE[0] / 2.0, IMAGE_SIZE[1] / 2.0);
        pose.points.map(|p| {
            let [x, y, z] = self.to_camera(p);
            let s = match self.projection {
                Projection::Orthographic { scale, .. } => scale,
                Projection::Pinhole { focal, .. } => focal / -z,
            };
            [u0 + s * x, v0 - s * y]
        })
    }

    /// Any yaw, pitch and roll from the ranges above, a random scale, centred on the clip's mean mid-hip.
    pub fn random_orthographic(rng: &mut impl Rng, clip: &[Pose]) -> SyntheticCamera {
        let rotation = random_rotation(rng);
        let scale = rng.gen_range(ORTHO_SCALE.0..ORTHO_SCALE.1);
        SyntheticCamera { rotation, projection: Projection::Orthographic { scale, centre: mean_mid_hip(clip) } }
    }

    /// A fixed pinhole camera 3–6 m from the clip's mean mid-hip, aimed at it, kept still while the
    /// subject moves; redrawn (then pushed back) until the whole clip stays well in front of it.
    pub fn random_pinhole(rng: &mut impl Rng, clip: &[Pose]) -> SyntheticCamera {
        let target = mean_mid_hip(clip);
        let mut attempt: u32 = 0;
        loop {
            let rotation = random_rotation(rng);
            let distance = rng.gen_range(DISTANCE_M.0..DISTANCE_M.1) + 0.5 * attempt.saturating_sub(20) as f64;
            // The optical axis (camera −z) in world coordinates is −(third row of R).
            let back = rotation[2];
            let position =
                [target[0] + distance * back[0], target[1] + distance * back[1], target[2] + distance * back[2]];
            let camera = SyntheticCamera { rotation, projection: Projection::Pinhole { focal: FOCAL_PX, position } };
            if clip.iter().all(|pose| -camera.to_camera(pose.mid_hip())[2] >= MIN_DEPTH_M) {
                return camera;
            }
            attempt += 1;
        }
    }
}

/// Adds independent Gaussian noise of `sigma` pixels to every coordinate.
pub fn add_noise(clicks: &mut Clicks, sigma: f64, rng: &mut impl Rng) {
    if sigma == 0.0 {
        return;
    }
    let normal = Normal::new(0.0, sigma).expect("noise sigma is finite and non-negative");
    for p in clicks.iter_mut() {
        p[0] += normal.sample(rng);
        p[1] += normal.sample(rng);
    }
}

/// `Rz(roll) · Rx(pitch) · Ry(yaw)`, angles in radians.
pub fn rotation_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64) -> Mat3 {
    from_euler_zxy([roll, pitch, yaw])
}

fn random_rotation(rng: &mut impl Rng) -> Mat3 {
    let yaw = rng.gen_range(0.0..std::f64::consts::TAU);
    let pitch = rng.gen_range(PITCH_DEG.0..PITCH_DEG.1).to_radians();
    let roll = rng.gen_range(-ROLL_DEG..ROLL_DEG).to_radians();
    rotation_yaw_pitch_roll(yaw, pitch, roll)
}

fn mean_mid_hip(clip: &[Pose]) -> Point3 {
    let mut c = [0.0; 3];
    for pose in clip {
        let m = pose.mid_hip();
        for k in 0..3 {
            c[k] += m[k] / clip.len() as f64;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_skeleton::{Joint, JOINT_COUNT};
    use rand::SeedableRng;

    fn standing() -> Pose {
        let mut points = [[0.0; 3]; JOINT_COUNT];
        for joint in Joint::ALL {
            let side = if joint.index() % 2 == 0 { -1.0 } else { 1.0 };
            let height = [1.45, 1.45, 1.2, 1.2, 0.95, 0.95, 0.95, 0.95, 0.5, 0.5, 0.08, 0.08][joint.index()];
            let width = if joint.is_upper() { 0.2 } else { 0.1 };
            points[joint.index()] = [side * width + 2.0, height, -1.0];
        }
        Pose::new(points)
    }

    #[test]
    fn rotation_is_proper_and_pitch_brings_the_head_closer() {
        let r = rotation_yaw_pitch_roll(0.7, 0.3, -0.05);
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        assert!((det - 1.0).abs() < 1e-12);
        let camera = SyntheticCamera {
            rotation: rotation_yaw_pitch_roll(0.0, 20f64.to_radians(), 0.0),
            projection: Projection::Orthographic { scale: 300.0, centre: [0.0; 3] },
        };
        assert!(camera.to_camera([0.0, 1.0, 0.0])[2] > 0.0, "looking down: up points towards the camera");
    }

    #[test]
    fn orthographic_clicks_are_scaled_camera_coordinates() {
        let pose = standing();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let camera = SyntheticCamera::random_orthographic(&mut rng, &[pose]);
        let Projection::Orthographic { scale, .. } = camera.projection else { panic!("orthographic expected") };
        let clicks = camera.project(&pose);
        let truth = camera.truth(&pose);
        // Image offsets between joints equal scale × camera-frame offsets (v flipped).
        for j in 1..JOINT_COUNT {
            let du = clicks[j][0] - clicks[0][0];
            let dv = clicks[j][1] - clicks[0][1];
            assert!((du - scale * (truth.points[j][0] - truth.points[0][0])).abs() < 1e-9);
            assert!((dv + scale * (truth.points[j][1] - truth.points[0][1])).abs() < 1e-9);
        }
        assert!(truth.mid_hip().iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn pinhole_camera_aims_at_the_subject_from_the_stated_distance() {
        let pose = standing();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let camera = SyntheticCamera::random_pinhole(&mut rng, &[pose]);
        let c = camera.to_camera(pose.mid_hip());
        assert!(c[0].abs() < 1e-9 && c[1].abs() < 1e-9, "the mid-hip is on the optical axis");
        assert!((DISTANCE_M.0..DISTANCE_M.1).contains(&-c[2]));
        let clicks = camera.project(&pose);
        assert!((camera.scale_at(&pose) - FOCAL_PX / -c[2]).abs() < 1e-12);
        // Perspective: a point's click is f · x / depth.
        let p = camera.to_camera(pose.joint(Joint::LeftWrist));
        assert!((clicks[Joint::LeftWrist.index()][0] - (IMAGE_SIZE[0] / 2.0 + FOCAL_PX * p[0] / -p[2])).abs() < 1e-9);
    }

    #[test]
    fn noise_has_the_requested_spread_and_is_seeded() {
        let mut a = [[0.0; 2]; JOINT_COUNT];
        let mut b = a;
        let mut sum_sq = 0.0;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..2000 {
            let mut c = [[0.0; 2]; JOINT_COUNT];
            add_noise(&mut c, 2.0, &mut rng);
            sum_sq += c.iter().flatten().map(|v| v * v).sum::<f64>();
        }
        let sd = (sum_sq / (2000.0 * 24.0)).sqrt();
        assert!((sd - 2.0).abs() < 0.05, "sample sd {sd}");
        add_noise(&mut a, 5.0, &mut rand_chacha::ChaCha8Rng::seed_from_u64(9));
        add_noise(&mut b, 5.0, &mut rand_chacha::ChaCha8Rng::seed_from_u64(9));
        assert_eq!(a, b);
    }
}
