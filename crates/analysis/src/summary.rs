//! Peaks, means and ranges: the numbers a summary table shows.

use crate::kinematics::{Angle, Kinematics};
use pointlight_skeleton::Joint;
use serde::Serialize;

/// One joint's speed over the clip.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointSpeed {
    /// The joint's name.
    pub joint: &'static str,
    /// The highest speed away from the filter's edge frames ([`Kinematics::interior`]).
    pub peak_speed_m_s: f64,
    /// Index of the peak in the analysed frames, and its time from the first frame.
    pub peak_index: usize,
    /// Time of the peak, seconds.
    pub peak_time_s: f64,
    /// Mean speed over the frames, m/s.
    pub mean_speed_m_s: f64,
}

/// One angle's range over the clip, degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RangeOfMotion {
    /// The angle's name ([`crate::angles::Angle::name`]).
    pub angle: &'static str,
    /// Smallest value.
    pub min_deg: f64,
    /// Largest value.
    pub max_deg: f64,
    /// `max_deg − min_deg`.
    pub range_deg: f64,
    /// Mean over the frames.
    pub mean_deg: f64,
}

/// Per-joint speeds and per-angle ranges of a clip.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Every joint, in canonical order.
    pub joints: Vec<JointSpeed>,
    /// Every angle, in [`crate::angles::Angle::ALL`] order.
    pub angles: Vec<RangeOfMotion>,
}

/// Peak and mean speeds of every joint and the range of every angle.
pub fn summarize(kinematics: &Kinematics) -> Summary {
    let joints = Joint::ALL
        .iter()
        .map(|&joint| {
            let speeds = kinematics.speed_series(joint);
            let (peak_index, peak) = kinematics
                .interior()
                .map(|i| (i, speeds[i]))
                .fold((0, f64::NEG_INFINITY), |best, (i, v)| if v > best.1 { (i, v) } else { best });
            JointSpeed {
                joint: joint.name(),
                peak_speed_m_s: peak,
                peak_index,
                peak_time_s: kinematics.time(peak_index),
                mean_speed_m_s: mean(&speeds),
            }
        })
        .collect();
    let angles = Angle::ALL
        .iter()
        .map(|&angle| {
            let values = kinematics.angle_series(angle);
            let min = values.iter().copied().fold(f64::INFINITY, f64::min);
            let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            RangeOfMotion {
                angle: angle.name(),
                min_deg: min,
                max_deg: max,
                range_deg: max - min,
                mean_deg: mean(&values),
            }
        })
        .collect();
    Summary { joints, angles }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}
