//! The self-contained HTML report: inline CSS, inline SVG charts and an inline script
//! (`assets/`) that draws a turnable 3D stick figure on a canvas, moves a time cursor over the
//! charts and shows their values under the pointer. Nothing is fetched from the network.

use crate::angles::Angle;
use crate::kinematics::Kinematics;
use crate::svg::{line_chart, timing_chart, Lane, Series, PLOT_BUCKETS};
use crate::{readable as label, Analysis};
use pointlight_skeleton::{Endpoint, Joint, Segment, JOINT_COUNT};
use std::fmt::Write as _;

/// The side colours of the annotate page (`--left`, `--right`, `--centre` in both style sheets).
const LEFT: &str = "#1f77b4";
const RIGHT: &str = "#d62728";
const CENTRE: &str = "#555555";

const STYLE: &str = include_str!("../assets/report.css");
const SCRIPT: &str = include_str!("../assets/report.js");
/// "term|definition" lines (and `#` comments): the report's definitions, shared with summary.md.
pub const DEFINITIONS: &str = include_str!("../assets/definitions.txt");

/// The definitions as (term, text) pairs.
pub fn definitions() -> impl Iterator<Item = (&'static str, &'static str)> {
    DEFINITIONS.lines().filter(|l| !l.starts_with('#') && !l.is_empty()).filter_map(|l| l.split_once('|'))
}

/// The joints whose velocity arrows the figure shows (the thesis's Figure 7 extremities).
const EXTREMITIES: [Joint; 4] = [Joint::LeftWrist, Joint::RightWrist, Joint::LeftAnkle, Joint::RightAnkle];

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn times(k: &Kinematics) -> Vec<f64> {
    (0..k.frames).map(|f| k.time(f)).collect()
}

/// One chart's curves: the label, colour, dashing and values of each, and the values' unit.
struct Chart {
    title: &'static str,
    y_label: &'static str,
    unit: &'static str,
    curves: Vec<(String, &'static str, bool, Vec<f64>)>,
}

/// Left blue and right red (the first pair solid, the second dashed); the trunk's in the centre grey.
fn side_colour(name: &str) -> &'static str {
    if name.starts_with("left") {
        LEFT
    } else if name.starts_with("right") {
        RIGHT
    } else {
        CENTRE
    }
}

fn charts(analysis: &Analysis) -> Vec<Chart> {
    let k = &analysis.kinematics;
    let joints = |js: [Joint; 4]| {
        js.iter()
            .enumerate()
            .map(|(i, &j)| (label(j.name()), side_colour(j.name()), i >= 2, k.speed_series(j)))
            .collect()
    };
    // The chart's title names what the curves share ("flexion", "shoulder"), so a curve's legend
    // is the rest of its label: "left elbow", "left flexion".
    let angles = |a: [Angle; 4], shared: &str| {
        a.iter()
            .enumerate()
            .map(|(i, &a)| (label(a.name()).replace(shared, ""), side_colour(a.name()), i >= 2, k.angle_series(a)))
            .collect()
    };
    use Angle::*;
    let mut charts = vec![
        Chart {
            title: "Speed of the wrists and ankles",
            y_label: "speed (m/s)",
            unit: "m/s",
            curves: joints(EXTREMITIES),
        },
        Chart {
            title: "Elbow and knee flexion (0° = straight)",
            y_label: "flexion (°)",
            unit: "°",
            curves: angles([LeftElbow, RightElbow, LeftKnee, RightKnee], " flexion"),
        },
        Chart {
            title: "Shoulders, relative to the trunk",
            y_label: "angle (°)",
            unit: "°",
            curves: angles(
                [LeftShoulderFlexion, RightShoulderFlexion, LeftShoulderAbduction, RightShoulderAbduction],
                " shoulder",
            ),
        },
        Chart {
            title: "Hips, relative to the trunk",
            y_label: "angle (°)",
            unit: "°",
            curves: angles([LeftHipFlexion, RightHipFlexion, LeftHipAbduction, RightHipAbduction], " hip"),
        },
        Chart {
            title: "Trunk lean (from the file's vertical) and X-factor",
            y_label: "angle (°)",
            unit: "°",
            curves: [TrunkLean, XFactor]
                .iter()
                .enumerate()
                .map(|(i, &a)| (label(a.name()), CENTRE, i == 1, k.angle_series(a)))
                .collect(),
        },
    ];
    if let Some(e) = &analysis.energetics {
        charts.push(Chart {
            title: "Mechanical energy of each limb",
            y_label: "kinetic + potential (J)",
            unit: "J",
            curves: e
                .limbs
                .iter()
                .enumerate()
                .map(|(i, l)| (label(l.limb), side_colour(l.limb), i >= 2, l.mechanical_energy_j.clone()))
                .collect(),
        });
    }
    charts
}

