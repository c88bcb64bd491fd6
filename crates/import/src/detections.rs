//! What every reader produces, and the shared steps after it: one person per frame (by index,
//! or the largest one tracked over frames), the confidence threshold, the pose2d document.

use crate::ImportError;
use pointlight_skeleton::pose2d::{Document, Frame, Point};
use pointlight_skeleton::ranges::{Bounds, FPS, IMAGE_SIZE};
use pointlight_skeleton::InputErrorKind::{Parameter, Value};
use pointlight_skeleton::JOINT_COUNT;
use std::cmp::Ordering;
use std::path::Path;

/// An axis-aligned box in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingBox {
    /// Smallest x and y, pixels.
    pub min: [f64; 2],
    /// Largest x and y, pixels.
    pub max: [f64; 2],
}

impl BoundingBox {
    /// The smallest box holding every point; `None` without points.
    pub fn around(points: impl IntoIterator<Item = [f64; 2]>) -> Option<BoundingBox> {
        points.into_iter().fold(None, |b: Option<BoundingBox>, p| {
            Some(match b {
                None => BoundingBox { min: p, max: p },
                Some(b) => BoundingBox {
                    min: [b.min[0].min(p[0]), b.min[1].min(p[1])],
                    max: [b.max[0].max(p[0]), b.max[1].max(p[1])],
                },
            })
        })
    }

    /// From COCO's `[x, y, width, height]`.
    pub fn from_xywh([x, y, w, h]: [f64; 4]) -> Option<BoundingBox> {
        (w >= 0.0 && h >= 0.0).then_some(BoundingBox { min: [x, y], max: [x + w, y + h] })
    }

    /// Area, square pixels.
    pub fn area(&self) -> f64 {
        (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])
    }

    /// Overlap of two boxes: intersection over union, in [0, 1].
    pub fn intersection_over_union(&self, other: &BoundingBox) -> f64 {
        let w = (self.max[0].min(other.max[0]) - self.min[0].max(other.min[0])).max(0.0);
        let h = (self.max[1].min(other.max[1]) - self.min[1].max(other.min[1])).max(0.0);
        let inter = w * h;
        let union = self.area() + other.area() - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }

    fn centre_distance(&self, other: &BoundingBox) -> f64 {
        let c = |b: &BoundingBox, k: usize| 0.5 * (b.min[k] + b.max[k]);
        (c(self, 0) - c(other, 0)).hypot(c(self, 1) - c(other, 1))
    }
}

/// One person in one image: our 12 joints (`None` where the detector reported nothing) and the
/// box around all its keypoints (or the detector's own box).
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// The person's 12 joints in canonical order; `None` where the detector gave none.
    pub points: [Option<Point>; JOINT_COUNT],
    /// The detector's box, else the box around the keypoints.
    pub bbox: Option<BoundingBox>,
}

impl Detection {
    /// Our joints from a detector's keypoints: `source[j]` is the keypoint index of joint `j` in
    /// canonical order (an index past the list is a missing joint). Without a given box, the box
    /// spans every keypoint, not just our 12, so that the head counts in a person's size.
    pub fn from_keypoints(
        keypoints: &[Option<Point>],
        source: &[usize; JOINT_COUNT],
        bbox: Option<BoundingBox>,
    ) -> Detection {
        let bbox = bbox.or_else(|| BoundingBox::around(keypoints.iter().flatten().map(|p| p.uv)));
        Detection { points: source.map(|k| keypoints.get(k).copied().flatten()), bbox }
    }
}

/// Everyone detected in one frame, in the detector's order.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectedFrame {
    /// Frame number.
    pub frame: u64,
    /// Everyone detected in the frame.
    pub people: Vec<Detection>,
}

/// A reader's output: frames in increasing order, and what the file says about the video.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Detections {
    /// Frames in file order.
    pub frames: Vec<DetectedFrame>,
    /// Image size in pixels, where the file says.
    pub image_size: Option<[f64; 2]>,
    /// Frame rate, where the file says.
    pub fps: Option<f64>,
}

