//! The ranges that the quantities shared by the file formats must lie in.
//!
//! A number can be finite and still absurd: an fps of 5e-324 gives a BVH `Frame Time: inf`, a
//! pixel of 1e308 overflows the first sum. Readers refuse anything outside these ranges (exit 2,
//! naming the file, frame and field), and the command-line flags of the same quantities parse
//! with them, so a value a reader refuses cannot come in through a flag either.

use std::fmt;

/// A closed range of accepted values, with the unit its messages print.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// Unit printed after values in messages ("" for none).
    pub unit: &'static str,
}

/// Image coordinates (pose2d `u`, `v`), pixels from the image's corner.
pub const PIXELS: Bounds = Bounds { min: -1e6, max: 1e6, unit: "px" };

/// Image width and height (pose2d `image_size`, a detector's image sizes), pixels.
pub const IMAGE_SIZE: Bounds = Bounds { min: 1.0, max: 1e5, unit: "px" };

/// Detector confidences (pose2d's third number, annotate's detected points, `--min-confidence`).
pub const CONFIDENCE: Bounds = Bounds { min: 0.0, max: 1.0, unit: "" };

/// Lengths a segment may have (bone-length files, a model's mean body): a baby's hips to far
/// beyond any adult's thigh. Below, the scale (image length over segment length) runs away;
/// above, the body is no person's.
pub const BONE_LENGTH: Bounds = Bounds { min: 0.001, max: 10.0, unit: "m" };

/// Standing heights that a person's `--height` may take, and a model's mean body: a small child
/// to the tallest adults.
pub const HEIGHT: Bounds = Bounds { min: 0.5, max: 2.5, unit: "m" };

/// Share of standing height covered by ankle-to-hip-joint plus hip-joint-to-shoulder-joint.
///
/// Anthropometric tables (Drillis & Contini, as tabulated by Winter, *Biomechanics and Motor
/// Control of Human Movement*) put the hip joint at 0.530 H, the ankle at 0.039 H and the
/// shoulder joint at 0.818 H: shin + thigh = 0.491 H and torso = 0.288 H, together 0.779 H.
/// The rest (ankle to floor, shoulder to crown) is not observed by the stick figure.
const LEG_AND_TORSO_SHARE_OF_HEIGHT: f64 = 0.779;

/// Standing height implied by 11 segment lengths in [`crate::Segment`] order: (mean leg + torso)
/// over the share of standing height they cover.
pub fn implied_height(lengths: &[f64; crate::SEGMENT_COUNT]) -> f64 {
    use crate::Segment::*;
    let get = |s: crate::Segment| lengths[s.index()];
    let leg = 0.5 * (get(LeftThigh) + get(LeftShin) + get(RightThigh) + get(RightShin));
    (leg + get(Torso)) / LEG_AND_TORSO_SHARE_OF_HEIGHT
}

/// Frame rates (pose2d and pose3d `fps`, a BVH frame time's inverse, `--fps`).
pub const FPS: Bounds = Bounds { min: 0.1, max: 1e4, unit: "fps" };

/// Frames of a video or a clip (annotate's `frame_count`): 9 hours at 30 fps. Every frame of a
/// session costs an entry in the page's frame strip and in each view of it.
pub const FRAME_COUNT: Bounds = Bounds { min: 1.0, max: 1e6, unit: "frames" };

/// Positions in metres (pose3d points, mocap joints once in metres).
pub const METRES: Bounds = Bounds { min: -1e4, max: 1e4, unit: "m" };

impl Bounds {
    /// False for NaN.
    pub fn contains(&self, value: f64) -> bool {
        self.min <= value && value <= self.max
    }

    /// `value`, or a message that the caller prefixes with the field's name:
    /// "must be 0.1 to 10000 fps, got 5e-324".
    pub fn check(&self, value: f64) -> Result<f64, String> {
        if self.contains(value) {
            Ok(value)
        } else {
            // Debug keeps 1e308 short, where Display would print all 309 digits.
            Err(format!("must be {self}, got {value:?}"))
        }
    }

    /// Every value of a group named in turn (`["u", "v"]`, `["x", "y", "z"]`), or a message for the
    /// first outside the range that the caller prefixes: "v must be within ±1000000 px, got 1e300".
    pub fn check_each(&self, names: &[&str], values: impl IntoIterator<Item = f64>) -> Result<(), String> {
        for (name, value) in names.iter().zip(values) {
            self.check(value).map_err(|m| format!("{name} {m}"))?;
        }
        Ok(())
    }

    /// Parses a flag's value (clap prints the flag's name before the message).
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let value: f64 = text.trim().parse().map_err(|_| format!("{text:?} is not a number"))?;
        self.check(value)
    }
}

impl fmt::Display for Bounds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
        if self.min == -self.max {
            write!(f, "within ±{}{unit}", self.max)
        } else {
            write!(f, "{} to {}{unit}", self.min, self.max)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_refuse_the_absurd_and_say_what_they_take() {
        assert_eq!(FPS.check(30.0), Ok(30.0));
        assert_eq!(FPS.check(5e-324).unwrap_err(), "must be 0.1 to 10000 fps, got 5e-324");
        assert_eq!(PIXELS.check(1e308).unwrap_err(), "must be within ±1000000 px, got 1e308");
        assert_eq!(
            PIXELS.check_each(&["u", "v"], [3.0, 1e300]).unwrap_err(),
            "v must be within ±1000000 px, got 1e300"
        );
        assert!(PIXELS.check_each(&["u", "v"], [3.0, -4.0]).is_ok());
        for bad in [f64::NAN, f64::INFINITY, -1e4 - 1.0] {
            assert!(METRES.check(bad).is_err(), "{bad}");
        }
        assert_eq!(IMAGE_SIZE.parse(" 1920 "), Ok(1920.0));
        assert_eq!(IMAGE_SIZE.parse("wide").unwrap_err(), "\"wide\" is not a number");
        assert!(IMAGE_SIZE.parse("0").is_err() && IMAGE_SIZE.parse("1e308").is_err());
    }
}
