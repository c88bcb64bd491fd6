//! MediaPipe Pose landmarks: 33 per person, x and y normalised to the image's width and
//! height, so pixels need the image size (`--image-size`, or `image_size` in a JSON file).
//! Landmarks used: 11 left_shoulder, 12 right_shoulder, 13 left_elbow, 14 right_elbow,
//! 15 left_wrist, 16 right_wrist, 23 left_hip, 24 right_hip, 25 left_knee, 26 right_knee,
//! 27 left_ankle, 28 right_ankle. A landmark's confidence is its `presence` when given, else its
//! `visibility`; z is ignored.
//!
//! MediaPipe has no file format of its own; these layouts are read (JSON when the file starts
//! with `[` or `{`, CSV otherwise):
//! - JSON: `[{"frame": 0, "landmarks": [{"x", "y", "z"?, "visibility"?, "presence"?} × 33]}, ...]`,
//!   or `{"fps"?: 30, "image_size"?: [w, h], "frames": [...]}`. A frame's `"landmarks"` (or
//!   `"poses"`, or `"pose_landmarks"` as the Tasks API names it) is one person's 33 landmarks or
//!   a list of people (each a list of 33, or an object with `"landmarks"` or, as protobuf's JSON
//!   has it, `"landmark"`); `[]` is a frame without people. Without `"frame"`, a frame's number
//!   is its position.
//! - CSV, long: header `frame,landmark,x,y[,z][,visibility][,presence][,person]`, one landmark
//!   a row; a landmark without a row is missing.
//! - CSV, wide: header `frame[,person],x0,y0[,z0][,v0|visibility0][,p0|presence0],...,x32,y32,...`,
//!   one person a row; an empty cell is a missing landmark.

use crate::detections::{check_confidence, check_keypoint, NORMALISED};
use crate::json::{self, index, show};
use crate::{DetectedFrame, Detection, Detections, ImportError};
use pointlight_fileio::csv::{CsvRows, TooManyFields};
use pointlight_fileio::input::Content;
use pointlight_skeleton::pose2d::Point;
use pointlight_skeleton::ranges::{FPS, IMAGE_SIZE};
use pointlight_skeleton::InputErrorKind as Kind;
use pointlight_skeleton::JOINT_COUNT;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// Landmarks of MediaPipe Pose.
pub const LANDMARK_COUNT: usize = 33;
/// The landmark index of each of our joints, in canonical joint order.
pub const SOURCE_INDICES: [usize; JOINT_COUNT] = [11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28];

/// One person's landmarks in normalised coordinates, `None` where missing.
type Landmarks = Vec<Option<Point>>;

fn to_detection(landmarks: &Landmarks, [w, h]: [f64; 2]) -> Detection {
    let pixels: Landmarks =
        landmarks.iter().map(|l| l.map(|p| Point { uv: [p.uv[0] * w, p.uv[1] * h], ..p })).collect();
    Detection::from_keypoints(&pixels, &SOURCE_INDICES, None)
}

/// `image_size` overrides the file's own size; one of the two is needed.
pub fn read(path: &Path, image_size: Option<[f64; 2]>) -> Result<Detections, ImportError> {
    parse(&json::read_text(path, Content::Text)?, path, image_size)
}

/// [`read`] of a file's text; `path` names it in errors.
pub fn parse(text: &str, path: &Path, image_size: Option<[f64; 2]>) -> Result<Detections, ImportError> {
    let (frames, file_size, fps) = if text.trim_start().starts_with(['[', '{']) {
        read_json(path, text)?
    } else {
        (read_csv(path, text)?, None, None)
    };
    let size = image_size.or(file_size).ok_or_else(|| {
        ImportError::parameter("MediaPipe landmarks are normalised to [0, 1] and the file gives no image_size: pass the image size in pixels").at_place(path, None)
    })?;
    let frames = frames
        .into_iter()
        .map(|(frame, people)| DetectedFrame { frame, people: people.iter().map(|l| to_detection(l, size)).collect() })
        .collect();
    Ok(Detections { frames, image_size: file_size, fps })
}

type Frames = Vec<(u64, Vec<Landmarks>)>;
/// A JSON file's frames, image size and frame rate.
type JsonFile = (Frames, Option<[f64; 2]>, Option<f64>);

