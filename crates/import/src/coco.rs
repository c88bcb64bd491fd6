//! COCO keypoint JSON, 17 keypoints per person: 0 nose, 1-4 eyes and ears, 5 l_shoulder,
//! 6 r_shoulder, 7 l_elbow, 8 r_elbow, 9 l_wrist, 10 r_wrist, 11 l_hip, 12 r_hip, 13 l_knee,
//! 14 r_knee, 15 l_ankle, 16 r_ankle.
//!
//! Two layouts:
//! - a results list `[{"image_id", "category_id"?, "keypoints": [x, y, score] × 17, "bbox"?, "score"?}]`
//!   (detector output): the third value is a score in [0, 1], 0 meaning not found;
//! - a dataset file `{"images"?: [{"id", "width"?, "height"?, ...}], "annotations": [{"image_id",
//!   "keypoints": [x, y, v] × 17, "bbox"?, "iscrowd"?, ...}]}` (ground truth): v = 0 is not
//!   labelled (missing), v = 1 labelled but occluded (confidence 0.5), v = 2 visible (1.0).
//!
//! Entries of another category than 1 (person) and crowd annotations are skipped. Frames are the
//! images ordered by image id: integer ids are the frame numbers; string ids (file names) give
//! their trailing integer, or the position in name order when some have none; two ids that give
//! one name, or an image listed twice, are refused. With an images table every listed image is a
//! frame, with or without people, and its sizes (1 to 100,000 px) give `image_size`.

use crate::detections::{check_confidence, check_keypoint, number_frames};
use crate::json::{self, index, numbers};
use crate::{BoundingBox, DetectedFrame, Detection, Detections, ImportError};
use pointlight_fileio::input::Content;
use pointlight_skeleton::json::UniqueValue;
use pointlight_skeleton::pose2d::Point;
use pointlight_skeleton::ranges::{IMAGE_SIZE, PIXELS};
use pointlight_skeleton::InputErrorKind as Kind;
use pointlight_skeleton::JOINT_COUNT;
use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::value::RawValue;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

/// The COCO keypoint index of each of our joints, in canonical joint order.
pub const SOURCE_INDICES: [usize; JOINT_COUNT] = [5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];
/// Keypoints of a COCO person.
pub const KEYPOINT_COUNT: usize = 17;

/// Which meaning the third keypoint value has.
#[derive(Clone, Copy)]
enum Third {
    Score,
    Visibility,
}

/// An image id as a name: integers as their digits, strings as their file stem.
fn image_key(v: &Value) -> Result<String, String> {
    match v {
        Value::String(s) => Ok(Path::new(s).file_stem().map_or(s.clone(), |n| n.to_string_lossy().into_owned())),
        _ => index(v, "image_id").map(|n| n.to_string()),
    }
}

/// The image ids seen, by the name each gives ([`image_key`]): two ids giving one name (`a/12.jpg`
/// and `b/12.jpg`) would merge two images into one frame.
#[derive(Default)]
struct ImageIds(HashMap<String, String>);

impl ImageIds {
    /// The name of `id`, refused when another id gave it already.
    fn key(&mut self, id: &Value) -> Result<String, ImportError> {
        let key = image_key(id).map_err(ImportError::syntax)?;
        let written = id.as_str().map_or_else(|| id.to_string(), str::to_string);
        match self.0.get(&key) {
            Some(other) if *other != written => {
                let m =
                    format!("the image ids {other:?} and {written:?} both name image {key}: one would hide the other");
                Err(ImportError::value(m))
            }
            Some(_) => Ok(key),
            None => {
                self.0.insert(key.clone(), written);
                Ok(key)
            }
        }
    }
}