/// Which detection of each frame becomes the annotated person.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Person {
    /// The N-th detection of every frame (0-based), in the detector's order.
    Index(usize),
    /// The person with the largest box in the first frame with anyone, then in each frame the
    /// detection overlapping the previous choice most (nearest box centre when none overlaps).
    Largest,
}

/// How detections become one person's pose2d document.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Joints below this confidence become missing; `None` = the format's default.
    pub min_confidence: Option<f64>,
    /// Which person to keep in each frame.
    pub person: Person,
    /// Overrides the file's frame rate.
    pub fps: Option<f64>,
    /// Overrides the file's image size (and scales MediaPipe's normalised coordinates).
    pub image_size: Option<[f64; 2]>,
}

impl Default for Options {
    fn default() -> Options {
        Options { min_confidence: None, person: Person::Largest, fps: None, image_size: None }
    }
}

impl Options {
    /// Refuses settings out of range, naming the flag.
    pub fn validate(&self) -> Result<(), ImportError> {
        if let Some(c) = self.min_confidence.filter(|c| !(0.0..=1.0).contains(c)) {
            return Err(ImportError::parameter(format!("the minimum confidence must be in [0, 1], got {c:?}")));
        }
        if let Some(fps) = self.fps {
            FPS.check(fps).map_err(|m| ImportError::parameter(format!("--fps {m}")))?;
        }
        for size in self.image_size.iter().flatten() {
            IMAGE_SIZE.check(*size).map_err(|m| ImportError::parameter(format!("--image-size {m}")))?;
        }
        Ok(())
    }
}

/// The document and what was lost on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    /// The pose2d document.
    pub document: Document,
    /// Frames where no person was chosen: written with 12 `null`s so that timing stays right.
    pub empty_frames: usize,
    /// Joints of the chosen people dropped by the confidence threshold.
    pub dropped_points: usize,
}

/// The index of the first largest key (ties keep the earlier detection).
fn first_max<K: Copy>(keys: impl Iterator<Item = K>, cmp: impl Fn(&K, &K) -> Ordering) -> Option<usize> {
    let mut best: Option<(usize, K)> = None;
    for (i, k) in keys.enumerate() {
        if best.as_ref().is_none_or(|(_, b)| cmp(&k, b) == Ordering::Greater) {
            best = Some((i, k));
        }
    }
    best.map(|(i, _)| i)
}

/// The chosen detection of each frame.
pub(crate) fn choose(frames: &[DetectedFrame], person: Person) -> Vec<Option<&Detection>> {
    match person {
        Person::Index(n) => frames.iter().map(|f| f.people.get(n)).collect(),
        Person::Largest => {
            let mut previous: Option<BoundingBox> = None;
            frames
                .iter()
                .map(|f| {
                    // Only detections with a box (at least one keypoint) can be chosen.
                    let boxed: Vec<(&Detection, BoundingBox)> =
                        f.people.iter().filter_map(|d| Some((d, d.bbox?))).collect();
                    let pick = match previous {
                        None => first_max(boxed.iter().map(|(_, b)| b.area()), |a, b| a.total_cmp(b)),
                        Some(prev) => first_max(
                            boxed.iter().map(|(_, b)| (b.intersection_over_union(&prev), -b.centre_distance(&prev))),
                            |a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)),
                        ),
                    };
                    pick.map(|i| {
                        previous = Some(boxed[i].1);
                        boxed[i].0
                    })
                })
                .collect()
        }
    }
}

