//! Small SVG charts written by hand: text is plain `<text>` in the page's font, so the report
//! needs no font files, no plotting runtime and no network.

use std::fmt::Write;

/// One curve of a line chart.
pub struct Series<'a> {
    pub name: &'a str,
    pub colour: &'a str,
    /// Drawn dashed (the second curve of a side).
    pub dashed: bool,
    pub ys: &'a [f64],
}

const WIDTH: f64 = 760.0;
const HEIGHT: f64 = 300.0;
const LEFT: f64 = 64.0;
const RIGHT: f64 = 150.0;
const TOP: f64 = 34.0;
const BOTTOM: f64 = 46.0;

/// "Nice" tick values (1, 2 or 5 × 10^k apart) covering `[lo, hi]`.
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * magnitude).find(|s| *s >= raw).unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

struct Frame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    fn x(&self, v: f64) -> f64 {
        LEFT + (v - self.x0) / (self.x1 - self.x0) * (WIDTH - LEFT - RIGHT)
    }
    fn y(&self, v: f64) -> f64 {
        HEIGHT - BOTTOM - (v - self.y0) / (self.y1 - self.y0) * (HEIGHT - TOP - BOTTOM)
    }
}

/// The plot area's left and right edges in the chart's own units, for the page's script.
fn axes(out: &mut String, title: &str, x_label: &str, y_label: &str, frame: &Frame, chart: usize) {
    let _ = write!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" height="{HEIGHT}" role="img" aria-label="{title}" class="linked" data-chart="{chart}" data-x0="{}" data-x1="{}" data-left="{LEFT}" data-right="{}" data-top="{TOP}" data-bottom="{}">"#,
        frame.x0,
        frame.x1,
        WIDTH - RIGHT,
        HEIGHT - BOTTOM
    );
    let _ = write!(
        out,
        r#"<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/><text x="{}" y="20" font-size="15" font-weight="bold" text-anchor="middle">{title}</text>"#,
        WIDTH / 2.0
    );
    for t in ticks(frame.y0, frame.y1, 5) {
        let y = frame.y(t);
        let _ = write!(
            out,
            r##"<line x1="{LEFT}" x2="{}" y1="{y:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
            WIDTH - RIGHT,
            LEFT - 6.0,
            y + 4.0,
            label(t)
        );
    }
    for t in ticks(frame.x0, frame.x1, 8) {
        let x = frame.x(t);
        let _ = write!(
            out,
            r##"<line x1="{x:.1}" x2="{x:.1}" y1="{TOP}" y2="{}" stroke="#eee"/><text x="{x:.1}" y="{}" font-size="11" text-anchor="middle">{}</text>"##,
            HEIGHT - BOTTOM,
            HEIGHT - BOTTOM + 16.0,
            label(t)
        );
    }
    let _ = write!(
        out,
        r##"<rect x="{LEFT}" y="{TOP}" width="{}" height="{}" fill="none" stroke="#444"/>"##,
        WIDTH - LEFT - RIGHT,
        HEIGHT - TOP - BOTTOM
    );
    let _ = write!(
        out,
        r#"<text x="{}" y="{}" font-size="12" text-anchor="middle">{x_label}</text>"#,
        LEFT + (WIDTH - LEFT - RIGHT) / 2.0,
        HEIGHT - 8.0
    );
    let _ = write!(
        out,
        r#"<text transform="translate(16 {}) rotate(-90)" font-size="12" text-anchor="middle">{y_label}</text>"#,
        TOP + (HEIGHT - TOP - BOTTOM) / 2.0
    );
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

/// Columns of a chart's plot area in which a long series keeps its lowest and highest sample:
/// about one per pixel, so that the line drawn looks as with every sample, at a bounded size.
pub const PLOT_BUCKETS: usize = 600;

/// The samples of `ys` a chart draws, in order: all of them up to 2 × `buckets`, else the first
/// lowest and the first highest of each of `buckets` equal runs.
pub fn envelope(ys: &[f64], buckets: usize) -> Vec<usize> {
    let n = ys.len();
    if n <= 2 * buckets {
        return (0..n).collect();
    }
    let mut kept = Vec::with_capacity(2 * buckets);
    for b in 0..buckets {
        let (from, to) = (b * n / buckets, (b + 1) * n / buckets);
        let (mut low, mut high) = (from, from);
        for i in from..to {
            if ys[i] < ys[low] {
                low = i;
            }
            if ys[i] > ys[high] {
                high = i;
            }
        }
        kept.push(low.min(high));
        if low != high {
            kept.push(low.max(high));
        }
    }
    kept
}

