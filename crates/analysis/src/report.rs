//! The report folder: kinematics JSON, summary tables (CSV and Markdown), coordination and
//! energy JSON, and the self-contained HTML page. The folder is written as a whole: built beside
//! its place and renamed into it, so an interrupted run leaves no half report.

use crate::kinematics::{Angle, ANGLE_COUNT};
use crate::Analysis;
use pointlight_skeleton::vec3::norm;
use pointlight_skeleton::{write_folder_atomic, Joint, Point3, JOINT_COUNT};
use serde::ser::{SerializeStruct, Serializer};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

pub const KINEMATICS_FILE: &str = "kinematics.json";
pub const SUMMARY_CSV: &str = "summary.csv";
pub const SUMMARY_MD: &str = "summary.md";
pub const COORDINATION_FILE: &str = "coordination.json";
pub const ENERGY_FILE: &str = "energy.json";
pub const HTML_FILE: &str = "report.html";

/// Every file a report can hold (energy only with a body mass): an existing folder holding only
/// these is an earlier report, which a new one replaces.
pub const REPORT_FILES: [&str; 6] =
    [KINEMATICS_FILE, SUMMARY_CSV, SUMMARY_MD, COORDINATION_FILE, ENERGY_FILE, HTML_FILE];

#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct ReportError {
    pub path: PathBuf,
    pub source: std::io::Error,
}

/// Below this speed (m/s) a joint is taken as still and has no direction of travel.
const STILL_SPEED: f64 = 1e-6;

/// Writes the report as the folder `dir` (created, or replacing an earlier report there; a
/// folder holding other files is refused); returns the paths of its files.
pub fn write_report(analysis: &Analysis, dir: &Path, source: &str) -> Result<Vec<PathBuf>, ReportError> {
    // Maps of a serde_json value serialise with their keys sorted: the small files go through one.
    let pretty = |w: &mut dyn Write, v: Value| serde_json::to_writer_pretty(w, &v).map_err(Into::into);
    let mut names = vec![KINEMATICS_FILE, SUMMARY_CSV, SUMMARY_MD, COORDINATION_FILE];
    if analysis.energetics.is_some() {
        names.push(ENERGY_FILE);
    }
    names.push(HTML_FILE);
    write_folder_atomic(dir, &REPORT_FILES, |fresh| {
        let put = |name: &str, write: &dyn Fn(&mut dyn Write) -> std::io::Result<()>| -> std::io::Result<()> {
            let mut out = std::io::BufWriter::new(std::fs::File::create(fresh.join(name))?);
            write(&mut out)?;
            out.flush()
        };
        put(KINEMATICS_FILE, &|w| serde_json::to_writer(w, &KinematicsFile::new(analysis)).map_err(Into::into))?;
        put(SUMMARY_CSV, &|w| w.write_all(summary_csv(analysis).as_bytes()))?;
        put(SUMMARY_MD, &|w| w.write_all(summary_markdown(analysis, source).as_bytes()))?;
        put(COORDINATION_FILE, &|w| pretty(w, serde_json::to_value(&analysis.coordination)?))?;
        if let Some(energetics) = &analysis.energetics {
            put(ENERGY_FILE, &|w| pretty(w, serde_json::to_value(energetics)?))?;
        }
        put(HTML_FILE, &|w| w.write_all(crate::html::page(analysis, source).as_bytes()))
    })
    .map_err(|source| ReportError { path: dir.to_owned(), source })?;
    Ok(names.iter().map(|name| dir.join(name)).collect())
}

/// `kinematics.json`, serialised straight from the buffers rather than through a `Value` tree,
/// which takes several times the file's size (3.8 GB for 100,000 frames). Fields and map keys
/// come in sorted order, as a serde_json map writes them.
#[derive(Serialize)]
struct KinematicsFile<'a> {
    fps: f64,
    frames: FramesJson<'a>,
    position: &'static str,
    savitzky_golay: FilterJson,
    units: UnitsJson,
}

#[derive(Serialize)]
struct FilterJson {
    method: &'static str,
    order: usize,
    window: usize,
}

#[derive(Serialize)]
struct UnitsJson {
    acceleration: &'static str,
    angles: &'static str,
    position: &'static str,
    speed: &'static str,
    velocity: &'static str,
}

/// Every frame, with the joints and the angles in name order.
struct FramesJson<'a> {
    analysis: &'a Analysis,
    joints: [Joint; JOINT_COUNT],
    angles: [Angle; ANGLE_COUNT],
}

struct FrameJson<'a> {
    frames: &'a FramesJson<'a>,
    index: usize,
}

#[derive(Serialize)]
struct JointJson {
    acceleration: Point3,
    acceleration_magnitude: f64,
    direction: Option<Point3>,
    position: Point3,
    speed: f64,
    velocity: Point3,
}

