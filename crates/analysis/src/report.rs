//! The report folder: kinematics JSON, summary tables (CSV and Markdown), coordination and
//! energy JSON, and the self-contained HTML page. The folder is written as a whole: built beside
//! its place and renamed into it, so an interrupted run leaves no half report.

use crate::kinematics::{Angle, ANGLE_COUNT};
use crate::Analysis;
use pointlight_fileio::write_folder_atomic;
use pointlight_maths::vec3::norm;
use pointlight_skeleton::{Joint, Point3, JOINT_COUNT};
use serde::ser::{SerializeStruct, Serializer};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Per frame and joint kinematics, JSON.
pub const KINEMATICS_FILE: &str = "kinematics.json";
/// Peak speeds and ranges of motion, CSV.
pub const SUMMARY_CSV: &str = "summary.csv";
/// The report's text summary, Markdown.
pub const SUMMARY_MD: &str = "summary.md";
/// Peak sequencing and symmetry, JSON.
pub const COORDINATION_FILE: &str = "coordination.json";
/// Segment energies and limb work, JSON (with a body mass only).
pub const ENERGY_FILE: &str = "energy.json";
/// Foot contacts and gait measures, JSON.
pub const GAIT_FILE: &str = "gait.json";
/// Per frame and joint: position, velocity, speed, acceleration.
pub const JOINTS_CSV: &str = "joints.csv";
/// Per frame: every angle, and with a body mass each limb's mechanical energy.
pub const FRAMES_CSV: &str = "frames.csv";
/// The self-contained HTML page.
pub const HTML_FILE: &str = "report.html";

/// Every file a report can hold (energy only with a body mass): an existing folder holding only
/// these is an earlier report, which a new one replaces.
pub const REPORT_FILES: [&str; 9] = [
    KINEMATICS_FILE,
    JOINTS_CSV,
    FRAMES_CSV,
    SUMMARY_CSV,
    SUMMARY_MD,
    COORDINATION_FILE,
    GAIT_FILE,
    ENERGY_FILE,
    HTML_FILE,
];

/// A report file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct ReportError {
    /// The file.
    pub path: PathBuf,
    /// The failure.
    pub source: std::io::Error,
}

/// Below this speed (m/s) a joint is taken as still and has no direction of travel.
const STILL_SPEED: f64 = 1e-6;

/// Writes the report as the folder `dir` (created, or replacing an earlier report there; a
/// folder holding other files is refused); returns the paths of its files.
pub fn write_report(analysis: &Analysis, dir: &Path, source: &str) -> Result<Vec<PathBuf>, ReportError> {
    // Maps of a serde_json value serialise with their keys sorted: the small files go through one.
    let pretty = |w: &mut dyn Write, v: Value| serde_json::to_writer_pretty(w, &v).map_err(Into::into);
    let mut names =
        vec![KINEMATICS_FILE, JOINTS_CSV, FRAMES_CSV, SUMMARY_CSV, SUMMARY_MD, COORDINATION_FILE, GAIT_FILE];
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
        put(JOINTS_CSV, &|w| joints_csv(analysis, w))?;
        put(FRAMES_CSV, &|w| frames_csv(analysis, w))?;
        put(SUMMARY_CSV, &|w| w.write_all(summary_csv(analysis).as_bytes()))?;
        put(SUMMARY_MD, &|w| w.write_all(summary_markdown(analysis, source).as_bytes()))?;
        put(COORDINATION_FILE, &|w| pretty(w, serde_json::to_value(&analysis.coordination)?))?;
        put(GAIT_FILE, &|w| pretty(w, serde_json::to_value(&analysis.gait)?))?;
        if let Some(energetics) = &analysis.energetics {
            put(ENERGY_FILE, &|w| pretty(w, serde_json::to_value(energetics)?))?;
        }
        put(HTML_FILE, &|w| w.write_all(crate::html::page(analysis, source).as_bytes()))
    })
    .map_err(|source| ReportError { path: dir.to_owned(), source })?;
    Ok(names.iter().map(|name| dir.join(name)).collect())
}

/// `kinematics.json`, serialised straight from the buffers rather than through a `Value` tree,
/// which takes several times the file's size in memory. Fields and map keys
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
                angles: "degrees (defined in the report; flexion 0 = straight)",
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

/// `joints.csv`: one row per frame and joint (frames × 12 rows, frame-major, joints in canonical
/// order), the same smoothed values as `kinematics.json`.
fn joints_csv(analysis: &Analysis, w: &mut dyn Write) -> std::io::Result<()> {
    let k = &analysis.kinematics;
    writeln!(
        w,
        "frame,time_s,joint,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,speed_m_s,ax_m_s2,ay_m_s2,az_m_s2,acceleration_m_s2"
    )?;
    for f in 0..k.frames {
        for joint in Joint::ALL {
            let i = f * JOINT_COUNT + joint.index();
            let ([x, y, z], [vx, vy, vz], [ax, ay, az]) = (k.positions[i], k.velocities[i], k.accelerations[i]);
            writeln!(
                w,
                "{},{:.6},{},{x:.6},{y:.6},{z:.6},{vx:.6},{vy:.6},{vz:.6},{:.6},{ax:.6},{ay:.6},{az:.6},{:.6}",
                analysis.frame_numbers[f],
                k.time(f),
                joint.name(),
                k.speeds[i],
                norm(k.accelerations[i])
            )?;
        }
    }
    Ok(())
}

