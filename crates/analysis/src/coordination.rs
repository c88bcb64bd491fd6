//! Coordination: the proximal-to-distal order of peak speeds in each limb, and left-right
//! symmetry from the cross-correlation of the two sides' signals.

use crate::kinematics::{Angle, Kinematics};
use pointlight_skeleton::Joint;
use serde::Serialize;

/// A limb as a kinetic chain, proximal joint first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limb {
    /// Shoulder, elbow, wrist.
    LeftArm,
    /// Shoulder, elbow, wrist.
    RightArm,
    /// Hip, knee, ankle.
    LeftLeg,
    /// Hip, knee, ankle.
    RightLeg,
}

impl Limb {
    /// Every limb, arms first.
    pub const ALL: [Limb; 4] = [Limb::LeftArm, Limb::RightArm, Limb::LeftLeg, Limb::RightLeg];

    /// The snake_case name written in the files.
    pub fn name(self) -> &'static str {
        match self {
            Limb::LeftArm => "left_arm",
            Limb::RightArm => "right_arm",
            Limb::LeftLeg => "left_leg",
            Limb::RightLeg => "right_leg",
        }
    }

    /// The limb's joints, proximal first.
    pub fn chain(self) -> [Joint; 3] {
        use Joint::*;
        match self {
            Limb::LeftArm => [LeftShoulder, LeftElbow, LeftWrist],
            Limb::RightArm => [RightShoulder, RightElbow, RightWrist],
            Limb::LeftLeg => [LeftHip, LeftKnee, LeftAnkle],
            Limb::RightLeg => [RightHip, RightKnee, RightAnkle],
        }
    }
}

/// When each joint of a limb reaches its peak speed around the distal joint's peak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeakSequence {
    /// The limb's name ([`Limb::name`]).
    pub limb: &'static str,
    /// The chain's joints, proximal first, with their fastest frame near the distal joint's peak.
    pub peaks: Vec<JointPeak>,
    /// Joint names sorted by the time of their fastest frame.
    pub order: Vec<&'static str>,
    /// Time from each joint's peak to the next joint's peak along the chain (s); null where either
    /// is not a peak.
    pub lags_s: Vec<Option<f64>>,
    /// True when the peaks come in chain order, proximal to distal; null when a joint has no peak
    /// to time (see `not_judged`).
    pub proximal_to_distal: Option<bool>,
    /// Why the order cannot be judged, when it cannot.
    pub not_judged: Option<String>,
}

/// What the sequence's verdict means, for the report's reader.
pub const PROXIMAL_TO_DISTAL_NOTE: &str = "Proximal to distal: along the chain each joint reaches its top speed after \
     the one before it (shoulder, then elbow, then wrist; hip, knee, ankle), as in a throw, a strike or a kick. A walk \
     or a run swings its limbs as pendulums, whose joints need not peak in that order: there \"no\" is no fault.";

impl PeakSequence {
    /// Each pair of joints along the chain with the lag from the first's peak to the second's, in
    /// milliseconds ("shoulder → elbow +200"), "–" where a joint has no peak.
    pub fn lags_ms(&self) -> String {
        let short = |joint: &str| joint.trim_start_matches("left_").trim_start_matches("right_").to_string();
        let lags: Vec<String> = self
            .lags_s
            .iter()
            .zip(self.peaks.windows(2))
            .map(|(l, pair)| {
                let lag = l.map_or("–".to_string(), |l| format!("{:+.0}", l * 1e3));
                format!("{} → {} {lag}", short(pair[0].joint), short(pair[1].joint))
            })
            .collect();
        lags.join(", ")
    }

    /// "yes", "no", or "cannot be judged: why".
    pub fn verdict(&self) -> String {
        match (self.proximal_to_distal, &self.not_judged) {
            (Some(true), _) => "yes".to_string(),
            (Some(false), _) => "no".to_string(),
            (None, reason) => format!("cannot be judged: {}", reason.as_deref().unwrap_or("no peaks")),
        }
    }
}