fn landmark(v: &Value, i: usize) -> Result<Point, ImportError> {
    let field = |name: &str| -> Result<Option<f64>, ImportError> {
        let number = |x: &Value| x.as_f64().ok_or_else(|| format!("landmark {i}: {name} is not a number: {}", show(x)));
        v.get(name).map(number).transpose().map_err(ImportError::syntax)
    };
    if !v.is_object() {
        let m = format!("landmark {i} must be an object {{\"x\", \"y\", ...}}, got {}", show(v));
        return Err(ImportError::syntax(m));
    }
    let (Some(x), Some(y)) = (field("x")?, field("y")?) else {
        return Err(ImportError::syntax(format!("landmark {i} needs x and y")));
    };
    let confidence = match field("presence")?.or(field("visibility")?) {
        Some(c) => {
            Some(check_confidence(c, &format!("landmark {i}: presence or visibility")).map_err(ImportError::value)?)
        }
        None => None,
    };
    let uv = check_keypoint([x, y], NORMALISED, &format!("landmark {i}")).map_err(ImportError::value)?;
    Ok(Point { uv, confidence })
}

fn person(v: &Value) -> Result<Landmarks, ImportError> {
    let list = v.get("landmarks").or_else(|| v.get("landmark")).unwrap_or(v);
    let list = list.as_array().ok_or_else(|| {
        ImportError::syntax(format!("a person must be a list of {LANDMARK_COUNT} landmarks, got {}", show(v)))
    })?;
    if list.len() != LANDMARK_COUNT {
        return Err(ImportError::value(format!("a person has {} landmarks, expected {LANDMARK_COUNT}", list.len())));
    }
    list.iter().enumerate().map(|(i, l)| landmark(l, i).map(Some)).collect()
}

/// A frame's people: one person's landmark list, or a list of people.
fn people(v: &Value) -> Result<Vec<Landmarks>, ImportError> {
    let list = v.as_array().ok_or_else(|| ImportError::syntax(format!("landmarks must be a list, got {}", show(v))))?;
    let one_person = list.first().is_some_and(|first| first.get("x").is_some());
    if one_person {
        return Ok(vec![person(v)?]);
    }
    let in_person = |p: usize, e: ImportError| ImportError::new(e.kind(), format!("person {p}: {}", e.message));
    list.iter().enumerate().map(|(p, l)| person(l).map_err(|e| in_person(p, e))).collect()
}

fn read_json(path: &Path, text: &str) -> Result<JsonFile, ImportError> {
    let value = json::parse(text, path)?;
    let top = |kind, m: String| ImportError::new(kind, m).at_place(path, None);
    let (list, size, fps) = match &value {
        Value::Array(list) => (list, None, None),
        Value::Object(o) => {
            let frames = o
                .get("frames")
                .and_then(Value::as_array)
                .ok_or_else(|| top(Kind::Syntax, "expected a list of frames or an object with \"frames\"".into()))?;
            let size = match o.get("image_size") {
                None => None,
                Some(s) => match json::numbers(s, "image_size").map_err(|m| top(Kind::Syntax, m))?[..] {
                    [w, h] => {
                        for (field, v) in [("width", w), ("height", h)] {
                            IMAGE_SIZE
                                .check(v)
                                .map_err(|m| top(Kind::Value, format!("image_size: the {field} {m}")))?;
                        }
                        Some([w, h])
                    }
                    _ => {
                        let m = format!("image_size must be [width, height] in pixels, got {}", show(s));
                        return Err(top(Kind::Syntax, m));
                    }
                },
            };
            let fps = match o.get("fps") {
                None => None,
                Some(f) => {
                    let fps = f
                        .as_f64()
                        .ok_or_else(|| top(Kind::Syntax, format!("fps must be a number, got {}", show(f))))?;
                    Some(FPS.check(fps).map_err(|m| top(Kind::Value, format!("fps {m}")))?)
                }
            };
            (frames, size, fps)
        }
        _ => return Err(top(Kind::Syntax, "expected a list of frames or an object with \"frames\"".into())),
    };
    let frames = list
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let frame = match f.get("frame") {
                Some(n) => index(n, "frame")
                    .map_err(|m| ImportError::syntax(m).at_place(path, Some(format!("frames[{i}]"))))?,
                None => i as u64,
            };
            let at = |e: ImportError| e.at_place(path, Some(format!("frame {frame}")));
            let field = ["landmarks", "poses", "pose_landmarks"]
                .iter()
                .find_map(|k| f.get(*k))
                .ok_or_else(|| at(ImportError::syntax("no \"landmarks\", \"poses\" or \"pose_landmarks\"")))?;
            Ok((frame, people(field).map_err(at)?))
        })
        .collect::<Result<_, ImportError>>()?;
    Ok((frames, size, fps))
}

