//! The self-contained HTML report: inline CSS, inline SVG charts and an inline script that
//! draws a turnable 3D stick figure on a canvas. Nothing is fetched from the network.

use crate::kinematics::{Angle, Kinematics};
use crate::svg::{line_chart, timing_chart, Lane, Series, PLOT_BUCKETS};
use crate::Analysis;
use pointlight_skeleton::{Endpoint, Joint, Segment, JOINT_COUNT};
use std::fmt::Write as _;

const LEFT_COLOURS: [&str; 2] = ["#1f77b4", "#2ca02c"];
const RIGHT_COLOURS: [&str; 2] = ["#d62728", "#ff7f0e"];
const CHAIN_COLOURS: [&str; 3] = ["#6a3d9a", "#1f78b4", "#e31a1c"];

/// The joints whose velocity arrows the figure shows (the thesis's Figure 7 extremities).
const EXTREMITIES: [Joint; 4] = [Joint::LeftWrist, Joint::RightWrist, Joint::LeftAnkle, Joint::RightAnkle];

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn times(k: &Kinematics) -> Vec<f64> {
    (0..k.frames).map(|f| k.time(f)).collect()
}

fn speed_chart(k: &Kinematics) -> String {
    let xs = times(k);
    let series: Vec<(Joint, Vec<f64>)> = EXTREMITIES.iter().map(|&j| (j, k.speed_series(j))).collect();
    let colours = [LEFT_COLOURS[0], RIGHT_COLOURS[0], LEFT_COLOURS[1], RIGHT_COLOURS[1]];
    let s: Vec<Series> =
        series.iter().zip(colours).map(|((j, ys), colour)| Series { name: j.name(), colour, ys }).collect();
    line_chart("Speed of the extremities", "time (s)", "speed (m/s)", &xs, &s)
}

fn angle_chart(k: &Kinematics) -> String {
    let xs = times(k);
    let series: Vec<(Angle, Vec<f64>)> = Angle::ALL.iter().map(|&a| (a, k.angle_series(a))).collect();
    let colours = [LEFT_COLOURS[0], RIGHT_COLOURS[0], LEFT_COLOURS[1], RIGHT_COLOURS[1]];
    let s: Vec<Series> =
        series.iter().zip(colours).map(|((a, ys), colour)| Series { name: a.name(), colour, ys }).collect();
    line_chart("Flexion angles", "time (s)", "flexion (degrees, 0 = straight)", &xs, &s)
}

fn energy_chart(analysis: &Analysis) -> Option<String> {
    let e = analysis.energetics.as_ref()?;
    let xs = times(&analysis.kinematics);
    let colours = [LEFT_COLOURS[0], RIGHT_COLOURS[0], LEFT_COLOURS[1], RIGHT_COLOURS[1]];
    let s: Vec<Series> = e
        .limbs
        .iter()
        .zip(colours)
        .map(|(l, colour)| Series { name: l.limb, colour, ys: &l.mechanical_energy_j })
        .collect();
    Some(line_chart("Mechanical energy of each limb", "time (s)", "kinetic + potential (J)", &xs, &s))
}

fn sequence_chart(analysis: &Analysis) -> String {
    let lanes: Vec<Lane> = analysis
        .coordination
        .sequences
        .iter()
        .map(|s| {
            let distal = s.peaks.last().map_or(0.0, |p| p.time_s);
            Lane { name: s.limb, marks: s.peaks.iter().map(|p| (p.joint, (p.time_s - distal) * 1e3)).collect() }
        })
        .collect();
    timing_chart(
        "Peak-speed sequence (proximal → distal)",
        "time of peak speed relative to the distal joint's (ms)",
        &lanes,
        &CHAIN_COLOURS,
    )
}

