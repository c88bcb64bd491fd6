//! Per-frame joint kinematics (smoothed position, velocity, acceleration) and joint angles.

pub use crate::angles::{Angle, ANGLE_COUNT};
use crate::savgol::{SavGol, SavGolError};
use pointlight_maths::vec3::norm;
use pointlight_skeleton::{Joint, Point3, Sequence, JOINT_COUNT};

/// Smoothed kinematics of every joint, frame-major contiguous buffers `[frame * 12 + joint]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematics {
    /// Frames per second of the sequence.
    pub fps: f64,
    /// The Savitzky–Golay filter every series went through.
    pub filter: SavGol,
    /// Frames analysed.
    pub frames: usize,
    /// Savitzky–Golay smoothed positions (m).
    pub positions: Vec<Point3>,
    /// m/s.
    pub velocities: Vec<Point3>,
    /// m/s².
    pub accelerations: Vec<Point3>,
    /// |velocity|, m/s.
    pub speeds: Vec<f64>,
    /// Joint and trunk angles in degrees ([`crate::angles`]), `[frame * ANGLE_COUNT + angle]`, from
    /// the smoothed positions.
    pub angles: Vec<f64>,
}

impl Kinematics {
    /// Smooths the sequence's joints and differentiates them with `filter`; the angles follow from the smoothed positions.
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
            angles.extend(crate::angles::pose_angles(frame));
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

    /// Speed of `joint` in `frame`, m/s.
    pub fn speed(&self, frame: usize, joint: Joint) -> f64 {
        self.speeds[frame * JOINT_COUNT + joint.index()]
    }

    /// Speed of `joint` in every frame, m/s.
    pub fn speed_series(&self, joint: Joint) -> Vec<f64> {
        (0..self.frames).map(|f| self.speed(f, joint)).collect()
    }

    /// `angle` in `frame`, degrees.
    pub fn angle(&self, frame: usize, angle: Angle) -> f64 {
        self.angles[frame * ANGLE_COUNT + angle.index()]
    }

    /// `angle` in every frame, degrees.
    pub fn angle_series(&self, angle: Angle) -> Vec<f64> {
        (0..self.frames).map(|f| self.angle(f, angle)).collect()
    }

    /// The frames whose filter window is centred on them: at the first and last `window / 2`
    /// frames the fit has neighbours on one side only and extrapolates, so a peak there can be
    /// the filter's rather than the motion's. Never empty (a clip is at least a window long).
    pub fn interior(&self) -> std::ops::Range<usize> {
        let edge = self.filter.window / 2;
        edge..self.frames - edge
    }

    /// Time of `frame` from the first, seconds.
    pub fn time(&self, frame: usize) -> f64 {
        frame as f64 / self.fps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_maths::vec3::sub;
    use pointlight_skeleton::Pose;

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
            let cos = pointlight_maths::vec3::dot(a, to_centre) / (norm(a) * norm(to_centre));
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