/// The most columns a MediaPipe CSV has room for: a wide one has 33 landmarks of up to five
/// values each, a frame and a person.
const MAX_COLUMNS: usize = 1024;

/// A CSV file with a header line: the header's names, and its data rows with their line
/// numbers, split as they are read (never all at once: a row's cells cost more than its text).
struct Table<'a> {
    header: Vec<String>,
    path: &'a Path,
    rows: CsvRows<'a>,
}

impl<'a> Table<'a> {
    fn parse(path: &'a Path, text: &'a str) -> Result<Table<'a>, ImportError> {
        let mut rows = CsvRows::new(text, MAX_COLUMNS);
        let header = match rows.next() {
            None => return Err(ImportError::syntax("the file is empty").at_place(path, None)),
            Some(Err(e)) => return Err(too_wide(path, e)),
            Some(Ok(header)) => header.fields().map(|h| h.to_ascii_lowercase()).collect(),
        };
        Ok(Table { header, path, rows })
    }

    /// The next data row's line number and cells; a row with another field count than the
    /// header is an error.
    fn next_row(&mut self) -> Option<Result<(usize, Vec<&str>), ImportError>> {
        let (path, columns) = (self.path, self.header.len());
        Some(self.rows.next()?.map_err(|e| too_wide(path, e)).and_then(|row| {
            if row.len() != columns {
                let m = format!("{} fields, but the header has {columns}", row.len());
                return Err(ImportError::syntax(m).at_place(path, Some(format!("line {}", row.line))));
            }
            Ok((row.line, row.fields().collect()))
        }))
    }

    fn column(&self, names: &[&str]) -> Option<usize> {
        self.header.iter().position(|h| names.contains(&h.as_str()))
    }
}

fn too_wide(path: &Path, e: TooManyFields) -> ImportError {
    let m = format!("more than {} fields in a row", e.max);
    ImportError::syntax(m).at_place(path, Some(format!("line {}", e.line)))
}

/// A cell as a finite number; `None` for an empty cell.
fn cell(cells: &[&str], column: usize, name: &str) -> Result<Option<f64>, ImportError> {
    let s = cells[column];
    if s.is_empty() {
        return Ok(None);
    }
    let message = || format!("{name}: not a finite number: {s:?}");
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        Ok(_) => Err(ImportError::value(message())),
        Err(_) => Err(ImportError::syntax(message())),
    }
}

fn integer_cell(cells: &[&str], column: usize, name: &str) -> Result<u64, ImportError> {
    let column = cells[column];
    column
        .parse::<u64>()
        .map_err(|_| ImportError::syntax(format!("{name} must be a non-negative integer, got {column:?}")))
}

/// Presence when given, else visibility, checked to [0, 1].
fn confidence(
    cells: &[&str],
    presence: Option<usize>,
    visibility: Option<usize>,
    what: &str,
) -> Result<Option<f64>, ImportError> {
    let value = |c: Option<usize>, name| c.map(|c| cell(cells, c, name)).transpose().map(Option::flatten);
    match value(presence, "presence")?.or(value(visibility, "visibility")?) {
        Some(c) => Ok(Some(check_confidence(c, &format!("the confidence of {what}")).map_err(ImportError::value)?)),
        None => Ok(None),
    }
}