/// One entry (a result or an annotation) as a detection; `Ok(None)` for skipped entries.
fn detection(entry: &Value, third: Third) -> Result<Option<Detection>, ImportError> {
    let category =
        entry.get("category_id").map(|c| index(c, "category_id")).transpose().map_err(ImportError::syntax)?;
    let crowd = entry.get("iscrowd").is_some_and(|c| c.as_u64() == Some(1) || c.as_bool() == Some(true));
    if category.is_some_and(|c| c != 1) || crowd {
        return Ok(None);
    }
    let keypoints = entry.get("keypoints").ok_or_else(|| ImportError::syntax("no keypoints"))?;
    let values = numbers(keypoints, "keypoints").map_err(ImportError::syntax)?;
    if values.len() != 3 * KEYPOINT_COUNT {
        return Err(ImportError::syntax(format!(
            "keypoints has {} numbers, expected {} (x, y, v for 17 keypoints)",
            values.len(),
            3 * KEYPOINT_COUNT
        )));
    }
    let keypoints = values
        .chunks_exact(3)
        .enumerate()
        .map(|(k, xyc)| {
            let confidence = match third {
                Third::Score => {
                    check_confidence(xyc[2], &format!("the score of keypoint {k}")).map_err(ImportError::value)?
                }
                Third::Visibility => match xyc[2] {
                    0.0 => 0.0,
                    1.0 => 0.5,
                    2.0 => 1.0,
                    v => {
                        let m = format!("the visibility of keypoint {k} must be 0, 1 or 2, got {v:?}");
                        return Err(ImportError::value(m));
                    }
                },
            };
            let uv = check_keypoint([xyc[0], xyc[1]], PIXELS, &format!("keypoint {k}")).map_err(ImportError::value)?;
            Ok((confidence > 0.0).then_some(Point { uv, confidence: Some(confidence) }))
        })
        .collect::<Result<Vec<_>, ImportError>>()?;
    let bbox = match entry.get("bbox") {
        None => None,
        Some(b) => {
            let b = numbers(b, "bbox").map_err(ImportError::syntax)?;
            let xywh: [f64; 4] = b.try_into().map_err(|b: Vec<f64>| {
                ImportError::syntax(format!("bbox has {} numbers, expected 4 (x, y, width, height)", b.len()))
            })?;
            let bbox = BoundingBox::from_xywh(xywh);
            Some(bbox.ok_or_else(|| ImportError::value(format!("bbox has a negative size: {xywh:?}")))?)
        }
    };
    Ok(Some(Detection::from_keypoints(&keypoints, &SOURCE_INDICES, bbox)))
}

/// The images table: every image id, and the common image size when the table gives sizes.
fn images(path: &Path, list: &[&RawValue], ids: &mut ImageIds) -> Result<(Vec<String>, Option<[f64; 2]>), ImportError> {
    let mut keys = Vec::with_capacity(list.len());
    let mut places: HashMap<String, usize> = HashMap::new();
    let mut size: Option<([f64; 2], String)> = None;
    for (i, image) in list.iter().enumerate() {
        let err = |kind, m: String| ImportError::new(kind, m).at_place(path, Some(format!("images[{i}]")));
        let image = &json::parse_element(image, path, || format!("images[{i}]"))?;
        let key = ids
            .key(image.get("id").ok_or_else(|| err(Kind::Syntax, "no id".into()))?)
            .map_err(|e| err(e.kind(), e.message))?;
        if let Some(first) = places.insert(key.clone(), i) {
            return Err(err(
                Kind::Value,
                format!("image {key} is listed twice (also images[{first}]): each image is one frame"),
            ));
        }
        if let (Some(w), Some(h)) =
            (image.get("width").and_then(Value::as_f64), image.get("height").and_then(Value::as_f64))
        {
            IMAGE_SIZE.check_each(&["width", "height"], [w, h]).map_err(|m| err(Kind::Value, format!("the {m}")))?;
            match &size {
                None => size = Some(([w, h], key.clone())),
                Some((s, first)) if *s != [w, h] => {
                    return Err(err(
                        Kind::Value,
                        format!(
                            "image {key} is {w} x {h} but image {first} is {} x {}: one video has one size",
                            s[0], s[1]
                        ),
                    ))
                }
                Some(_) => {}
            }
        }
        keys.push(key);
    }
    Ok((keys, size.map(|(s, _)| s)))
}