/// Picks the people, applies the threshold and builds the document; `input` names the file in errors.
pub fn build(
    input: &Path,
    detections: Detections,
    options: &Options,
    default_min: f64,
) -> Result<Imported, ImportError> {
    options.validate()?;
    let err = |kind, place: Option<String>, m: String| ImportError::new(kind, m).at_place(input, place);
    if detections.frames.is_empty() {
        return Err(err(Value, None, "no frames in the input".into()));
    }
    if let Some(w) = detections.frames.windows(2).find(|w| w[1].frame <= w[0].frame) {
        let m = format!("frame numbers must increase, but frame {} follows frame {}", w[1].frame, w[0].frame);
        return Err(err(Value, Some(format!("frame {}", w[1].frame)), m));
    }
    let chosen = choose(&detections.frames, options.person);
    if chosen.iter().all(Option::is_none) {
        let most = detections.frames.iter().map(|f| f.people.len()).max().unwrap_or(0);
        let (kind, m) = match options.person {
            Person::Index(n) if most > 0 => {
                (Parameter, format!("no frame has a person {n} (persons count from 0; at most {most} per frame)"))
            }
            _ => (Value, "no person detected in any frame".into()),
        };
        return Err(err(kind, None, m));
    }
    let min = options.min_confidence.unwrap_or(default_min);
    let mut dropped_points = 0;
    let frames = detections
        .frames
        .iter()
        .zip(&chosen)
        .map(|(f, d)| {
            let points = d.map_or([None; JOINT_COUNT], |d| {
                d.points.map(|p| {
                    let kept = p.filter(|p| p.confidence.is_none_or(|c| c >= min));
                    dropped_points += usize::from(p.is_some() && kept.is_none());
                    kept
                })
            });
            Frame::new(f.frame, points)
        })
        .collect();
    let empty_frames = chosen.iter().filter(|c| c.is_none()).count();
    let document = Document {
        image_size: options.image_size.or(detections.image_size),
        fps: options.fps.or(detections.fps),
        frames,
    };
    // Pixels from normalised landmarks times the image size, or a detector's own, may be absurd.
    document.check().map_err(|e| err(e.kind(), e.frame.map(|f| format!("frame {f}")), e.message))?;
    Ok(Imported { document, empty_frames, dropped_points })
}

/// The integer at the end of `stem` ("video_000000000012" → 12).
fn trailing_number(stem: &str) -> Option<u64> {
    let digits = stem.len() - stem.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    stem[stem.len() - digits..].parse().ok()
}

/// Frame numbers for named images: when every name ends in a distinct integer, those integers in
/// their order; otherwise name order with the position as the frame number.
pub(crate) fn number_frames<T>(mut named: Vec<(String, T)>) -> Vec<(u64, T)> {
    let numbers: Option<Vec<u64>> = named.iter().map(|(n, _)| trailing_number(n)).collect();
    if let Some(numbers) = numbers {
        let mut sorted = numbers.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() == numbers.len() {
            let mut out: Vec<(u64, T)> = numbers.into_iter().zip(named.into_iter().map(|(_, t)| t)).collect();
            out.sort_by_key(|(n, _)| *n);
            return out;
        }
    }
    named.sort_by(|a, b| a.0.cmp(&b.0));
    named.into_iter().enumerate().map(|(i, (_, t))| (i as u64, t)).collect()
}

/// Normalised image coordinates (MediaPipe's: 0 to 1 across the image) a landmark may have: a
/// detector reports points a little outside the picture, not a thousand pictures away.
pub const NORMALISED: Bounds = Bounds { min: -1e3, max: 1e3, unit: "image widths or heights" };

/// A detector's keypoint with both coordinates within `range`: [`PIXELS`], pose2d's own, or
/// [`NORMALISED`]. Every keypoint is checked, used or not, since all of them make a person's box.
pub(crate) fn check_keypoint(uv: [f64; 2], range: Bounds, what: &str) -> Result<[f64; 2], String> {
    range.check_each(&["x", "y"], uv).map_err(|m| format!("{what}: {m}"))?;
    Ok(uv)
}