impl KinematicsFile<'_> {
    fn new(analysis: &Analysis) -> KinematicsFile<'_> {
        let k = &analysis.kinematics;
        let (mut joints, mut angles) = (Joint::ALL, Angle::ALL);
        joints.sort_by_key(|j| j.name());
        angles.sort_by_key(|a| a.name());
        KinematicsFile {
            fps: k.fps,
            frames: FramesJson { analysis, joints, angles },
            position: "smoothed by the same filter (derivative order 0)",
            savitzky_golay: FilterJson {
                method: "Savitzky-Golay least-squares polynomial, shifted windows at the ends",
                order: k.filter.order,
                window: k.filter.window,
            },
            units: UnitsJson {
                acceleration: "m/s^2",
                angles: "degrees (0 = straight)",
                position: "m",
                speed: "m/s",
                velocity: "m/s",
            },
        }
    }
}

impl Serialize for FramesJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq((0..self.analysis.kinematics.frames).map(|index| FrameJson { frames: self, index }))
    }
}

impl Serialize for FrameJson<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (analysis, f) = (self.frames.analysis, self.index);
        let k = &analysis.kinematics;
        let angles = || self.frames.angles.iter().map(|a| (a.name(), k.angle(f, *a)));
        let joints = || {
            self.frames.joints.iter().map(|joint| {
                let i = f * JOINT_COUNT + joint.index();
                let (velocity, speed) = (k.velocities[i], k.speeds[i]);
                let point = JointJson {
                    acceleration: k.accelerations[i],
                    acceleration_magnitude: norm(k.accelerations[i]),
                    direction: (speed > STILL_SPEED).then(|| velocity.map(|c| c / speed)),
                    position: k.positions[i],
                    speed,
                    velocity,
                };
                (joint.name(), point)
            })
        };
        let mut frame = s.serialize_struct("Frame", 4)?;
        frame.serialize_field("angles", &Collected(angles))?;
        frame.serialize_field("frame", &analysis.frame_numbers[f])?;
        frame.serialize_field("joints", &Collected(joints))?;
        frame.serialize_field("time_s", &k.time(f))?;
        frame.end()
    }
}

/// A map serialised from the (key, value) pairs a closure yields.
struct Collected<F>(F);

impl<F, I, V> Serialize for Collected<F>
where
    F: Fn() -> I,
    I: Iterator<Item = (&'static str, V)>,
    V: Serialize,
{
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map((self.0)())
    }
}

fn summary_csv(analysis: &Analysis) -> String {
    let mut out = String::from("kind,name,peak,peak_frame,peak_time_s,mean,min,max,range\n");
    for j in &analysis.summary.joints {
        let _ = writeln!(
            out,
            "speed_m_s,{},{:.4},{},{:.4},{:.4},,,",
            j.joint, j.peak_speed_m_s, analysis.frame_numbers[j.peak_index], j.peak_time_s, j.mean_speed_m_s
        );
    }
    for a in &analysis.summary.angles {
        let _ = writeln!(
            out,
            "angle_deg,{},,,,{:.2},{:.2},{:.2},{:.2}",
            a.angle, a.mean_deg, a.min_deg, a.max_deg, a.range_deg
        );
    }
    out
}

