//! CSV files exchanged with the external learned baseline (`scripts/mlp_baseline.py`).
//!
//! Pairs file (one row per frame): `clip,frame,` then u, v of the 12 joints (pixels, canonical
//! order), then x, y, z of the 12 joints (metres, camera frame, mid-hip at the origin).
//! Predictions file: a header, then x, y, z of the 12 joints per row, rows in the pairs file's order.

use crate::harness::View;
use pointlight_skeleton::{Joint, Pose, JOINT_COUNT};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A predictions file that cannot be used, with the line at fault.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ExchangeError {
    /// The predictions file.
    pub path: PathBuf,
    /// 1-based line, where the fault has one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// Writes the 2D–3D pairs of `views` (clicks and truth).
pub fn write_pairs(views: &[View], out: &mut dyn Write) -> std::io::Result<()> {
    let mut header = vec!["clip".to_string(), "frame".to_string()];
    header.extend(Joint::ALL.iter().flat_map(|j| ["u", "v"].map(|c| format!("{c}_{}", j.name()))));
    header.extend(xyz_header());
    writeln!(out, "{}", header.join(","))?;
    for view in views {
        for (i, (clicks, truth)) in view.clicks.iter().zip(&view.truth).enumerate() {
            let mut row = vec![view.label.clone(), i.to_string()];
            row.extend(clicks.iter().flatten().map(|v| v.to_string()));
            row.extend(truth.points.iter().flatten().map(|v| v.to_string()));
            writeln!(out, "{}", row.join(","))?;
        }
    }
    Ok(())
}

/// The predictions header: `x_left_shoulder,y_left_shoulder,z_left_shoulder,...`.
pub fn xyz_header() -> Vec<String> {
    Joint::ALL.iter().flat_map(|j| ["x", "y", "z"].map(|c| format!("{c}_{}", j.name()))).collect()
}

/// Reads `expected` predicted poses; the header must be [`xyz_header`].
pub fn read_predictions(path: &Path, expected: usize) -> Result<Vec<Pose>, ExchangeError> {
    let err = |line: Option<usize>, message: String| ExchangeError { path: path.to_owned(), line, message };
    let text = pointlight_fileio::input::read_text(path, pointlight_fileio::input::Content::Text)
        .map_err(|e| err(None, e.to_string()))?;
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| err(Some(1), "empty file: expected a header".into()))?;
    if header.split(',').map(str::trim).ne(xyz_header().iter().map(String::as_str)) {
        return Err(err(Some(1), "header must list x_, y_, z_ of the 12 joints in canonical order".into()));
    }
    let mut poses = Vec::with_capacity(expected);
    for (i, line) in lines.enumerate() {
        let line_no = i + 2;
        let values: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>().map_err(|e| err(Some(line_no), format!("{v:?} is not a number: {e}"))))
            .collect::<Result<_, _>>()?;
        if values.len() != 3 * JOINT_COUNT {
            return Err(err(Some(line_no), format!("expected {} values, got {}", 3 * JOINT_COUNT, values.len())));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(err(Some(line_no), "non-finite value".into()));
        }
        let mut points = [[0.0; 3]; JOINT_COUNT];
        for (j, p) in points.iter_mut().enumerate() {
            *p = [values[3 * j], values[3 * j + 1], values[3 * j + 2]];
        }
        poses.push(Pose::new(points));
    }
    if poses.len() != expected {
        return Err(err(
            None,
            format!("expected {expected} prediction rows (one per test frame), got {}", poses.len()),
        ));
    }
    Ok(poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, text: &str) -> PathBuf {
        let path = dir.join("pred.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn predictions_round_trip_and_bad_rows_name_their_line() {
        let dir = tempfile::tempdir().unwrap();
        let row: Vec<String> = (0..36).map(|i| (i as f64 * 0.25).to_string()).collect();
        let good = format!("{}\n{}\n{}\n", xyz_header().join(","), row.join(","), row.join(","));
        let poses = read_predictions(&write(dir.path(), &good), 2).unwrap();
        assert_eq!(poses[1].points[2], [1.5, 1.75, 2.0]);
        let e = read_predictions(&write(dir.path(), &good), 3).unwrap_err();
        assert!(e.to_string().contains("expected 3 prediction rows"), "{e}");
        let short = format!("{}\n{}\n{}\n", xyz_header().join(","), row.join(","), row[..35].join(","));
        let e = read_predictions(&write(dir.path(), &short), 2).unwrap_err();
        assert_eq!(e.line, Some(3));
        let nan = good.replacen("0.25", "NaN", 1);
        assert_eq!(read_predictions(&write(dir.path(), &nan), 2).unwrap_err().line, Some(2));
        let e = read_predictions(&write(dir.path(), "a,b\n"), 0).unwrap_err();
        assert_eq!(e.line, Some(1));
    }
}