/// A detector's confidence, which pose2d needs in [0, 1].
pub(crate) fn check_confidence(c: f64, what: &str) -> Result<f64, String> {
    if (0.0..=1.0).contains(&c) {
        Ok(c)
    } else {
        Err(format!("{what} must be in [0, 1], got {c:?}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(min: [f64; 2], max: [f64; 2]) -> BoundingBox {
        BoundingBox { min, max }
    }

    #[test]
    fn boxes_overlap_as_in_closed_form() {
        let a = boxed([0.0, 0.0], [2.0, 2.0]);
        assert_eq!(a.area(), 4.0);
        assert_eq!(a.intersection_over_union(&boxed([1.0, 1.0], [3.0, 3.0])), 1.0 / 7.0);
        assert_eq!(a.intersection_over_union(&a), 1.0);
        assert_eq!(a.intersection_over_union(&boxed([2.0, 0.0], [3.0, 1.0])), 0.0);
        assert_eq!(a.intersection_over_union(&boxed([0.5, 0.5], [1.5, 1.5])), 0.25);
        assert_eq!(BoundingBox::around([[3.0, -1.0], [1.0, 4.0], [2.0, 0.0]]), Some(boxed([1.0, -1.0], [3.0, 4.0])));
        assert_eq!(BoundingBox::around([]), None);
        assert_eq!(BoundingBox::from_xywh([1.0, 2.0, 3.0, 4.0]), Some(boxed([1.0, 2.0], [4.0, 6.0])));
        assert_eq!(BoundingBox::from_xywh([1.0, 2.0, -3.0, 4.0]), None);
    }

    /// A person whose 12 joints all sit at the box centre and carry `tag` as confidence.
    fn person(tag: f64, centre: [f64; 2], size: [f64; 2]) -> Detection {
        let uv = centre;
        let bbox = boxed(
            [centre[0] - size[0] / 2.0, centre[1] - size[1] / 2.0],
            [centre[0] + size[0] / 2.0, centre[1] + size[1] / 2.0],
        );
        Detection { points: [Some(Point { uv, confidence: Some(tag) }); JOINT_COUNT], bbox: Some(bbox) }
    }

    fn tag(d: Option<&Detection>) -> Option<f64> {
        d.and_then(|d| d.points[0].unwrap().confidence)
    }

    #[test]
    fn the_largest_person_is_tracked_through_a_crossing_not_re_chosen() {
        // A (tag 0.9) walks right, B (tag 0.1) walks left and towards the camera: B starts smaller,
        // overlaps A around frame 5 and ends larger. The detector's order changes from frame to frame.
        let frames: Vec<DetectedFrame> = (0..11)
            .map(|t| {
                let t_f = t as f64;
                let a = person(0.9, [100.0 + 30.0 * t_f, 300.0], [100.0, 200.0]);
                let grow = 0.5 + 0.1 * t_f;
                let b = person(0.1, [400.0 - 30.0 * t_f, 300.0], [100.0 * grow, 200.0 * grow]);
                let people = if t % 3 == 0 { vec![b, a] } else { vec![a, b] };
                DetectedFrame { frame: t, people }
            })
            .collect();
        let area = |f: &DetectedFrame, tag_value: f64| {
            f.people.iter().find(|d| tag(Some(d)) == Some(tag_value)).unwrap().bbox.unwrap().area()
        };
        assert!(area(&frames[10], 0.1) > area(&frames[10], 0.9), "B must end larger, or the test proves nothing");
        let chosen = choose(&frames, Person::Largest);
        assert!(
            chosen.iter().all(|c| tag(*c) == Some(0.9)),
            "{:?}",
            chosen.iter().map(|c| tag(*c)).collect::<Vec<_>>()
        );
        // By index: whoever the detector lists first.
        let first = choose(&frames, Person::Index(0));
        assert_eq!(tag(first[0]), Some(0.1));
        assert_eq!(tag(first[1]), Some(0.9));
    }

    #[test]
    fn tracking_survives_an_empty_frame_and_prefers_the_nearest_box_without_overlap() {
        let frames = vec![
            DetectedFrame {
                frame: 0,
                people: vec![person(0.2, [0.0, 0.0], [10.0, 10.0]), person(0.8, [100.0, 0.0], [20.0, 20.0])],
            },
            DetectedFrame { frame: 1, people: vec![] },
            // Neither overlaps the last choice (at u = 100): the nearer centre wins, though smaller.
            DetectedFrame {
                frame: 2,
                people: vec![person(0.3, [20.0, 0.0], [30.0, 30.0]), person(0.7, [150.0, 0.0], [5.0, 5.0])],
            },
            // A detection without keypoints (no box) is never chosen.
            DetectedFrame { frame: 3, people: vec![Detection { points: [None; JOINT_COUNT], bbox: None }] },
        ];
        let chosen: Vec<Option<f64>> = choose(&frames, Person::Largest).into_iter().map(tag).collect();
        assert_eq!(chosen, [Some(0.8), None, Some(0.7), None]);
    }

    #[test]
    fn build_thresholds_counts_and_rejects() {
        let p = Path::new("in.json");
        let frames = vec![
            DetectedFrame { frame: 3, people: vec![person(0.05, [0.0, 0.0], [1.0, 1.0])] },
            DetectedFrame { frame: 5, people: vec![] },
            DetectedFrame { frame: 8, people: vec![person(0.5, [0.0, 0.0], [1.0, 1.0])] },
        ];
        let detections = Detections { frames, image_size: Some([10.0, 20.0]), fps: Some(25.0) };
        let options = Options { fps: Some(50.0), ..Options::default() };
        let out = build(p, detections.clone(), &options, 0.1).unwrap();
        assert_eq!(out.document.frames.iter().map(|f| f.frame).collect::<Vec<_>>(), [3, 5, 8]);
        assert_eq!((out.document.fps, out.document.image_size), (Some(50.0), Some([10.0, 20.0])));
        assert_eq!((out.empty_frames, out.dropped_points), (1, JOINT_COUNT));
        assert_eq!(out.document.frames[0].points, [None; JOINT_COUNT]);
        assert!(out.document.frames[2].complete().is_some());
        // The threshold is inclusive: a confidence equal to it is kept.
        let at =
            build(p, detections.clone(), &Options { min_confidence: Some(0.05), ..Options::default() }, 0.1).unwrap();
        assert_eq!(at.dropped_points, 0);

        let e =
            build(p, detections.clone(), &Options { person: Person::Index(2), ..Options::default() }, 0.0).unwrap_err();
        assert_eq!(e.to_string(), "in.json: no frame has a person 2 (persons count from 0; at most 1 per frame)");
        let mut backwards = detections.clone();
        backwards.frames[2].frame = 5;
        let e = build(p, backwards, &Options::default(), 0.0).unwrap_err();
        assert_eq!(e.to_string(), "in.json: frame 5: frame numbers must increase, but frame 5 follows frame 5");
        let nobody = Detections { frames: vec![DetectedFrame { frame: 0, people: vec![] }], ..Detections::default() };
        assert!(build(p, nobody, &Options::default(), 0.0)
            .unwrap_err()
            .to_string()
            .contains("no person detected in any frame"));
        assert!(build(p, Detections::default(), &Options::default(), 0.0)
            .unwrap_err()
            .to_string()
            .contains("no frames"));
        let bad = Options { min_confidence: Some(1.5), ..Options::default() };
        assert!(build(p, detections, &bad, 0.0).unwrap_err().to_string().contains("must be in [0, 1], got 1.5"));
    }

    #[test]
    fn frames_are_numbered_from_names_when_every_name_has_a_distinct_number() {
        let named = |names: &[&str]| names.iter().map(|n| (n.to_string(), n.to_string())).collect::<Vec<_>>();
        let numbered = |names: &[&str]| number_frames(named(names));
        let s = |v: &[(u64, String)]| v.iter().map(|(n, s)| format!("{n}:{s}")).collect::<Vec<_>>();
        assert_eq!(
            s(&numbered(&["video_000000000012", "video_000000000003"])),
            ["3:video_000000000003", "12:video_000000000012"]
        );
        // Unpadded numbers sort as numbers, not as text.
        assert_eq!(s(&numbered(&["f_10", "f_2"])), ["2:f_2", "10:f_10"]);
        // A name without a number, or a repeated number: name order, numbered by position.
        assert_eq!(s(&numbered(&["b_1", "a"])), ["0:a", "1:b_1"]);
        assert_eq!(s(&numbered(&["x_01", "y_1"])), ["0:x_01", "1:y_1"]);
    }
}