/// One joint's fastest frame near the distal joint's peak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointPeak {
    /// The joint's name.
    pub joint: &'static str,
    /// Position in the analysed frames (from 0), and the pose3d frame number there.
    pub index: usize,
    /// The pose3d frame number of that frame.
    pub frame: u64,
    /// Time from the first analysed frame, seconds.
    pub time_s: f64,
    /// The joint's speed there, m/s.
    pub speed_m_s: f64,
    /// False when the fastest frame found is at the edge of the frames searched, with a faster or
    /// an untrusted frame beyond it: then it is where the search stopped, not a peak.
    pub is_peak: bool,
}

/// Peaks are looked for within this many seconds of the distal joint's overall peak, so that in
/// a long clip the shoulder's peak belongs to the same throw (or stride) as the wrist's.
pub const PEAK_WINDOW_S: f64 = 0.5;

/// Peaks are looked for only in [`Kinematics::interior`], away from the filter's edge frames.
pub fn peak_sequence(kinematics: &Kinematics, frame_numbers: &[u64], limb: Limb) -> PeakSequence {
    let chain = limb.chain();
    let interior = kinematics.interior();
    let distal = kinematics.speed_series(chain[2]);
    let centre = argmax(&distal, interior.start, interior.end);
    let half = (PEAK_WINDOW_S * kinematics.fps).round() as usize;
    let (from, to) = (centre.saturating_sub(half).max(interior.start), (centre + half + 1).min(interior.end));
    let peaks: Vec<JointPeak> = chain
        .iter()
        .map(|&joint| {
            let series = kinematics.speed_series(joint);
            let index = argmax(&series, from, to);
            JointPeak {
                joint: joint.name(),
                index,
                frame: frame_numbers[index],
                time_s: kinematics.time(index),
                speed_m_s: series[index],
                is_peak: is_local_peak(&series, index, &interior),
            }
        })
        .collect();
    let mut sorted: Vec<&JointPeak> = peaks.iter().collect();
    sorted.sort_by_key(|p| p.index);
    let lags_s = peaks.windows(2).map(|w| (w[0].is_peak && w[1].is_peak).then(|| w[1].time_s - w[0].time_s)).collect();
    let not_judged = peaks.iter().find(|p| !p.is_peak).map(|p| {
        let place = if p.index == interior.start || p.index + 1 == interior.end {
            format!(
                "next to the clip's first or last {} frames, where the filter sees one side only",
                kinematics.filter.window / 2
            )
        } else {
            format!("at the edge of the {PEAK_WINDOW_S} s searched around the distal joint's peak")
        };
        format!("{} has no speed peak to time: its fastest frame, {}, is {place}", crate::readable(p.joint), p.frame)
    });
    let proximal_to_distal = not_judged.is_none().then(|| peaks.windows(2).all(|w| w[0].index <= w[1].index));
    PeakSequence {
        limb: limb.name(),
        order: sorted.iter().map(|p| p.joint).collect(),
        peaks,
        lags_s,
        proximal_to_distal,
        not_judged,
    }
}

/// First index of the largest value in `values[from..to]` (`from` when the range is empty).
fn argmax(values: &[f64], from: usize, to: usize) -> usize {
    (from..to).fold(from, |best, i| if values[i] > values[best] { i } else { best })
}

/// Whether `values[i]` is a local maximum with both neighbours inside `trusted`.
fn is_local_peak(values: &[f64], i: usize, trusted: &std::ops::Range<usize>) -> bool {
    i > trusted.start && i + 1 < trusted.end && values[i] >= values[i - 1] && values[i] >= values[i + 1]
}

/// The best-matching shift between a left and a right signal.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Symmetry {
    /// The two series compared, e.g. `wrist_speed`.
    pub pair: String,
    /// Positive when the right side lags the left (frames, and seconds).
    pub lag_frames: i64,
    /// The lag in seconds.
    pub lag_s: f64,
    /// Pearson correlation at that lag, and with no lag (1 = the same curve).
    pub correlation_at_lag: f64,
    /// Pearson correlation with no lag.
    pub correlation_at_zero: f64,
}

/// Lags up to this fraction of the clip are searched, so that each correlation has at least
/// half of the samples behind it.
const MAX_LAG_FRACTION: f64 = 0.5;

/// Nor beyond this many seconds: a left-right phase lag is at most half a cycle of the motion (a
/// slow stride takes 1.5 s), and the search costs one pass over the clip per lag.
pub const MAX_LAG_S: f64 = 5.0;