/// A line chart of `series` sampled at `xs`, with a legend on the right and a time cursor (a
/// hidden line the page's script moves); `chart` is its index in the page's chart data.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, xs: &[f64], series: &[Series], chart: usize) -> String {
    let (x0, x1) = range(xs.iter().copied());
    let (lo, hi) = range(series.iter().flat_map(|s| s.ys.iter().copied()));
    let pad = 0.05 * (hi - lo);
    let frame = Frame { x0, x1, y0: if lo >= 0.0 && lo - pad < 0.0 { 0.0 } else { lo - pad }, y1: hi + pad };
    let mut out = String::new();
    axes(&mut out, title, x_label, y_label, &frame, chart);
    for (i, s) in series.iter().enumerate() {
        let dash = if s.dashed { r#" stroke-dasharray="6 3""# } else { "" };
        let mut points = String::new();
        for i in envelope(&s.ys[..xs.len().min(s.ys.len())], PLOT_BUCKETS) {
            let _ = write!(points, "{:.1},{:.1} ", frame.x(xs[i]), frame.y(s.ys[i]));
        }
        let _ = write!(
            out,
            r#"<polyline fill="none" stroke="{}" stroke-width="1.6"{dash} points="{}"/>"#,
            s.colour,
            points.trim_end()
        );
        let ly = TOP + 10.0 + 18.0 * i as f64;
        let lx = WIDTH - RIGHT + 12.0;
        let _ = write!(
            out,
            r#"<line x1="{lx}" x2="{}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="3"{dash}/><text x="{}" y="{}" font-size="11">{}</text>"#,
            lx + 18.0,
            s.colour,
            lx + 24.0,
            ly + 4.0,
            s.name
        );
    }
    let _ = write!(
        out,
        r##"<line class="cursor" x1="{LEFT}" x2="{LEFT}" y1="{TOP}" y2="{}" stroke="#222" stroke-width="1" visibility="hidden"/>"##,
        HEIGHT - BOTTOM
    );
    out.push_str("</svg>");
    out
}

/// One lane of the peak-timing chart: a limb, its colour, the times of its joints' fastest
/// frames (proximal first) and whether each is a peak, and a word on its order.
pub struct Lane<'a> {
    pub name: &'a str,
    pub colour: &'a str,
    /// Each mark's time, whether it is a peak, and what the pointer shows over it (escaped).
    pub marks: Vec<(f64, bool, String)>,
    pub verdict: &'a str,
}

/// The marks' shapes, proximal to distal, and what they stand for in the legend.
const SHAPES: [(&str, &str); 3] =
    [("circle", "shoulder / hip"), ("square", "elbow / knee"), ("triangle", "wrist / ankle")];