/// Reads a COCO keypoint file: a results list or a dataset with `annotations` and `images`.
pub fn read(path: &Path) -> Result<Detections, ImportError> {
    parse(&json::read_text(path, Content::Json)?, path)
}

/// The file's top level, its lists' elements kept as text and each parsed when it is used: a
/// whole `serde_json::Value` tree costs about ten times its text.
enum Layout<'a> {
    Results(Vec<&'a RawValue>),
    Dataset { annotations: Option<Vec<&'a RawValue>>, images: Option<Vec<&'a RawValue>> },
}

impl<'de: 'a, 'a> Deserialize<'de> for Layout<'a> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Layout<'a>, D::Error> {
        struct Top<'a>(std::marker::PhantomData<&'a ()>);
        impl<'de: 'a, 'a> Visitor<'de> for Top<'a> {
            type Value = Layout<'a>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a COCO results list or dataset object")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Layout<'a>, A::Error> {
                let mut list = Vec::new();
                while let Some(element) = seq.next_element()? {
                    list.push(element);
                }
                Ok(Layout::Results(list))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Layout<'a>, A::Error> {
                let (mut annotations, mut images) = (None, None);
                let mut seen = BTreeSet::new();
                while let Some(key) = map.next_key::<String>()? {
                    if !seen.insert(key.clone()) {
                        return Err(serde::de::Error::custom(format!("key {key:?} is given twice")));
                    }
                    match key.as_str() {
                        "annotations" => annotations = Some(map.next_value()?),
                        "images" => images = Some(map.next_value()?),
                        _ => drop(map.next_value::<UniqueValue>()?),
                    }
                }
                Ok(Layout::Dataset { annotations, images })
            }
        }
        deserializer.deserialize_any(Top(std::marker::PhantomData))
    }
}

/// [`read`] of a file's text; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Detections, ImportError> {
    let layout: Layout = json::parse_as(text, path)?;
    let (entries, third, what, table) = match &layout {
        Layout::Results(list) => (list, Third::Score, "result", None),
        Layout::Dataset { annotations: Some(list), images } => (list, Third::Visibility, "annotation", images.as_ref()),
        Layout::Dataset { annotations: None, .. } => {
            let m = "expected a COCO results list [{\"image_id\", \"keypoints\", ...}] or a dataset object with \"annotations\"";
            return Err(ImportError::syntax(m).at_place(path, None));
        }
    };
    let mut people: BTreeMap<String, Vec<Detection>> = BTreeMap::new();
    let mut ids = ImageIds::default();
    let mut image_size = None;
    let listed = match table {
        Some(table) => {
            let (keys, size) = images(path, table, &mut ids)?;
            image_size = size;
            people.extend(keys.into_iter().map(|k| (k, Vec::new())));
            true
        }
        None => false,
    };
    for (i, entry) in entries.iter().enumerate() {
        let at = |place: String, e: ImportError| e.at_place(path, Some(place));
        let entry = &json::parse_element(entry, path, || format!("{what} {i}"))?;
        let id = entry.get("image_id").ok_or_else(|| at(format!("{what} {i}"), ImportError::syntax("no image_id")))?;
        let key = ids.key(id).map_err(|e| at(format!("{what} {i}"), e))?;
        let place = || format!("{what} {i} (image {key})");
        let Some(d) = detection(entry, third).map_err(|e| at(place(), e))? else { continue };
        match people.get_mut(&key) {
            Some(list) => list.push(d),
            None if listed => return Err(at(place(), ImportError::value("the image is not in the images table"))),
            None => {
                people.insert(key, vec![d]);
            }
        }
    }
    let frames = number_frames(people.into_iter().collect())
        .into_iter()
        .map(|(frame, people)| DetectedFrame { frame, people })
        .collect();
    Ok(Detections { frames, image_size, fps: None })
}