/// A correlation peak within this much of the best one counts as equally good: in periodic
/// motion (gait) the peaks one period apart are nearly equal, and the one nearest zero lag is
/// the meaningful phase lag.
const PEAK_TOLERANCE: f64 = 0.02;

/// Cross-correlates `left` and `right` (Pearson over the overlap at each lag, |lag| ≤ half the
/// clip and ≤ [`MAX_LAG_S`]) and keeps the correlation peak nearest zero lag among those within
/// `PEAK_TOLERANCE` of the highest.
pub fn symmetry(pair: &str, left: &[f64], right: &[f64], fps: f64) -> Symmetry {
    let n = left.len().min(right.len());
    let max_lag = max_lag(n, fps);
    let lags: Vec<i64> = (-max_lag..=max_lag).collect();
    let r: Vec<f64> = lags.iter().map(|&lag| lagged_correlation(left, right, lag)).collect();
    let best = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let is_peak = |i: usize| (i == 0 || r[i] >= r[i - 1]) && (i + 1 == r.len() || r[i] >= r[i + 1]);
    let chosen = (0..r.len())
        .filter(|&i| is_peak(i) && r[i] >= best - PEAK_TOLERANCE)
        .min_by_key(|&i| (lags[i].abs(), lags[i] < 0))
        .unwrap_or(max_lag as usize);
    Symmetry {
        pair: pair.to_string(),
        lag_frames: lags[chosen],
        lag_s: lags[chosen] as f64 / fps,
        correlation_at_lag: r[chosen],
        correlation_at_zero: lagged_correlation(left, right, 0),
    }
}

/// The largest lag (frames) searched in a clip of `n` frames at `fps`.
pub fn max_lag(n: usize, fps: f64) -> i64 {
    ((n as f64 * MAX_LAG_FRACTION) as i64).min((MAX_LAG_S * fps).round() as i64)
}

/// Pearson correlation of `left[t]` with `right[t + lag]` over the samples where both exist;
/// 0 when either side is constant there.
pub fn lagged_correlation(left: &[f64], right: &[f64], lag: i64) -> f64 {
    let n = left.len().min(right.len()) as i64;
    let (start, end) = (0.max(-lag), n.min(n - lag));
    if end - start < 2 {
        return 0.0;
    }
    let pairs = || (start..end).map(|t| (left[t as usize], right[(t + lag) as usize]));
    let count = (end - start) as f64;
    let (mean_l, mean_r) = pairs().fold((0.0, 0.0), |(a, b), (l, r)| (a + l, b + r));
    let (mean_l, mean_r) = (mean_l / count, mean_r / count);
    let (mut slr, mut sll, mut srr) = (0.0, 0.0, 0.0);
    for (l, r) in pairs() {
        let (dl, dr) = (l - mean_l, r - mean_r);
        slr += dl * dr;
        sll += dl * dl;
        srr += dr * dr;
    }
    if sll <= 1e-300 || srr <= 1e-300 {
        0.0
    } else {
        slr / (sll * srr).sqrt()
    }
}

/// Everything the report says about coordination.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coordination {
    /// Half-width of the window around the distal joint's peak, seconds ([`PEAK_WINDOW_S`]).
    pub peak_window_s: f64,
    /// The largest left-right lag searched ([`MAX_LAG_S`], or half the clip if shorter).
    pub max_lag_s: f64,
    /// Peak-speed sequencing of each limb.
    pub sequences: Vec<PeakSequence>,
    /// Arms and legs, from the wrist and ankle speeds and from the elbow and knee flexion.
    pub symmetry: Vec<Symmetry>,
}

