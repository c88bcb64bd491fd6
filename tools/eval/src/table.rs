//! Markdown tables of scores.

use crate::harness::{CameraKind, Score};
use std::fmt::Write;

/// One line of a results table.
#[derive(Clone, Debug)]
pub struct Row {
    /// The camera of the views.
    pub camera: CameraKind,
    /// Click noise, pixels.
    pub noise_px: f64,
    /// The method's name as the table shows it.
    pub method: String,
    /// Where its bone lengths came from.
    pub lengths: String,
    /// Where its scale came from.
    pub scale: String,
    /// Its scores, pooled over the views.
    pub score: Score,
}

/// A markdown table: one row per (camera, noise, method, lengths), in the given order.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| camera | noise (px) | method | bone lengths | scale | MPJPE root (mm) | PA-MPJPE (mm) | sign accuracy | accel error (mm/frame²) | frames |\n\
         |---|---:|---|---|---|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let s = &r.score;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1}% | {:.2} | {} |",
            r.camera.name(),
            r.noise_px,
            r.method,
            r.lengths,
            r.scale,
            s.mean_mpjpe_root(),
            s.mean_mpjpe_procrustes(),
            100.0 * s.signs.accuracy(),
            s.mean_accel(),
            s.frames
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::SignTally;

    #[test]
    fn table_converts_sums_to_means_in_mm() {
        let score = Score {
            frames: 4,
            mpjpe_root: 0.2,
            mpjpe_procrustes: 0.1,
            signs: SignTally { correct: 3, counted: 4 },
            accel: 0.003,
            accel_terms: 2,
        };
        let row = Row {
            camera: CameraKind::Pinhole,
            noise_px: 2.0,
            method: "m".into(),
            lengths: "true".into(),
            scale: "true".into(),
            score,
        };
        let table = markdown(&[row]);
        assert!(
            table
                .lines()
                .nth(2)
                .unwrap()
                .starts_with("| pinhole | 2 | m | true | true | 50.0 | 25.0 | 75.0% | 1.50 | 4 |"),
            "{table}"
        );
    }
}
