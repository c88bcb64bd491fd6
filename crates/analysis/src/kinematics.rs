//! Per-frame joint kinematics (smoothed position, velocity, acceleration) and flexion angles.

use crate::savgol::{SavGol, SavGolError};
use pointlight_skeleton::vec3::{norm, sub};
use pointlight_skeleton::{Joint, Point3, Sequence, JOINT_COUNT};

/// The flexion angles reported: 0° with the limb straight, growing as it bends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Angle {
    LeftElbow,
    RightElbow,
    LeftKnee,
    RightKnee,
}

pub const ANGLE_COUNT: usize = 4;

impl Angle {
    pub const ALL: [Angle; ANGLE_COUNT] = [Angle::LeftElbow, Angle::RightElbow, Angle::LeftKnee, Angle::RightKnee];

    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        ["left_elbow_flexion", "right_elbow_flexion", "left_knee_flexion", "right_knee_flexion"][self.index()]
    }

    /// Proximal joint, the hinge joint, distal joint.
    pub fn joints(self) -> [Joint; 3] {
        use Joint::*;
        match self {
            Angle::LeftElbow => [LeftShoulder, LeftElbow, LeftWrist],
            Angle::RightElbow => [RightShoulder, RightElbow, RightWrist],
            Angle::LeftKnee => [LeftHip, LeftKnee, LeftAnkle],
            Angle::RightKnee => [RightHip, RightKnee, RightAnkle],
        }
    }
}

/// Smoothed kinematics of every joint, frame-major contiguous buffers `[frame * 12 + joint]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematics {
    pub fps: f64,
    pub filter: SavGol,
    pub frames: usize,
    /// Savitzky–Golay smoothed positions (m).
    pub positions: Vec<Point3>,
    /// m/s.
    pub velocities: Vec<Point3>,
    /// m/s².
    pub accelerations: Vec<Point3>,
    /// |velocity|, m/s.
    pub speeds: Vec<f64>,
    /// Flexion angles in degrees, `[frame * ANGLE_COUNT + angle]`, from the smoothed positions.
    pub angles: Vec<f64>,
}

impl Kinematics {
    pub fn compute(sequence: &Sequence, filter: SavGol) -> Result<Kinematics, SavGolError> {
        let n = sequence.frames.len();
        if n < filter.window {
            return Err(SavGolError::TooShort { frames: n, window: filter.window });
        }
        let stride = JOINT_COUNT * 3;
        let raw: Vec<f64> = sequence.frames.iter().flat_map(|p| p.points.iter().flatten().copied()).collect();
        let mut derived = [vec![0.0; raw.len()], vec![0.0; raw.len()], vec![0.0; raw.len()]];
        for (derivative, out) in derived.iter_mut().enumerate() {
            let kernel = filter.kernel(derivative);
            let scale = sequence.fps.powi(derivative as i32);
            for channel in 0..stride {
                kernel.apply_strided(&raw, out, n, stride, channel, scale);
            }
        }
        let [smooth, velocity, acceleration] =
            derived.map(|buffer| buffer.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect::<Vec<Point3>>());
        let speeds = velocity.iter().map(|v| norm(*v)).collect();
        let mut angles = Vec::with_capacity(n * ANGLE_COUNT);
        for frame in smooth.chunks_exact(JOINT_COUNT) {
            for angle in Angle::ALL {
                let [a, b, c] = angle.joints().map(|j| frame[j.index()]);
                angles.push(flexion_degrees(sub(b, a), sub(c, b)));
            }
        }
        Ok(Kinematics {
            fps: sequence.fps,
            filter,
            frames: n,
            positions: smooth,
            velocities: velocity,
            accelerations: acceleration,
            speeds,
            angles,
        })
    }

    pub fn speed(&self, frame: usize, joint: Joint) -> f64 {
        self.speeds[frame * JOINT_COUNT + joint.index()]
    }

    pub fn speed_series(&self, joint: Joint) -> Vec<f64> {
        (0..self.frames).map(|f| self.speed(f, joint)).collect()
    }

    pub fn angle(&self, frame: usize, angle: Angle) -> f64 {
        self.angles[frame * ANGLE_COUNT + angle.index()]
    }

    pub fn angle_series(&self, angle: Angle) -> Vec<f64> {
        (0..self.frames).map(|f| self.angle(f, angle)).collect()
    }

    pub fn time(&self, frame: usize) -> f64 {
        frame as f64 / self.fps
    }
}

/// The angle between the proximal and the distal segment directions, in degrees: 0 when the
/// limb is straight. atan2 of |cross| and dot stays accurate near 0° and 180°, unlike acos.
pub fn flexion_degrees(upper: Point3, lower: Point3) -> f64 {
    let cross = pointlight_skeleton::vec3::cross(upper, lower);
    let dot = pointlight_skeleton::vec3::dot(upper, lower);
    norm(cross).atan2(dot).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_skeleton::Pose;

    #[test]
    fn flexion_of_known_bends() {
        assert!(flexion_degrees([0.0, -1.0, 0.0], [0.0, -2.0, 0.0]).abs() < 1e-12);
        assert!((flexion_degrees([0.0, -1.0, 0.0], [0.0, 0.0, 3.0]) - 90.0).abs() < 1e-12);
        assert!((flexion_degrees([1.0, 0.0, 0.0], [1.0, 1.0, 0.0]) - 45.0).abs() < 1e-12);
    }

    /// Uniform circular motion of the right wrist: speed ωr, acceleration ω²r towards the centre.
    #[test]
    fn circular_wrist_motion_has_closed_form_derivatives() {
        let (fps, omega, radius, centre) = (60.0, 3.0, 0.4, [0.2, 1.3, 0.1]);
        let frames = (0..120)
            .map(|i| {
                let t = i as f64 / fps;
                let mut points = [[0.0; 3]; JOINT_COUNT];
                for (j, p) in points.iter_mut().enumerate() {
                    *p = [j as f64 * 0.1, 1.0, 0.0];
                }
                points[Joint::RightWrist.index()] =
                    [centre[0] + radius * (omega * t).cos(), centre[1] + radius * (omega * t).sin(), centre[2]];
                Pose::new(points)
            })
            .collect();
        let k = Kinematics::compute(&Sequence { fps, frames }, SavGol::new(9, 4).unwrap()).unwrap();
        for f in 0..k.frames {
            let i = f * JOINT_COUNT + Joint::RightWrist.index();
            assert!(
                (k.speeds[i] - omega * radius).abs() < 2e-3 * omega * radius,
                "speed at frame {f}: {}",
                k.speeds[i]
            );
            let a = k.accelerations[i];
            assert!(
                (norm(a) - omega * omega * radius).abs() < 2e-2 * omega * omega * radius,
                "|a| at frame {f}: {}",
                norm(a)
            );
            let to_centre = sub(centre, k.positions[i]);
            let cos = pointlight_skeleton::vec3::dot(a, to_centre) / (norm(a) * norm(to_centre));
            assert!(cos > 0.9999, "acceleration points to the centre at frame {f}: cos {cos}");
            assert!(k.speeds[f * JOINT_COUNT + Joint::LeftWrist.index()] < 1e-12, "still joints stay still");
        }
    }

    #[test]
    fn too_short_sequences_are_rejected() {
        let seq = Sequence { fps: 30.0, frames: vec![Pose::new([[0.0; 3]; JOINT_COUNT]); 4] };
        assert_eq!(
            Kinematics::compute(&seq, SavGol::new(5, 2).unwrap()),
            Err(SavGolError::TooShort { frames: 4, window: 5 })
        );
    }
}