fn read_csv(path: &Path, text: &str) -> Result<Frames, ImportError> {
    let mut table = Table::parse(path, text)?;
    let header_err = |m: String| ImportError::syntax(m).at_place(path, Some("line 1".into()));
    let frame_column = table.column(&["frame"]);
    let person_column = table.column(&["person"]);
    // frame → person → landmarks; people in their numbering order.
    let mut frames: BTreeMap<u64, BTreeMap<u64, Landmarks>> = BTreeMap::new();
    if let Some(landmark_column) = table.column(&["landmark"]) {
        let need =
            |name: &str| table.column(&[name]).ok_or_else(|| header_err(format!("a long CSV needs a {name} column")));
        let (frame_column, x, y) = (need("frame")?, need("x")?, need("y")?);
        let (presence, visibility) = (table.column(&["presence"]), table.column(&["visibility"]));
        while let Some(row) = table.next_row() {
            let (n, cells) = row?;
            let cells = &cells;
            let err = |e: ImportError| e.at_place(path, Some(format!("line {n}")));
            let frame = integer_cell(cells, frame_column, "frame").map_err(err)?;
            let person = person_column.map(|c| integer_cell(cells, c, "person")).transpose().map_err(err)?.unwrap_or(0);
            let index = integer_cell(cells, landmark_column, "landmark").map_err(err)? as usize;
            if index >= LANDMARK_COUNT {
                let m = format!("landmark {index} is out of range (MediaPipe Pose has {LANDMARK_COUNT}: 0 to 32)");
                return Err(err(ImportError::value(m)));
            }
            let (Some(u), Some(v)) = (cell(cells, x, "x").map_err(err)?, cell(cells, y, "y").map_err(err)?) else {
                return Err(err(ImportError::value("x and y must not be empty")));
            };
            let confidence = confidence(cells, presence, visibility, &format!("landmark {index}")).map_err(err)?;
            let [u, v] = check_keypoint([u, v], NORMALISED, &format!("landmark {index}"))
                .map_err(|m| err(ImportError::value(m)))?;
            let slots = frames.entry(frame).or_default().entry(person).or_insert_with(|| vec![None; LANDMARK_COUNT]);
            if slots[index].replace(Point { uv: [u, v], confidence }).is_some() {
                let m = format!("landmark {index} of frame {frame}, person {person} is given twice");
                return Err(err(ImportError::value(m)));
            }
        }
        // A long CSV cut at a line boundary leaves a frame short of landmarks: refused, as a JSON
        // person of 32 landmarks is (a wide CSV's rows have every column).
        for (frame, people) in &frames {
            for (person, landmarks) in people {
                if let Some(missing) = landmarks.iter().position(Option::is_none) {
                    let given = landmarks.iter().filter(|l| l.is_some()).count();
                    let m = format!(
                        "frame {frame}, person {person} has {given} of the {LANDMARK_COUNT} landmarks (landmark {missing} is missing): \
                         a long CSV gives every landmark of every frame (truncated?)"
                    );
                    return Err(ImportError::value(m).at_place(path, None));
                }
            }
        }
    } else if table.column(&["x0"]).is_some() {
        let columns = (0..LANDMARK_COUNT)
            .map(|i| {
                let need = |name: String| {
                    table
                        .column(&[&name])
                        .ok_or_else(|| header_err(format!("a wide CSV with x0 needs a column {name}")))
                };
                let optional = |a: String, b: String| table.column(&[&a, &b]);
                Ok((
                    need(format!("x{i}"))?,
                    need(format!("y{i}"))?,
                    optional(format!("p{i}"), format!("presence{i}")),
                    optional(format!("v{i}"), format!("visibility{i}")),
                ))
            })
            .collect::<Result<Vec<_>, ImportError>>()?;
        let mut row = 0;
        while let Some(line) = table.next_row() {
            let (n, cells) = line?;
            let cells = &cells;
            let err = |e: ImportError| e.at_place(path, Some(format!("line {n}")));
            let frame =
                frame_column.map(|c| integer_cell(cells, c, "frame")).transpose().map_err(err)?.unwrap_or(row as u64);
            let people = frames.entry(frame).or_default();
            let person = person_column
                .map(|c| integer_cell(cells, c, "person"))
                .transpose()
                .map_err(err)?
                .unwrap_or(people.len() as u64);
            let landmarks = columns
                .iter()
                .enumerate()
                .map(|(i, &(x, y, p, v))| {
                    let u = cell(cells, x, &format!("x{i}"))?;
                    let w = cell(cells, y, &format!("y{i}"))?;
                    let confidence = confidence(cells, p, v, &format!("landmark {i}"))?;
                    u.zip(w)
                        .map(|(u, w)| {
                            let uv = check_keypoint([u, w], NORMALISED, &format!("landmark {i}"))
                                .map_err(ImportError::value)?;
                            Ok(Point { uv, confidence })
                        })
                        .transpose()
                })
                .collect::<Result<Landmarks, ImportError>>()
                .map_err(err)?;
            if people.insert(person, landmarks).is_some() {
                return Err(err(ImportError::value(format!("frame {frame}, person {person} is given twice"))));
            }
            row += 1;
        }
    } else {
        let m = "unknown CSV layout: expected a header frame,landmark,x,y,... (one landmark a row) or frame,x0,y0,z0,v0,... (one person a row)";
        return Err(header_err(m.into()));
    }
    if frames.is_empty() {
        return Err(ImportError::value("the CSV has a header but no rows").at_place(path, None));
    }
    Ok(frames.into_iter().map(|(f, people)| (f, people.into_values().collect())).collect())
}