fn table(out: &mut String, header: &[&str], rows: impl Iterator<Item = Vec<String>>) {
    out.push_str("<table><thead><tr>");
    for h in header {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr></thead><tbody>");
    for row in rows {
        out.push_str("<tr>");
        for cell in row {
            let _ = write!(out, "<td>{}</td>", escape(&cell));
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table>");
}

/// Frames the stick figure holds at most (5 minutes at 30 fps, about 2 MB of page): a longer clip
/// shows every n-th frame.
pub const FIGURE_FRAMES: usize = 9000;

/// The figure's frames are every `figure_step`-th frame of the clip.
fn figure_step(k: &Kinematics) -> usize {
    k.frames.div_ceil(FIGURE_FRAMES).max(1)
}

/// The figure's data: smoothed joint positions, the extremities' velocities and the bones.
fn figure_data(k: &Kinematics) -> String {
    let step = figure_step(k);
    let shown: Vec<usize> = (0..k.frames).step_by(step).collect();
    let mut positions = String::with_capacity(shown.len() * JOINT_COUNT * 3 * 8);
    let mut velocities = String::new();
    for (n, f) in shown.iter().enumerate() {
        for (j, p) in k.positions[f * JOINT_COUNT..(f + 1) * JOINT_COUNT].iter().enumerate() {
            if n + j > 0 {
                positions.push(',');
            }
            let _ = write!(positions, "{:.4},{:.4},{:.4}", p[0], p[1], p[2]);
        }
        for (e, joint) in EXTREMITIES.iter().enumerate() {
            let v = k.velocities[f * JOINT_COUNT + joint.index()];
            if n + e > 0 {
                velocities.push(',');
            }
            let _ = write!(velocities, "{:.4},{:.4},{:.4}", v[0], v[1], v[2]);
        }
    }
    let limb_bones: Vec<String> = Segment::ALL
        .iter()
        .filter_map(|s| match s.endpoints() {
            (Endpoint::Joint(a), Endpoint::Joint(b)) => Some(format!("[{},{}]", a.index(), b.index())),
            _ => None,
        })
        .collect();
    let left: Vec<String> = Joint::ALL.iter().map(|j| (j.index() % 2 == 0).to_string()).collect();
    format!(
        "{{\"fps\":{},\"n\":{},\"step\":{step},\"frames\":{},\"bones\":[{}],\"left\":[{}],\"extremities\":[{}],\"positions\":[{}],\"velocities\":[{}]}}",
        k.fps,
        shown.len(),
        k.frames,
        limb_bones.join(","),
        left.join(","),
        EXTREMITIES.iter().map(|j| j.index().to_string()).collect::<Vec<_>>().join(","),
        positions,
        velocities
    )
}

const STYLE: &str = "body{font-family:sans-serif;margin:24px;color:#222;max-width:1200px}h1{font-size:22px}h2{font-size:18px;margin-top:28px}\
table{border-collapse:collapse;margin:8px 0;font-size:13px}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}\
td:first-child{text-align:left}.charts svg{display:block;margin:10px 0;border:1px solid #ddd}#figure{border:1px solid #ccc;cursor:grab;background:#fbfbfb}\
.controls{margin:6px 0}.note{color:#555;font-size:13px}";

/// Draws the stick figure; the view turns with the mouse (drag), and plays through the frames.
/// The arrows are each extremity's velocity × 0.2 s.
const SCRIPT: &str = r#"
(function () {
  const D = JSON.parse(document.getElementById('figure-data').textContent);
  const canvas = document.getElementById('figure');
  const ctx = canvas.getContext('2d');
  const slider = document.getElementById('frame');
  const play = document.getElementById('play');
  const label = document.getElementById('frame-label');
  slider.max = String(D.n - 1);
  let yaw = 0.6, pitch = 0.25, frame = 0, playing = true, last = null, dragging = null;
  const P = D.positions;
  // The view follows the mid-hip; the scale fits the body's largest reach from it.
  function midHip(f) { const i = f * 36; return [(P[i + 18] + P[i + 21]) / 2, (P[i + 19] + P[i + 22]) / 2, (P[i + 20] + P[i + 23]) / 2]; }
  let radius = 0;
  for (let f = 0; f < D.n; f++) {
    const m = midHip(f);
    for (let j = 0; j < 12; j++) {
      const i = (f * 12 + j) * 3;
      radius = Math.max(radius, Math.hypot(P[i] - m[0], P[i + 1] - m[1], P[i + 2] - m[2]));
    }
  }
  let c = [0, 0, 0];
  const scale = 0.42 * Math.min(canvas.width, canvas.height) / Math.max(radius, 0.1);
  function project(x, y, z) {
    x -= c[0]; y -= c[1]; z -= c[2];
    const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    const x1 = cy * x + sy * z, z1 = -sy * x + cy * z;
    const y1 = cp * y - sp * z1;
    return [canvas.width / 2 + scale * x1, canvas.height / 2 - scale * y1];
  }
  function joint(f, j) { const i = (f * 12 + j) * 3; return [P[i], P[i + 1], P[i + 2]]; }
  function arrow(a, b, colour) {
    ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    const angle = Math.atan2(b[1] - a[1], b[0] - a[0]), h = 8;
    if (Math.hypot(b[0] - a[0], b[1] - a[1]) < 2) return;
    ctx.beginPath(); ctx.moveTo(b[0], b[1]);
    ctx.lineTo(b[0] - h * Math.cos(angle - 0.4), b[1] - h * Math.sin(angle - 0.4));
    ctx.lineTo(b[0] - h * Math.cos(angle + 0.4), b[1] - h * Math.sin(angle + 0.4));
    ctx.closePath(); ctx.fill();
  }
  function draw() {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    c = midHip(frame);
    ctx.strokeStyle = '#ddd'; ctx.lineWidth = 1;
    const floor = Math.min(...Array.from({ length: 12 }, (_, j) => joint(frame, j)[1]));
    for (let g = -4; g <= 4; g++) {
      const s = radius / 4, gx = Math.round(c[0] / s) * s, gz = Math.round(c[2] / s) * s;
      let a = project(gx + g * s, floor, gz - radius), b = project(gx + g * s, floor, gz + radius);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
      a = project(gx - radius, floor, gz + g * s); b = project(gx + radius, floor, gz + g * s);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    }
    const pts = Array.from({ length: 12 }, (_, j) => project(...joint(frame, j)));
    const mid = (a, b) => [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2];
    const hip = project(...mid(joint(frame, 6), joint(frame, 7)));
    const shoulder = project(...mid(joint(frame, 0), joint(frame, 1)));
    ctx.lineWidth = 4; ctx.strokeStyle = '#555';
    ctx.beginPath(); ctx.moveTo(hip[0], hip[1]); ctx.lineTo(shoulder[0], shoulder[1]); ctx.stroke();
    for (const [a, b] of D.bones) {
      ctx.strokeStyle = D.left[a] && D.left[b] ? '#1f77b4' : (!D.left[a] && !D.left[b] ? '#d62728' : '#555');
      ctx.beginPath(); ctx.moveTo(pts[a][0], pts[a][1]); ctx.lineTo(pts[b][0], pts[b][1]); ctx.stroke();
    }
    ctx.fillStyle = '#222';
    for (const p of pts) { ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 2 * Math.PI); ctx.fill(); }
    D.extremities.forEach((j, e) => {
      const p = joint(frame, j), i = (frame * D.extremities.length + e) * 3, V = D.velocities;
      const tip = [p[0] + 0.2 * V[i], p[1] + 0.2 * V[i + 1], p[2] + 0.2 * V[i + 2]];
      arrow(project(...p), project(...tip), '#2a9d8f');
    });
    slider.value = String(frame);
    label.textContent = 'frame ' + (frame * D.step + 1) + ' / ' + D.frames + ', t = ' + (frame * D.step / D.fps).toFixed(2) + ' s';
    document.body.dataset.figure = 'drawn';
  }
  function tick(now) {
    if (playing && last !== null) {
      const steps = Math.floor((now - last) * D.fps / D.step / 1000);
      if (steps > 0) { frame = (frame + steps) % D.n; last += steps * D.step * 1000 / D.fps; draw(); }
    } else { last = now; }
    requestAnimationFrame(tick);
  }
  canvas.addEventListener('mousedown', e => { dragging = [e.clientX, e.clientY]; canvas.style.cursor = 'grabbing'; });
  window.addEventListener('mouseup', () => { dragging = null; canvas.style.cursor = 'grab'; });
  window.addEventListener('mousemove', e => {
    if (!dragging) return;
    yaw += (e.clientX - dragging[0]) * 0.01;
    pitch = Math.max(-1.5, Math.min(1.5, pitch + (e.clientY - dragging[1]) * 0.01));
    dragging = [e.clientX, e.clientY];
    draw();
  });
  slider.addEventListener('input', () => { frame = Number(slider.value); draw(); });
  play.addEventListener('click', () => { playing = !playing; play.textContent = playing ? 'Pause' : 'Play'; last = null; });
  draw();
  requestAnimationFrame(tick);
})();
"#;

pub fn page(analysis: &Analysis, source: &str) -> String {
    let k = &analysis.kinematics;
    let mut out = String::with_capacity(1 << 16);
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Motion report: {src}</title><style>{STYLE}</style></head><body>\
<h1>Motion report: {src}</h1><p class=\"note\">{} frames at {:.3} fps ({:.2} s). Derivatives by a Savitzky–Golay filter, window {} samples, order {}.</p>",
        k.frames,
        k.fps,
        k.frames as f64 / k.fps,
        k.filter.window,
        k.filter.order,
        src = escape(source)
    );
    let step = figure_step(k);
    let every = if step > 1 { format!(" It shows one frame in {step} of the {}.", k.frames) } else { String::new() };
    let _ = write!(out, "<h2>Stick figure</h2><p class=\"note\">Drag to turn the view. Arrows: velocity of the wrists and ankles (length = 0.2 s of travel).{every}</p>");
    out.push_str("<canvas id=\"figure\" width=\"640\" height=\"480\"></canvas><div class=\"controls\"><button id=\"play\" type=\"button\">Pause</button> <input id=\"frame\" type=\"range\" min=\"0\" value=\"0\" style=\"width:480px\"> <span id=\"frame-label\"></span></div>");
    out.push_str("<h2>Charts</h2>");
    if k.frames > 2 * PLOT_BUCKETS {
        let _ = write!(
            out,
            "<p class=\"note\">Each curve is drawn through the lowest and highest value of each of {PLOT_BUCKETS} equal stretches of the {} frames.</p>",
            k.frames
        );
    }
    out.push_str("<div class=\"charts\">");
    out.push_str(&speed_chart(k));
    out.push_str(&angle_chart(k));
    out.push_str(&sequence_chart(analysis));
    if let Some(chart) = energy_chart(analysis) {
        out.push_str(&chart);
    }
    out.push_str("</div><h2>Joint speed</h2>");
    table(
        &mut out,
        &["joint", "peak (m/s)", "at frame", "at time (s)", "mean (m/s)"],
        analysis.summary.joints.iter().map(|j| {
            vec![
                j.joint.to_string(),
                format!("{:.2}", j.peak_speed_m_s),
                analysis.frame_numbers[j.peak_index].to_string(),
                format!("{:.3}", j.peak_time_s),
                format!("{:.2}", j.mean_speed_m_s),
            ]
        }),
    );
    out.push_str("<h2>Range of motion</h2>");
    table(
        &mut out,
        &["angle", "min (°)", "max (°)", "range (°)", "mean (°)"],
        analysis.summary.angles.iter().map(|a| {
            vec![
                a.angle.to_string(),
                format!("{:.1}", a.min_deg),
                format!("{:.1}", a.max_deg),
                format!("{:.1}", a.range_deg),
                format!("{:.1}", a.mean_deg),
            ]
        }),
    );
    let _ = write!(
        out,
        "<h2>Coordination</h2><p class=\"note\">Peak speeds within {} s of the distal joint's peak.</p>",
        analysis.coordination.peak_window_s
    );
    table(
        &mut out,
        &["limb", "order of peaks", "lags along the chain (ms)", "proximal to distal"],
        analysis.coordination.sequences.iter().map(|s| {
            let lags: Vec<String> = s.lags_s.iter().map(|l| format!("{:+.0}", l * 1e3)).collect();
            vec![
                s.limb.to_string(),
                s.order.join(" → "),
                lags.join(", "),
                if s.proximal_to_distal { "yes" } else { "no" }.to_string(),
            ]
        }),
    );
    out.push_str("<p class=\"note\">Left-right symmetry: cross-correlation of the two sides; a positive lag means the right side follows the left.</p>");
    table(
        &mut out,
        &["signal", "lag (s)", "correlation at lag", "correlation at 0"],
        analysis.coordination.symmetry.iter().map(|s| {
            vec![
                s.pair.clone(),
                format!("{:+.3}", s.lag_s),
                format!("{:.3}", s.correlation_at_lag),
                format!("{:.3}", s.correlation_at_zero),
            ]
        }),
    );
    if let Some(e) = &analysis.energetics {
        let _ = write!(
            out,
            "<h2>Energy and work</h2><p class=\"note\">Body mass {} kg. {}. {}.</p>",
            e.body_mass_kg,
            escape(e.table),
            escape(e.work_definition)
        );
        table(
            &mut out,
            &["limb", "positive work (J)", "negative work (J)"],
            e.limbs.iter().map(|l| {
                vec![l.limb.to_string(), format!("{:.2}", l.positive_work_j), format!("{:.2}", l.negative_work_j)]
            }),
        );
    }
    let _ = writeln!(
        out,
        "<script type=\"application/json\" id=\"figure-data\">{}</script><script>{SCRIPT}</script></body></html>",
        figure_data(k)
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{analyze, Options, SavGol};
    use pointlight_skeleton::pose3d::Document;
    use pointlight_skeleton::{Pose, Sequence};

    /// Three times as many frames as the figure holds: the page keeps one frame in four and at
    /// most 2 × PLOT_BUCKETS points a curve, so its size does not grow with the clip.
    #[test]
    fn a_long_clips_page_is_bounded() {
        let n = 3 * FIGURE_FRAMES + 1;
        let frames = (0..n)
            .map(|i| {
                let t = i as f64 / 30.0;
                Pose::new(std::array::from_fn(|j| {
                    let swing = (std::f64::consts::TAU * t + j as f64).sin();
                    [0.1 * j as f64 + 0.2 * swing, 1.0 + 0.05 * (j % 3) as f64, 0.3 * swing * swing]
                }))
            })
            .collect();
        let document = Document::from_sequence(&Sequence { fps: 30.0, frames });
        let analysis =
            analyze(&document, Options { filter: SavGol::new(11, 3).unwrap(), body_mass_kg: Some(70.0) }).unwrap();
        let html = page(&analysis, "long");
        assert!(html.len() < 4_000_000, "{} bytes", html.len());
        let data = html.split("id=\"figure-data\">").nth(1).unwrap().split("</script>").next().unwrap();
        let data: serde_json::Value = serde_json::from_str(data).unwrap();
        let shown = n.div_ceil(4);
        assert_eq!(
            (data["n"].as_u64(), data["step"].as_u64(), data["frames"].as_u64()),
            (Some(shown as u64), Some(4), Some(n as u64))
        );
        assert_eq!(data["positions"].as_array().unwrap().len(), shown * JOINT_COUNT * 3);
        assert_eq!(data["velocities"].as_array().unwrap().len(), shown * EXTREMITIES.len() * 3);
        let curves: Vec<&str> = html.split("<polyline fill=\"none\" stroke=\"#").skip(1).collect();
        assert!(curves.len() >= 12, "speed, angle and energy curves");
        for curve in curves {
            let points = curve.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
            assert!(points.split(' ').count() <= 2 * PLOT_BUCKETS);
        }
        assert!(html.contains("one frame in 4 of the 27001"));
    }
}