/// Peak sequencing and left-right symmetry of a clip whose pose3d frame numbers are `frame_numbers`.
pub fn coordination(kinematics: &Kinematics, frame_numbers: &[u64]) -> Coordination {
    let sequences = Limb::ALL.iter().map(|&limb| peak_sequence(kinematics, frame_numbers, limb)).collect();
    let fps = kinematics.fps;
    let speed = |j: Joint| kinematics.speed_series(j);
    let angle = |a: Angle| kinematics.angle_series(a);
    let symmetry = vec![
        symmetry("wrist_speed", &speed(Joint::LeftWrist), &speed(Joint::RightWrist), fps),
        symmetry("ankle_speed", &speed(Joint::LeftAnkle), &speed(Joint::RightAnkle), fps),
        symmetry("elbow_flexion", &angle(Angle::LeftElbow), &angle(Angle::RightElbow), fps),
        symmetry("knee_flexion", &angle(Angle::LeftKnee), &angle(Angle::RightKnee), fps),
    ];
    let max_lag_s = max_lag(kinematics.frames, fps) as f64 / fps;
    Coordination { peak_window_s: PEAK_WINDOW_S, max_lag_s, sequences, symmetry }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_shifted_signal_is_found_at_its_lag() {
        let fps = 100.0;
        let signal = |t: f64| (2.0 * t).sin() + 0.5 * (5.3 * t).cos() + 0.2 * (11.0 * t).sin();
        let left: Vec<f64> = (0..400).map(|i| signal(i as f64 / fps)).collect();
        // The right side does the same 0.23 s later.
        let right: Vec<f64> = (0..400).map(|i| signal(i as f64 / fps - 0.23)).collect();
        let s = symmetry("test", &left, &right, fps);
        assert_eq!(s.lag_frames, 23);
        assert!((s.lag_s - 0.23).abs() < 1e-12);
        assert!(s.correlation_at_lag > 0.999_999);
        assert!(s.correlation_at_zero < s.correlation_at_lag);
    }

    #[test]
    fn periodic_signals_report_the_lag_nearest_zero() {
        // A 1 s cycle with the right side 0.3 s behind: lags 0.3 - 1 = -0.7 s and 1.3 s fit as well.
        let fps = 50.0;
        let cycle = |t: f64| (std::f64::consts::TAU * t).sin() + 0.3 * (2.0 * std::f64::consts::TAU * t).cos();
        let left: Vec<f64> = (0..300).map(|i| cycle(i as f64 / fps)).collect();
        let right: Vec<f64> = (0..300).map(|i| cycle(i as f64 / fps - 0.3)).collect();
        let s = symmetry("gait", &left, &right, fps);
        assert_eq!(s.lag_frames, 15);
        let mirrored = symmetry("gait", &right, &left, fps);
        assert_eq!(mirrored.lag_frames, -15);
    }

    /// Noise without a period, right = left 8 s later: beyond the lags a left-right phase can
    /// take, so not reported, although half the clip would reach it.
    #[test]
    fn lags_beyond_max_lag_s_are_not_searched() {
        let fps = 30.0;
        let mut rng = ChaCha8Rng::seed_from_u64(12345);
        let mut noise = || rng.gen::<f64>();
        let shift = 240;
        let signal: Vec<f64> = (0..1200 + shift).map(|_| noise()).collect();
        let (left, right) = (&signal[shift..], &signal[..1200]);
        assert!(lagged_correlation(left, right, shift as i64) > 0.999_999, "the match is at 8 s");
        assert_eq!(max_lag(1200, fps), 150);
        let s = symmetry("noise", left, right, fps);
        assert!(s.lag_frames.abs() <= 150 && s.correlation_at_lag < 0.5, "{s:?}");
        assert_eq!(max_lag(100, fps), 50, "short clips: half the clip");
    }

    #[test]
    fn lagged_correlation_matches_a_direct_pearson() {
        let left = [1.0, 3.0, 2.0, 5.0, 4.0, 6.0];
        let right = [0.0, 2.0, 1.0, 4.0, 7.0, 5.0];
        // lag 1 pairs left[0..5] with right[1..6].
        let (l, r) = (&left[..5], &right[1..]);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (ml, mr) = (mean(l), mean(r));
        let cov: f64 = l.iter().zip(r).map(|(a, b)| (a - ml) * (b - mr)).sum();
        let vl: f64 = l.iter().map(|a| (a - ml).powi(2)).sum();
        let vr: f64 = r.iter().map(|b| (b - mr).powi(2)).sum();
        assert!((lagged_correlation(&left, &right, 1) - cov / (vl * vr).sqrt()).abs() < 1e-12);
        assert_eq!(lagged_correlation(&[1.0, 1.0, 1.0], &right, 0), 0.0);
    }

    /// A throw of `frames` at 100 fps: the shoulder, elbow and wrist each make one smooth move
    /// (logistic position, bell-shaped speed) peaking at the given times; the legs stay still.
    fn throw(frames: usize, peaks: [(Joint, f64, f64); 3]) -> Kinematics {
        use crate::savgol::SavGol;
        use pointlight_skeleton::{Pose, Sequence, JOINT_COUNT};
        let fps = 100.0;
        let frames = (0..frames)
            .map(|i| {
                let t = i as f64 / fps;
                let mut points = [[0.0, 1.0, 0.0]; JOINT_COUNT];
                for (j, p) in points.iter_mut().enumerate() {
                    p[0] = j as f64 * 0.1;
                }
                for (joint, centre, travel) in peaks {
                    points[joint.index()][2] = travel / (1.0 + (-(t - centre) / 0.03).exp());
                }
                Pose::new(points)
            })
            .collect();
        Kinematics::compute(&Sequence { fps, frames }, SavGol::new(7, 3).unwrap()).unwrap()
    }

    /// The wrist still speeding up when the clip ends: its fastest frame is the last one trusted,
    /// no peak, so the arm's order cannot be judged (it was "yes, lags +0").
    #[test]
    fn a_peak_at_the_clips_edge_cannot_be_judged() {
        let peaks = [(Joint::RightShoulder, 0.50, 0.2), (Joint::RightElbow, 0.58, 0.5), (Joint::RightWrist, 1.3, 1.2)];
        let k = throw(100, peaks);
        let numbers: Vec<u64> = (0..100).collect();
        let s = peak_sequence(&k, &numbers, Limb::RightArm);
        assert_eq!(k.interior(), 3..97);
        assert_eq!((s.peaks[2].index, s.peaks[2].is_peak), (96, false), "{s:?}");
        assert_eq!(s.proximal_to_distal, None);
        assert_eq!(s.lags_s[1], None);
        let why = s.not_judged.unwrap();
        assert!(why.starts_with("right wrist has no speed peak to time: its fastest frame, 96, is next to"), "{why}");
        // The same clip, 20 frames longer, has the wrist's peak inside it.
        let k = throw(150, peaks);
        let s = peak_sequence(&k, &(0..150).collect::<Vec<u64>>(), Limb::RightArm);
        assert_eq!((s.peaks[2].index, s.peaks[2].is_peak), (130, true));
    }

    /// A throw peaking at 0.50, 0.58 and 0.66 s.
    #[test]
    fn proximal_to_distal_peaks_are_found_in_order_with_their_lags() {
        let peaks = [(Joint::RightShoulder, 0.50, 0.2), (Joint::RightElbow, 0.58, 0.5), (Joint::RightWrist, 0.66, 1.2)];
        let k = throw(150, peaks);
        let numbers: Vec<u64> = (1000..1150).collect();
        let s = peak_sequence(&k, &numbers, Limb::RightArm);
        assert_eq!(s.order, vec!["right_shoulder", "right_elbow", "right_wrist"]);
        assert_eq!((s.proximal_to_distal, s.not_judged.as_deref()), (Some(true), None));
        let frames: Vec<(usize, u64)> = s.peaks.iter().map(|p| (p.index, p.frame)).collect();
        assert_eq!(frames, vec![(50, 1050), (58, 1058), (66, 1066)]);
        assert!(s.lags_s.iter().all(|l| (l.unwrap() - 0.08).abs() < 1e-9), "{:?}", s.lags_s);
        // Peak speed of a logistic move: travel / (4 × 0.03 s).
        assert!((s.peaks[2].speed_m_s - 1.2 / 0.12).abs() < 0.02 * 10.0, "{}", s.peaks[2].speed_m_s);
    }

    #[test]
    fn argmax_keeps_the_first_of_equal_peaks_within_the_range() {
        let v = [0.0, 5.0, 1.0, 5.0, 9.0];
        assert_eq!(argmax(&v, 0, 4), 1);
        assert_eq!(argmax(&v, 2, 5), 4);
        assert_eq!(argmax(&v, 2, 2), 2);
    }
}