/// The Markdown summary: speeds, ranges of motion, peak sequences, symmetry and energy.
pub fn summary_markdown(analysis: &Analysis, source: &str) -> String {
    let k = &analysis.kinematics;
    let mut out = format!(
        "# Motion summary: {source}\n\n{} frames at {:.3} fps ({:.2} s). Derivatives: Savitzky-Golay, window {}, order {}.\n\n",
        k.frames,
        k.fps,
        k.frames as f64 / k.fps,
        k.filter.window,
        k.filter.order
    );
    out.push_str(
        "## Joint speed\n\n| joint | peak (m/s) | at frame | at time (s) | mean (m/s) |\n|---|---:|---:|---:|---:|\n",
    );
    for j in &analysis.summary.joints {
        let _ = writeln!(
            out,
            "| {} | {:.2} | {} | {:.3} | {:.2} |",
            j.joint, j.peak_speed_m_s, analysis.frame_numbers[j.peak_index], j.peak_time_s, j.mean_speed_m_s
        );
    }
    out.push_str(
        "\n## Range of motion\n\n| angle | min (°) | max (°) | range (°) | mean (°) |\n|---|---:|---:|---:|---:|\n",
    );
    for a in &analysis.summary.angles {
        let _ = writeln!(
            out,
            "| {} | {:.1} | {:.1} | {:.1} | {:.1} |",
            a.angle, a.min_deg, a.max_deg, a.range_deg, a.mean_deg
        );
    }
    let _ = write!(
        out,
        "\n## Peak-speed sequence\n\nPeaks within {} s of the distal joint's peak.\n\n| limb | order | lags (ms) | proximal to distal |\n|---|---|---|---|\n",
        analysis.coordination.peak_window_s
    );
    for s in &analysis.coordination.sequences {
        let lags: Vec<String> = s.lags_s.iter().map(|l| format!("{:+.0}", l * 1e3)).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            s.limb,
            s.order.join(" → "),
            lags.join(", "),
            if s.proximal_to_distal { "yes" } else { "no" }
        );
    }
    out.push_str("\n## Left-right symmetry\n\nCross-correlation of the left and right signals; a positive lag means the right side follows the left.\n\n| signal | lag (s) | correlation at lag | correlation at 0 |\n|---|---:|---:|---:|\n");
    for s in &analysis.coordination.symmetry {
        let _ = writeln!(
            out,
            "| {} | {:+.3} | {:.3} | {:.3} |",
            s.pair, s.lag_s, s.correlation_at_lag, s.correlation_at_zero
        );
    }
    if let Some(e) = &analysis.energetics {
        let _ = write!(out, "\n## Energy and work (body mass {} kg)\n\nSegment parameters: {}. {}.\n\n| limb | positive work (J) | negative work (J) | peak mechanical energy (J) |\n|---|---:|---:|---:|\n", e.body_mass_kg, e.table, e.work_definition);
        for l in &e.limbs {
            let peak = l.mechanical_energy_j.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let _ = writeln!(out, "| {} | {:.2} | {:.2} | {:.2} |", l.limb, l.positive_work_j, l.negative_work_j, peak);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{analyze, Options, SavGol};
    use pointlight_skeleton::pose3d::Document;
    use pointlight_skeleton::{Pose, Sequence};

    fn document() -> Document {
        // The right wrist circles; everything else stands still.
        let frames = (0..40)
            .map(|i| {
                let t = i as f64 / 30.0;
                let mut points = [[0.0; 3]; JOINT_COUNT];
                for (j, p) in points.iter_mut().enumerate() {
                    *p = [j as f64 * 0.1, 1.0 + (j % 3) as f64 * 0.2, 0.0];
                }
                points[Joint::RightWrist.index()] = [0.3 * (2.0 * t).cos(), 1.2 + 0.3 * (2.0 * t).sin(), 0.0];
                Pose::new(points)
            })
            .collect();
        let mut document = Document::from_sequence(&Sequence { fps: 30.0, frames });
        for f in &mut document.frames {
            f.frame += 100;
        }
        document
    }

    #[test]
    fn report_files_carry_frame_numbers_filter_and_null_directions_for_still_joints() {
        let analysis =
            analyze(&document(), Options { filter: SavGol::new(7, 2).unwrap(), body_mass_kg: Some(60.0) }).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let written = write_report(&analysis, &dir.path().join("out"), "circle").unwrap();
        let names: Vec<String> =
            written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
        assert_eq!(names, [KINEMATICS_FILE, SUMMARY_CSV, SUMMARY_MD, COORDINATION_FILE, ENERGY_FILE, HTML_FILE]);
        let json: Value = serde_json::from_slice(&std::fs::read(&written[0]).unwrap()).unwrap();
        assert_eq!(json["savitzky_golay"]["window"], 7);
        assert_eq!(json["frames"][0]["frame"], 100);
        assert!(json["frames"][5]["joints"]["left_hip"]["direction"].is_null());
        let speed = json["frames"][5]["joints"]["right_wrist"]["speed"].as_f64().unwrap();
        assert!((speed - 0.6).abs() < 0.01, "ωr = 0.6 m/s, got {speed}");
        let csv = std::fs::read_to_string(&written[1]).unwrap();
        assert!(csv.lines().any(|l| l.starts_with("speed_m_s,right_wrist,0.6")), "{csv}");
    }

    #[test]
    fn a_report_replaces_an_earlier_one_whole_and_refuses_a_folder_of_other_files() {
        let with_energy =
            analyze(&document(), Options { filter: SavGol::new(5, 2).unwrap(), body_mass_kg: Some(70.0) }).unwrap();
        let without = analyze(&document(), Options { filter: SavGol::new(5, 2).unwrap(), body_mass_kg: None }).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("report");
        write_report(&with_energy, &out, "circle").unwrap();
        assert!(out.join(ENERGY_FILE).exists());
        // The earlier report's energy file goes with it, and nothing else is left beside.
        write_report(&without, &out, "circle").unwrap();
        assert!(!out.join(ENERGY_FILE).exists() && out.join(HTML_FILE).exists());
        let beside: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(beside, ["report"]);
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let e = write_report(&without, &out, "circle").unwrap_err();
        assert_eq!(e.source.kind(), std::io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("notes.txt"), "{e}");
        assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    }

    #[test]
    fn an_unwritable_folder_is_named_in_the_error() {
        let analysis =
            analyze(&document(), Options { filter: SavGol::new(5, 2).unwrap(), body_mass_kg: None }).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a-file");
        std::fs::write(&file, "x").unwrap();
        let e = write_report(&analysis, &file.join("report"), "circle").unwrap_err().to_string();
        assert!(e.contains("a-file/report"), "{e}");
    }
}
