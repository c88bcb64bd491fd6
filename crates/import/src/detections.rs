//! What every reader produces, and the shared steps after it: one person per frame (by index,
//! or the largest one tracked over frames), the confidence threshold, the pose2d document.

use crate::ImportError;
use pointlight_lift::pose2d::{Document, Frame, Point};
use pointlight_skeleton::JOINT_COUNT;
use std::cmp::Ordering;
use std::path::Path;

/// An axis-aligned box in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingBox {
    pub min: [f64; 2],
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

    pub fn area(&self) -> f64 {
        (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])
    }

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
    pub points: [Option<Point>; JOINT_COUNT],
    pub bbox: Option<BoundingBox>,
}

impl Detection {
    /// Our joints from a detector's keypoints: `source[j]` is the keypoint index of joint `j` in
    /// canonical order. Without a given box, the box spans every keypoint, not just our 12, so
    /// that the head counts in a person's size.
    pub fn from_keypoints(keypoints: &[Option<Point>], source: &[usize; JOINT_COUNT], bbox: Option<BoundingBox>) -> Detection {
        let bbox = bbox.or_else(|| BoundingBox::around(keypoints.iter().flatten().map(|p| p.uv)));
        Detection { points: source.map(|k| keypoints[k]), bbox }
    }
}

/// Everyone detected in one frame, in the detector's order.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectedFrame {
    pub frame: u64,
    pub people: Vec<Detection>,
}

/// A reader's output: frames in increasing order, and what the file says about the video.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Detections {
    pub frames: Vec<DetectedFrame>,
    pub image_size: Option<[f64; 2]>,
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

#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Joints below this confidence become missing; `None` = the format's default.
    pub min_confidence: Option<f64>,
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
    pub fn validate(&self) -> Result<(), ImportError> {
        if let Some(c) = self.min_confidence.filter(|c| !(0.0..=1.0).contains(c)) {
            return Err(ImportError::option(format!("the minimum confidence must be in [0, 1], got {c}")));
        }
        if let Some(fps) = self.fps.filter(|f| !(f.is_finite() && *f > 0.0)) {
            return Err(ImportError::option(format!("fps must be positive, got {fps}")));
        }
        if let Some([w, h]) = self.image_size.filter(|s| !s.iter().all(|v| v.is_finite() && *v > 0.0)) {
            return Err(ImportError::option(format!("the image size must be two positive numbers, got {w} {h}")));
        }
        Ok(())
    }
}

/// The document and what was lost on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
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
                    let boxed: Vec<(&Detection, BoundingBox)> = f.people.iter().filter_map(|d| Some((d, d.bbox?))).collect();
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
pub fn build(input: &Path, detections: Detections, options: &Options, default_min: f64) -> Result<Imported, ImportError> {
    options.validate()?;
    let err = |place: Option<String>, m: String| ImportError::in_file(input, place, m);
    if detections.frames.is_empty() {
        return Err(err(None, "no frames in the input".into()));
    }
    if let Some(w) = detections.frames.windows(2).find(|w| w[1].frame <= w[0].frame) {
        let m = format!("frame numbers must increase, but frame {} follows frame {}", w[1].frame, w[0].frame);
        return Err(err(Some(format!("frame {}", w[1].frame)), m));
    }
    let chosen = choose(&detections.frames, options.person);
    if chosen.iter().all(Option::is_none) {
        let most = detections.frames.iter().map(|f| f.people.len()).max().unwrap_or(0);
        return Err(err(
            None,
            match options.person {
                Person::Index(n) if most > 0 => format!("no frame has a person {n} (persons count from 0; at most {most} per frame)"),
                _ => "no person detected in any frame".into(),
            },
        ));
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
            Frame { frame: f.frame, points }
        })
        .collect();
    let empty_frames = chosen.iter().filter(|c| c.is_none()).count();
    let document = Document {
        image_size: options.image_size.or(detections.image_size),
        fps: options.fps.or(detections.fps),
        frames,
    };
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

/// A detector's confidence, which pose2d needs in [0, 1].
pub(crate) fn check_confidence(c: f64, what: &str) -> Result<f64, String> {
    if (0.0..=1.0).contains(&c) {
        Ok(c)
    } else {
        Err(format!("{what} must be in [0, 1], got {c}"))
    }
}