fn chart_svg(chart: &Chart, index: usize, xs: &[f64]) -> String {
    let series: Vec<Series> =
        chart.curves.iter().map(|(name, colour, dashed, ys)| Series { name, colour, dashed: *dashed, ys }).collect();
    line_chart(chart.title, "time (s)", chart.y_label, xs, &series, index)
}

/// The charts' values at the figure's frames, for the values shown under the pointer.
fn chart_data(charts: &[Chart], shown: &[usize]) -> String {
    let mut out = String::from("[");
    for (c, chart) in charts.iter().enumerate() {
        let _ = write!(out, "{}{{\"unit\":\"{}\",\"curves\":[", if c > 0 { "," } else { "" }, chart.unit);
        for (i, (name, colour, dashed, ys)) in chart.curves.iter().enumerate() {
            let _ = write!(
                out,
                "{}{{\"name\":\"{name}\",\"colour\":\"{colour}\",\"dashed\":{dashed},\"ys\":[",
                if i > 0 { "," } else { "" }
            );
            for (n, &f) in shown.iter().enumerate() {
                let _ = write!(out, "{}{:.3}", if n > 0 { "," } else { "" }, ys[f]);
            }
            out.push_str("]}");
        }
        out.push_str("]}");
    }
    out.push(']');
    out
}

fn sequence_chart(analysis: &Analysis) -> String {
    let lanes: Vec<Lane> = analysis
        .coordination
        .sequences
        .iter()
        .map(|s| {
            let distal = s.peaks.last().map_or(0.0, |p| p.time_s);
            Lane {
                name: s.limb,
                colour: side_colour(s.limb),
                marks: s
                    .peaks
                    .iter()
                    .map(|p| {
                        let relative = (p.time_s - distal) * 1e3;
                        let what = if p.is_peak { "fastest" } else { "fastest, but no peak" };
                        let tip = format!(
                            "{}: {what} at frame {} ({relative:+.0} ms), {:.2} m/s",
                            label(p.joint),
                            p.frame,
                            p.speed_m_s
                        );
                        (relative, p.is_peak, escape(&tip))
                    })
                    .collect(),
                verdict: match s.proximal_to_distal {
                    Some(true) => "proximal to distal",
                    Some(false) => "out of order",
                    None => "cannot be judged",
                },
            }
        })
        .collect();
    let names: Vec<String> = lanes.iter().map(|l| label(l.name)).collect();
    let lanes: Vec<Lane> = lanes.into_iter().zip(&names).map(|(l, name)| Lane { name, ..l }).collect();
    timing_chart("Peak-speed sequence", "time of the fastest frame relative to the distal joint's (ms)", &lanes)
}

