//! The report folder: kinematics JSON, summary tables (CSV and Markdown), coordination and
//! energy JSON, and the self-contained HTML page. The folder is written as a whole: built beside
//! its place and renamed into it, so an interrupted run leaves no half report.

use crate::kinematics::{Angle, Kinematics};
use crate::Analysis;
use pointlight_skeleton::vec3::norm;
use pointlight_skeleton::{write_folder_atomic, Joint, JOINT_COUNT};
use serde_json::{json, Map, Value};
use std::fmt::Write as _;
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
    let pretty = |v: &Value| serde_json::to_vec_pretty(v).expect("JSON values serialise");
    let mut files = vec![
        (KINEMATICS_FILE, serde_json::to_vec(&kinematics_json(analysis)).expect("JSON values serialise")),
        (SUMMARY_CSV, summary_csv(analysis).into_bytes()),
        (SUMMARY_MD, summary_markdown(analysis, source).into_bytes()),
        (COORDINATION_FILE, pretty(&serde_json::to_value(&analysis.coordination).expect("serialisable"))),
    ];
    if let Some(energetics) = &analysis.energetics {
        files.push((ENERGY_FILE, pretty(&serde_json::to_value(energetics).expect("serialisable"))));
    }
    files.push((HTML_FILE, crate::html::page(analysis, source).into_bytes()));
    write_folder_atomic(dir, &REPORT_FILES, |fresh| {
        files.iter().try_for_each(|(name, bytes)| std::fs::write(fresh.join(name), bytes))
    })
    .map_err(|source| ReportError { path: dir.to_owned(), source })?;
    Ok(files.iter().map(|(name, _)| dir.join(name)).collect())
}

fn filter_json(k: &Kinematics) -> Value {
    json!({"window": k.filter.window, "order": k.filter.order, "method": "Savitzky-Golay least-squares polynomial, shifted windows at the ends"})
}

/// Per-frame kinematics of every joint and the flexion angles.
pub fn kinematics_json(analysis: &Analysis) -> Value {
    let k = &analysis.kinematics;
    let frames: Vec<Value> = (0..k.frames)
        .map(|f| {
            let mut joints = Map::new();
            for joint in Joint::ALL {
                let i = f * JOINT_COUNT + joint.index();
                let (v, speed) = (k.velocities[i], k.speeds[i]);
                let direction = if speed > STILL_SPEED { json!(v.map(|c| c / speed)) } else { Value::Null };
                joints.insert(
                    joint.name().to_string(),
                    json!({
                        "position": k.positions[i],
                        "velocity": v,
                        "speed": speed,
                        "acceleration": k.accelerations[i],
                        "acceleration_magnitude": norm(k.accelerations[i]),
                        "direction": direction,
                    }),
                );
            }
            let angles: Map<String, Value> =
                Angle::ALL.iter().map(|a| (a.name().to_string(), json!(k.angle(f, *a)))).collect();
            json!({"frame": analysis.frame_numbers[f], "time_s": k.time(f), "joints": joints, "angles": angles})
        })
        .collect();
    json!({
        "fps": k.fps,
        "units": {"position": "m", "velocity": "m/s", "speed": "m/s", "acceleration": "m/s^2", "angles": "degrees (0 = straight)"},
        "savitzky_golay": filter_json(k),
        "position": "smoothed by the same filter (derivative order 0)",
        "frames": frames,
    })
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