/// `frames.csv`: one row per frame, the angles (degrees) and with a body mass the limbs'
/// mechanical energies (J).
fn frames_csv(analysis: &Analysis, w: &mut dyn Write) -> std::io::Result<()> {
    let k = &analysis.kinematics;
    let limbs = analysis.energetics.as_ref().map_or(&[][..], |e| &e.limbs[..]);
    write!(w, "frame,time_s")?;
    for angle in Angle::ALL {
        write!(w, ",{}_deg", angle.name())?;
    }
    for limb in limbs {
        write!(w, ",{}_energy_j", limb.limb)?;
    }
    writeln!(w)?;
    for f in 0..k.frames {
        write!(w, "{},{:.6}", analysis.frame_numbers[f], k.time(f))?;
        for angle in Angle::ALL {
            write!(w, ",{:.4}", k.angle(f, angle))?;
        }
        for limb in limbs {
            write!(w, ",{:.4}", limb.mechanical_energy_j[f])?;
        }
        writeln!(w)?;
    }
    Ok(())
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
    // Measures with one value each: the value in `mean`, the unit in `kind`.
    let mut one = |kind: &str, name: &str, value: String| {
        let _ = writeln!(out, "{kind},{name},,,,{value},,,");
    };
    for s in &analysis.coordination.sequences {
        for (lag, pair) in s.lags_s.iter().zip(s.peaks.windows(2)) {
            let value = lag.map_or(String::new(), |l| format!("{:.1}", l * 1e3));
            one("peak_lag_ms", &format!("{} {}>{}", s.limb, pair[0].joint, pair[1].joint), value);
        }
        let verdict = s.proximal_to_distal.map_or(String::new(), |p| u8::from(p).to_string());
        one("proximal_to_distal", s.limb, verdict);
    }
    for s in &analysis.coordination.symmetry {
        one("symmetry_lag_s", &s.pair, format!("{:.4}", s.lag_s));
        one("symmetry_correlation", &s.pair, format!("{:.4}", s.correlation_at_lag));
    }
    if let Some(m) = &analysis.gait.measures {
        one("gait", &format!("kind: {}", m.kind), String::new());
        one("gait_steps", "steps", m.steps.to_string());
        one("gait_steps_per_min", "cadence", format!("{:.2}", m.cadence_steps_per_min));
        one("gait_m", "stride_length", format!("{:.4}", m.stride_length_m));
        one("gait_s", "stride_time", format!("{:.4}", m.stride_time_s));
        one("gait_percent", "stance", format!("{:.2}", m.stance_percent));
    }
    if let Some(e) = &analysis.energetics {
        for limb in &e.limbs {
            one("positive_work_j", limb.limb, format!("{:.3}", limb.positive_work_j));
            one("negative_work_j", limb.limb, format!("{:.3}", limb.negative_work_j));
        }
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
    if let Some(note) = analysis.reconstructed_note() {
        let _ = writeln!(out, "{note}\n");
    }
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
        "\n## Peak-speed sequence\n\nPeaks within {} s of the distal joint's peak, away from the first and last {} frames.\n\n| limb | order of peaks (in time) | lag of each peak after the one before (ms) | proximal to distal |\n|---|---|---|---|\n",
        analysis.coordination.peak_window_s,
        k.interior().start
    );
    for s in &analysis.coordination.sequences {
        let _ = writeln!(out, "| {} | {} | {} | {} |", s.limb, s.order.join(" → "), s.lags_ms(), s.verdict());
    }
    let _ = writeln!(out, "\n{}", crate::coordination::PROXIMAL_TO_DISTAL_NOTE);
    out.push_str("\n## Left-right symmetry\n\nCross-correlation of the left and right signals; a positive lag means the right side follows the left.\n\n| signal | lag (s) | correlation at lag | correlation at 0 |\n|---|---:|---:|---:|\n");
    for s in &analysis.coordination.symmetry {
        let _ = writeln!(
            out,
            "| {} | {:+.3} | {:.3} | {:.3} |",
            s.pair, s.lag_s, s.correlation_at_lag, s.correlation_at_zero
        );
    }
    let g = &analysis.gait;
    out.push_str("\n## Gait\n\n");
    match (&g.measures, &g.not_judged) {
        (Some(m), _) => {
            let _ = writeln!(
                out,
                "| kind | steps | cadence (steps/min) | stride length (m) | stride time (s) | stance (% of stride) |\n|---|---:|---:|---:|---:|---:|\n| {} | {} | {:.1} | {:.2} | {:.3} | {:.1} |",
                m.kind, m.steps, m.cadence_steps_per_min, m.stride_length_m, m.stride_time_s, m.stance_percent
            );
            if let Some(note) = crate::gait::unnamed_note(m) {
                let _ = writeln!(out, "\n{note}");
            }
        }
        (None, reason) => {
            let _ = writeln!(out, "No gait measures: {}.", reason.as_deref().unwrap_or("cannot be judged"));
        }
    }
    if let Some(e) = &analysis.energetics {
        let _ = write!(out, "\n## Energy and work (body mass {} kg)\n\nSegment parameters: {}. {}.\n\n| limb | positive work (J) | negative work (J) | peak mechanical energy (J) |\n|---|---:|---:|---:|\n", e.body_mass_kg, e.table, e.work_definition);
        for l in &e.limbs {
            let peak = l.mechanical_energy_j.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let _ = writeln!(out, "| {} | {:.2} | {:.2} | {:.2} |", l.limb, l.positive_work_j, l.negative_work_j, peak);
        }
    }
    out.push_str("\n## Definitions\n\n");
    for (term, text) in crate::html::definitions() {
        let _ = writeln!(out, "- **{term}**: {text}");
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
        assert_eq!(names, REPORT_FILES);
        let json: Value = serde_json::from_slice(&std::fs::read(&written[0]).unwrap()).unwrap();
        assert_eq!(json["savitzky_golay"]["window"], 7);
        assert_eq!(json["frames"][0]["frame"], 100);
        assert!(json["frames"][5]["joints"]["left_hip"]["direction"].is_null());
        let speed = json["frames"][5]["joints"]["right_wrist"]["speed"].as_f64().unwrap();
        assert!((speed - 0.6).abs() < 0.01, "ωr = 0.6 m/s, got {speed}");
        let csv = std::fs::read_to_string(dir.path().join("out").join(SUMMARY_CSV)).unwrap();
        let wrist = csv.lines().find(|l| l.starts_with("speed_m_s,right_wrist,")).unwrap();
        let peak: f64 = wrist.split(',').nth(2).unwrap().parse().unwrap();
        assert!((peak - 0.6).abs() < 0.01, "{csv}");
    }

    /// joints.csv holds frames × 12 rows of the kinematics' own values, frames.csv one row per
    /// frame with every angle and the limbs' energies.
    #[test]
    fn the_per_frame_csv_files_hold_every_series() {
        let analysis =
            analyze(&document(), Options { filter: SavGol::new(7, 2).unwrap(), body_mass_kg: Some(60.0) }).unwrap();
        let dir = tempfile::tempdir().unwrap();
        write_report(&analysis, &dir.path().join("out"), "circle").unwrap();
        let k = &analysis.kinematics;
        let joints = std::fs::read_to_string(dir.path().join("out").join(JOINTS_CSV)).unwrap();
        let rows: Vec<Vec<&str>> = joints.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(rows[0][..4], ["frame", "time_s", "joint", "x_m"]);
        assert_eq!(rows.len(), 1 + k.frames * JOINT_COUNT);
        assert!(rows.iter().all(|r| r.len() == rows[0].len()));
        let value = |header: &[&str], row: &[&str], column: &str| -> f64 {
            row[header.iter().position(|c| *c == column).unwrap()].parse().unwrap()
        };
        for f in [0, 17, k.frames - 1] {
            for joint in [Joint::LeftShoulder, Joint::RightWrist] {
                let row = &rows[1 + f * JOINT_COUNT + joint.index()];
                let i = f * JOINT_COUNT + joint.index();
                assert_eq!((row[0], row[2]), (analysis.frame_numbers[f].to_string().as_str(), joint.name()));
                assert!((value(&rows[0], row, "time_s") - k.time(f)).abs() < 1e-6);
                assert!((value(&rows[0], row, "speed_m_s") - k.speeds[i]).abs() < 1e-6);
                assert!((value(&rows[0], row, "y_m") - k.positions[i][1]).abs() < 1e-6);
                assert!((value(&rows[0], row, "vz_m_s") - k.velocities[i][2]).abs() < 1e-6);
                assert!((value(&rows[0], row, "acceleration_m_s2") - norm(k.accelerations[i])).abs() < 1e-6);
            }
        }
        let frames = std::fs::read_to_string(dir.path().join("out").join(FRAMES_CSV)).unwrap();
        let rows: Vec<Vec<&str>> = frames.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 1 + k.frames);
        assert_eq!(rows[0].len(), 2 + ANGLE_COUNT + 4);
        assert_eq!(
            (rows[0][2], rows[0][15], rows[0][16]),
            ("left_elbow_flexion_deg", "x_factor_deg", "left_arm_energy_j")
        );
        let energy = &analysis.energetics.as_ref().unwrap().limbs[3].mechanical_energy_j;
        for f in [0, 20, k.frames - 1] {
            let row = &rows[1 + f];
            assert_eq!(row[0], analysis.frame_numbers[f].to_string());
            for angle in Angle::ALL {
                assert!((value(&rows[0], row, &format!("{}_deg", angle.name())) - k.angle(f, angle)).abs() < 1e-4);
            }
            assert!((value(&rows[0], row, "right_leg_energy_j") - energy[f]).abs() < 1e-4);
        }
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