fn table(out: &mut String, header: &[&str], rows: impl Iterator<Item = Vec<String>>) {
    out.push_str("<div class=\"scroll\"><table><thead><tr>");
    for h in header {
        let _ = write!(out, "<th>{}</th>", escape(h));
    }
    out.push_str("</tr></thead><tbody>");
    for row in rows {
        out.push_str("<tr>");
        for cell in row {
            // Numbers (and lists of lags) line up on the right, words on the left.
            let numeric = cell.split(", ").all(|v| v.parse::<f64>().is_ok() || v == "–");
            let _ = write!(out, "<td{}>{}</td>", if numeric { " class=\"num\"" } else { "" }, escape(&cell));
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table></div>");
}

/// Frames the stick figure holds at most (5 minutes at 30 fps, about 2 MB of page): a longer clip
/// shows every n-th frame.
pub const FIGURE_FRAMES: usize = 9000;

/// The figure's frames are every `figure_step`-th frame of the clip.
fn figure_step(k: &Kinematics) -> usize {
    k.frames.div_ceil(FIGURE_FRAMES).max(1)
}

/// The figure's data: smoothed joint positions, the extremities' velocities, the bones, the
/// pose3d frame numbers, and the charts' values at the same frames.
fn figure_data(analysis: &Analysis, charts: &[Chart]) -> String {
    let k = &analysis.kinematics;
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
    let numbers: Vec<String> = shown.iter().map(|&f| analysis.frame_numbers[f].to_string()).collect();
    format!(
        "{{\"fps\":{},\"n\":{},\"step\":{step},\"frames\":{},\"numbers\":[{}],\"bones\":[{}],\"left\":[{}],\"extremities\":[{}],\"positions\":[{}],\"velocities\":[{}],\"charts\":{}}}",
        k.fps,
        shown.len(),
        k.frames,
        numbers.join(","),
        limb_bones.join(","),
        left.join(","),
        EXTREMITIES.iter().map(|j| j.index().to_string()).collect::<Vec<_>>().join(","),
        positions,
        velocities,
        chart_data(charts, &shown)
    )
}

pub fn page(analysis: &Analysis, source: &str) -> String {
    let k = &analysis.kinematics;
    let first = analysis.frame_numbers.first().copied().unwrap_or(0);
    let last = analysis.frame_numbers.last().copied().unwrap_or(0);
    let mut out = String::with_capacity(1 << 16);
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>Motion report: {src}</title><style>{STYLE}</style></head><body>\
<h1>Motion report: {src}</h1><p class=\"note\">{} frames at {:.3} fps ({:.2} s), numbered {first} to {last} as in the motion file (every table, chart and the figure use these numbers). Speeds and accelerations come from a smoothing fit over {} frames (a Savitzky–Golay filter of order {}).</p>",
        k.frames,
        k.fps,
        k.frames as f64 / k.fps,
        k.filter.window,
        k.filter.order,
        src = escape(source)
    );
    if let Some(note) = analysis.reconstructed_note() {
        let _ = write!(out, "<p class=\"note\" id=\"reconstructed\">{}</p>", escape(&note));
    }
    let step = figure_step(k);
    let every = if step > 1 { format!(" It shows one frame in {step} of the {}.", k.frames) } else { String::new() };
    let _ = write!(out, "<h2>Stick figure</h2><p class=\"note\">Drag to turn the view, wheel to zoom. Arrows: velocity of the wrists and ankles (length = 0.2 s of travel). Left and right are the person's own.{every}</p>");
    out.push_str("<div class=\"legend\" id=\"figure-legend\"><span><i class=\"swatch left\"></i>left</span><span><i class=\"swatch right\"></i>right</span><span><i class=\"swatch centre\"></i>trunk and girdles</span><span><i class=\"swatch head\"></i>head (drawn, not tracked)</span><span><i class=\"swatch velocity\"></i>velocity</span></div>");
    out.push_str("<canvas id=\"figure\" width=\"640\" height=\"480\"></canvas><div class=\"controls\"><button id=\"play\" type=\"button\">Pause</button><input id=\"frame\" type=\"range\" min=\"0\" value=\"0\" aria-label=\"frame\"><span id=\"frame-label\"></span></div>");
    out.push_str("<h2>Charts</h2><p class=\"note\">The vertical line is the figure's frame; point at a chart to read its values, click to show that frame.</p>");
    if k.frames > 2 * PLOT_BUCKETS {
        let _ = write!(
            out,
            "<p class=\"note\">Each curve is drawn through the lowest and highest value of each of {PLOT_BUCKETS} equal stretches of the {} frames.</p>",
            k.frames
        );
    }
    let charts = charts(analysis);
    let xs = times(k);
    out.push_str("<div class=\"charts\">");
    for (i, chart) in charts.iter().enumerate() {
        out.push_str(&chart_svg(chart, i, &xs));
    }
    out.push_str(&sequence_chart(analysis));
    out.push_str("</div><h2>Joint speed</h2>");
    let interior = k.interior();
    let _ = write!(
        out,
        "<p class=\"note\">Peaks away from the first and last {} frames, where the filter sees one side only.</p>",
        interior.start
    );
    table(
        &mut out,
        &["joint", "peak (m/s)", "at frame", "at time (s)", "mean (m/s)"],
        analysis.summary.joints.iter().map(|j| {
            vec![
                label(j.joint),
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
                label(a.angle),
                format!("{:.1}", a.min_deg),
                format!("{:.1}", a.max_deg),
                format!("{:.1}", a.range_deg),
                format!("{:.1}", a.mean_deg),
            ]
        }),
    );
    let _ = write!(
        out,
        "<h2>Coordination</h2><p class=\"note\">Peak speeds within {} s of the distal joint's peak, away from the clip's first and last {} frames.</p>",
        analysis.coordination.peak_window_s, interior.start
    );
    table(
        &mut out,
        &["limb", "order of peaks (in time)", "lag of each peak after the one before (ms)", "proximal to distal"],
        analysis.coordination.sequences.iter().map(|s| {
            let order: Vec<String> = s.order.iter().map(|j| label(j)).collect();
            vec![label(s.limb), order.join(" → "), s.lags_ms(), s.verdict()]
        }),
    );
    let _ = write!(out, "<p class=\"note\">{}</p>", escape(crate::coordination::PROXIMAL_TO_DISTAL_NOTE));
    out.push_str("<p class=\"note\">Left-right symmetry: cross-correlation of the two sides; a positive lag means the right side follows the left.</p>");
    table(
        &mut out,
        &["signal", "lag (s)", "correlation at lag", "correlation at 0"],
        analysis.coordination.symmetry.iter().map(|s| {
            vec![
                label(&s.pair),
                format!("{:+.3}", s.lag_s),
                format!("{:.3}", s.correlation_at_lag),
                format!("{:.3}", s.correlation_at_zero),
            ]
        }),
    );
    out.push_str("<h2>Gait</h2>");
    let g = &analysis.gait;
    match (&g.measures, &g.not_judged) {
        (Some(m), _) => {
            table(
                &mut out,
                &[
                    "kind",
                    "steps",
                    "cadence (steps/min)",
                    "stride length (m)",
                    "stride time (s)",
                    "stance (% of stride)",
                ],
                std::iter::once(vec![
                    m.kind.to_string(),
                    m.steps.to_string(),
                    format!("{:.1}", m.cadence_steps_per_min),
                    format!("{:.2}", m.stride_length_m),
                    format!("{:.3}", m.stride_time_s),
                    format!("{:.1}", m.stance_percent),
                ]),
            );
            if let Some(note) = crate::gait::unnamed_note(m) {
                let _ = write!(out, "<p class=\"note\" id=\"gait-unnamed\">{}</p>", escape(&note));
            }
        }
        (None, reason) => {
            let _ = write!(
                out,
                "<p id=\"gait-verdict\">No gait measures: {}.</p>",
                escape(reason.as_deref().unwrap_or("cannot be judged"))
            );
        }
    }
    if !g.contacts.is_empty() {
        let contacts: Vec<String> =
            g.contacts.iter().map(|c| format!("{} {}", c.foot, analysis.frame_numbers[c.index])).collect();
        let _ = write!(out, "<p class=\"note\">Foot contacts (foot, frame): {}.</p>", contacts.join(", "));
    }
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
            e.limbs
                .iter()
                .map(|l| vec![label(l.limb), format!("{:.2}", l.positive_work_j), format!("{:.2}", l.negative_work_j)]),
        );
    }
    out.push_str("<h2>Definitions</h2><dl class=\"definitions\">");
    for (term, text) in definitions() {
        let _ = write!(out, "<dt>{}</dt><dd>{}</dd>", escape(term), escape(text));
    }
    out.push_str("</dl><p class=\"note\">Per-frame values: joints.csv (one row per frame and joint), frames.csv (one row per frame: the angles, and the limbs' energies with a body mass), kinematics.json.</p>");
    let _ = writeln!(
        out,
        "<div id=\"tooltip\"></div><script type=\"application/json\" id=\"figure-data\">{}</script><script>{SCRIPT}</script></body></html>",
        figure_data(analysis, &charts)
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