fn shape(out: &mut String, kind: &str, x: f64, y: f64, colour: &str, filled: bool) {
    let fill = if filled { colour } else { "white" };
    let style = format!(r#"fill="{fill}" stroke="{colour}" stroke-width="2""#);
    let _ = match kind {
        "circle" => write!(out, r#"<circle cx="{x:.1}" cy="{y:.1}" r="6" {style}/>"#),
        "square" => write!(out, r#"<rect x="{:.1}" y="{:.1}" width="11" height="11" {style}/>"#, x - 5.5, y - 5.5),
        _ => write!(
            out,
            r#"<path d="M{x:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z" {style}/>"#,
            y - 7.0,
            x + 6.5,
            y + 5.0,
            x - 6.5,
            y + 5.0
        ),
    };
}

/// Peak times (any unit, named by `x_label`) as marks on one horizontal lane per limb, joined in
/// chain order, with the lane's name and verdict on the right and a legend of the marks on top.
pub fn timing_chart(title: &str, x_label: &str, lanes: &[Lane]) -> String {
    let (lo, hi) = range(lanes.iter().flat_map(|l| l.marks.iter().map(|m| m.0)));
    let pad = (0.1 * (hi - lo)).max(20.0);
    let top = TOP + 24.0;
    let rows = HEIGHT - top - BOTTOM;
    let frame = Frame { x0: lo - pad, x1: hi + pad, y0: -0.5, y1: lanes.len() as f64 - 0.5 };
    let lane_y = |i: usize| top + rows * (i as f64 + 0.5) / lanes.len().max(1) as f64;
    let mut out = String::new();
    let _ = write!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" height="{HEIGHT}" role="img" aria-label="{title}">"#
    );
    let _ = write!(
        out,
        r#"<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/><text x="{}" y="20" font-size="15" font-weight="bold" text-anchor="middle">{title}</text>"#,
        WIDTH / 2.0
    );
    let mut lx = LEFT;
    for (kind, name) in SHAPES {
        shape(&mut out, kind, lx + 6.0, TOP + 6.0, "#555", true);
        let _ = write!(out, r#"<text x="{}" y="{}" font-size="11">{name}</text>"#, lx + 16.0, TOP + 10.0);
        lx += 120.0;
    }
    shape(&mut out, "circle", lx + 6.0, TOP + 6.0, "#555", false);
    let _ = write!(out, r#"<text x="{}" y="{}" font-size="11">hollow: no peak</text>"#, lx + 16.0, TOP + 10.0);
    for t in ticks(frame.x0, frame.x1, 8) {
        let x = frame.x(t);
        let _ = write!(
            out,
            r##"<line x1="{x:.1}" x2="{x:.1}" y1="{top}" y2="{}" stroke="#eee"/><text x="{x:.1}" y="{}" font-size="11" text-anchor="middle">{}</text>"##,
            HEIGHT - BOTTOM,
            HEIGHT - BOTTOM + 16.0,
            label(t)
        );
    }
    let _ = write!(
        out,
        r##"<rect x="{LEFT}" y="{top}" width="{}" height="{rows}" fill="none" stroke="#444"/>"##,
        WIDTH - LEFT - RIGHT
    );
    let _ = write!(
        out,
        r#"<text x="{}" y="{}" font-size="12" text-anchor="middle">{x_label}</text>"#,
        LEFT + (WIDTH - LEFT - RIGHT) / 2.0,
        HEIGHT - 8.0
    );
    for (i, lane) in lanes.iter().enumerate() {
        let y = lane_y(i);
        let _ = write!(
            out,
            r##"<text x="{}" y="{:.1}" font-size="12" fill="{}">{}</text><text x="{0}" y="{:.1}" font-size="10" fill="#555">{}</text>"##,
            WIDTH - RIGHT + 10.0,
            y - 2.0,
            lane.colour,
            lane.name,
            y + 11.0,
            lane.verdict
        );
        let path: Vec<String> = lane.marks.iter().map(|(t, ..)| format!("{:.1},{y:.1}", frame.x(*t))).collect();
        let _ = write!(
            out,
            r##"<polyline fill="none" stroke="#999" stroke-dasharray="4 3" points="{}"/>"##,
            path.join(" ")
        );
        for (k, (t, peak, tip)) in lane.marks.iter().enumerate() {
            let _ = write!(out, "<g class=\"mark\"><title>{tip}</title>");
            shape(&mut out, SHAPES[k % SHAPES.len()].0, frame.x(*t), y, lane.colour, *peak);
            out.push_str("</g>");
        }
    }
    out.push_str("</svg>");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(0.013, 0.87, 8);
        assert_eq!(t.first().copied(), Some(0.2));
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 0.2).abs() < 1e-12));
        assert_eq!(ticks(1.0, 1.0, 5), vec![1.0]);
    }

    /// Against a brute-force scan of each run: its first lowest and first highest sample, in order.
    #[test]
    fn the_envelope_keeps_each_runs_extremes() {
        let ys: Vec<f64> = (0..10_007).map(|i| ((i * 7919) % 1013) as f64 + (i as f64 * 0.01).sin()).collect();
        assert_eq!(envelope(&ys[..40], 20), (0..40).collect::<Vec<_>>(), "short series: every sample");
        let buckets = 300;
        let kept = envelope(&ys, buckets);
        assert!(kept.len() <= 2 * buckets && kept.windows(2).all(|w| w[0] < w[1]));
        for b in 0..buckets {
            let run = b * ys.len() / buckets..(b + 1) * ys.len() / buckets;
            let first = |better: fn(f64, f64) -> bool| {
                run.clone().fold(run.start, |best, i| if better(ys[i], ys[best]) { i } else { best })
            };
            let (low, high) = (first(|a, b| a < b), first(|a, b| a > b));
            let inside: Vec<usize> = kept.iter().copied().filter(|i| run.contains(i)).collect();
            assert_eq!(inside, [low.min(high), low.max(high)], "run {b}");
        }
        let max = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(kept.iter().any(|&i| ys[i] == max), "the peak is drawn");
    }

    #[test]
    fn a_chart_has_one_polyline_per_series_and_its_labels() {
        let xs = [0.0, 1.0, 2.0];
        let svg = line_chart(
            "Speed",
            "time (s)",
            "m/s",
            &xs,
            &[
                Series { name: "left wrist", colour: "red", dashed: false, ys: &[0.0, 1.0, 0.5] },
                Series { name: "right wrist", colour: "blue", dashed: true, ys: &[1.0, 0.0, 0.2] },
            ],
            3,
        );
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert_eq!(svg.matches("stroke-dasharray").count(), 2, "the dashed curve and its legend line");
        assert!(svg.contains(">left wrist</text>") && svg.contains(">Speed</text>"));
        assert!(svg.contains(r#"data-chart="3" data-x0="0" data-x1="2""#) && svg.contains(r#"class="cursor""#));
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
    }
}
