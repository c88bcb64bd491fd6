//! Segment lengths in metres: from a lengths file, or from the prior's means scaled to a height.
//!
//! Lengths file: `{"version": 1, "lengths": {"torso": 0.52, "shoulders": 0.36, ...}}` with all
//! 11 segment names ([`Segment::name`]), each a number of metres within [`BONE_LENGTH`].

use crate::LiftError;
use pointlight_fileio::input::{read_text, Content};
use pointlight_skeleton::json::UniqueMap;
use pointlight_skeleton::InputErrorKind::{Syntax, Version};
use pointlight_skeleton::{Segment, SEGMENT_COUNT};
use std::path::Path;

/// The lengths-file format version this build reads.
const LENGTHS_VERSION: u32 = 1;

pub use pointlight_skeleton::ranges::{BONE_LENGTH, HEIGHT};

/// The 11 segment lengths in [`Segment`] order, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneLengths(pub [f64; SEGMENT_COUNT]);

impl BoneLengths {
    /// Checks that every length is within [`BONE_LENGTH`].
    pub fn new(lengths: [f64; SEGMENT_COUNT]) -> Result<BoneLengths, LiftError> {
        for seg in Segment::ALL {
            BONE_LENGTH
                .check(lengths[seg.index()])
                .map_err(|m| LiftError::value(format!("segment {}: the length {m}", seg.name())))?;
        }
        Ok(BoneLengths(lengths))
    }

    /// Length of `segment`, metres.
    pub fn get(&self, segment: Segment) -> f64 {
        self.0[segment.index()]
    }

    /// Standing height implied by these lengths: (mean leg + torso) over the share of standing height they cover.
    pub fn implied_height(&self) -> f64 {
        pointlight_skeleton::ranges::implied_height(&self.0)
    }

    /// The same proportions, scaled so that [`BoneLengths::implied_height`] is `height` metres.
    /// A height a person gives is held to [`HEIGHT`] where it comes in (the flag, the request);
    /// here any positive one scales, so that a height computed from lengths at that bound, a
    /// rounding below it, still does.
    pub fn scaled_to_height(&self, height: f64) -> Result<BoneLengths, LiftError> {
        if !(height.is_finite() && height > 0.0) {
            return Err(LiftError::parameter(format!(
                "the standing height must be a positive number of metres, got {height}"
            )));
        }
        let factor = height / self.implied_height();
        BoneLengths::new(self.0.map(|l| l * factor))
    }

    /// Parses a bone-lengths JSON document (`{"version", "lengths": {segment: metres}}`); `path` names it in errors.
    pub fn from_json_str(text: &str, path: &Path) -> Result<BoneLengths, LiftError> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            version: u32,
            lengths: UniqueMap<f64>,
        }
        let err = |kind, m: String| LiftError::new(kind, m).in_file(path, None);
        let raw: Raw = serde_json::from_str(text).map_err(|e| err(Syntax, pointlight_skeleton::json::placed(&e)))?;
        if raw.version != LENGTHS_VERSION {
            return Err(err(
                Version,
                format!("format version {} is not supported (this build reads version {LENGTHS_VERSION})", raw.version),
            ));
        }
        let UniqueMap(lengths) = raw.lengths;
        if let Some(name) = lengths.keys().find(|n| Segment::from_name(n).is_none()) {
            return Err(err(Syntax, format!("unknown segment name {name:?}")));
        }
        let mut out = [0.0; SEGMENT_COUNT];
        for seg in Segment::ALL {
            out[seg.index()] =
                *lengths.get(seg.name()).ok_or_else(|| err(Syntax, format!("segment {} is missing", seg.name())))?;
        }
        BoneLengths::new(out).map_err(|e| e.with_path(path))
    }

    /// Reads a bone-lengths JSON file ([`BoneLengths::from_json_str`]).
    pub fn read(path: &Path) -> Result<BoneLengths, LiftError> {
        let text = read_text(path, Content::Json).map_err(|e| LiftError::read(&e).in_file(path, None))?;
        BoneLengths::from_json_str(&text, path)
    }

    /// The lengths file, in the format [`BoneLengths::read`] accepts.
    pub fn to_json(&self) -> String {
        serde_json::json!({"version": LENGTHS_VERSION, "lengths": self.by_name()}).to_string()
    }

    /// The lengths as a JSON object from segment names to metres (the lengths file's `lengths`).
    pub fn by_name(&self) -> serde_json::Map<String, serde_json::Value> {
        Segment::ALL.iter().map(|s| (s.name().to_string(), self.get(*s).into())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> BoneLengths {
        BoneLengths::new([0.36, 0.30, 0.26, 0.30, 0.26, 0.22, 0.44, 0.42, 0.44, 0.42, 0.52]).unwrap()
    }

    #[test]
    fn height_model_matches_hand_computation_and_scales_linearly() {
        let b = sample();
        assert!((b.implied_height() - (0.86 + 0.52) / 0.779).abs() < 1e-12);
        let tall = b.scaled_to_height(1.9).unwrap();
        assert!((tall.implied_height() - 1.9).abs() < 1e-12);
        let ratio = tall.get(Segment::Torso) / b.get(Segment::Torso);
        for s in Segment::ALL {
            assert!((tall.get(s) / b.get(s) - ratio).abs() < 1e-12);
        }
        assert!(b.scaled_to_height(-1.0).is_err());
    }

    #[test]
    fn heights_outside_the_human_range_are_refused() {
        assert_eq!(HEIGHT.parse("1.8").unwrap(), 1.8);
        assert_eq!(HEIGHT.parse("0.5").unwrap(), 0.5);
        for bad in ["0.49", "2.6", "1e308", "NaN", "inf", "-1", "tall"] {
            assert!(HEIGHT.parse(bad).is_err(), "{bad}");
        }
        assert!(sample().scaled_to_height(1e308).is_err());
    }

    #[test]
    fn file_round_trips_and_bad_files_name_the_fault() {
        let b = sample();
        let p = Path::new("lengths.json");
        assert_eq!(BoneLengths::from_json_str(&b.to_json(), p).unwrap(), b);
        let text = b.to_json();
        use pointlight_skeleton::InputErrorKind::{Syntax, Value, Version};
        let cases = [
            (
                text.replace("\"torso\":0.52", "\"torso\":-0.52"),
                "torso: the length must be 0.001 to 10 m, got -0.52",
                Value,
            ),
            (
                text.replace("\"torso\":0.52", "\"torso\":1e-300"),
                "torso: the length must be 0.001 to 10 m, got 1e-300",
                Value,
            ),
            (
                text.replace("\"torso\":0.52", "\"torso\":1e308"),
                "torso: the length must be 0.001 to 10 m, got 1e308",
                Value,
            ),
            (text.replace(",\"torso\":0.52", ""), "segment torso is missing", Syntax),
            (text.replace("\"hips\"", "\"pelvis\""), "unknown segment name \"pelvis\"", Syntax),
            (text.replace("\"hips\"", "\"torso\""), "key \"torso\" is given twice", Syntax),
            (text.replace("\"version\":1", "\"version\":3"), "version 3", Version),
            (text[..text.len() - 5].to_string(), "EOF while parsing", Syntax),
        ];
        for (bad, needle, kind) in cases {
            let e = BoneLengths::from_json_str(&bad, p).unwrap_err();
            assert_eq!(e.kind(), kind, "{e}");
            let e = e.to_string();
            assert!(e.contains("lengths.json") && e.contains(needle), "{e} / {bad}");
        }
        assert_eq!(b.scaled_to_height(0.0).unwrap_err().kind(), pointlight_skeleton::InputErrorKind::Parameter);
    }
}
