//! Steps and strides of a walk or a run, from the ankles.
//!
//! An ankle is in stance in the frames where `reconstruct` found it on the ground (pose3d's
//! `contacts`, [`gait_with`]); without those, while it is low (within [`LOW_FRACTION`] of its range of
//! height above its lowest) and slow (below [`SLOW_FRACTION`] of its top speed). Breaks in a stance shorter
//! than [`MIN_SWING_S`] are jitter and are closed; a foot contact is the first frame of a
//! stance. Heights are along the pose3d's y axis (the vertical of [`crate::angles`]) from the
//! mid-hip, so that a camera's pitch, which tilts the path, does not raise the feet over the
//! clip. Speeds are in the file's frame, so the stance foot must stay still in it: a walk across
//! the view, or world coordinates (a treadmill, or a camera panning along, are not judged).
//! Only [`Kinematics::interior`] frames are used, away from the filter's edge frames.

use crate::angles::UP;
use crate::kinematics::Kinematics;
use pointlight_maths::vec3::{cross, dot, midpoint, sub, unit};
use pointlight_skeleton::{Joint, JOINT_COUNT};
use serde::Serialize;

/// An ankle within this fraction of its height range above its lowest point is low.
pub const LOW_FRACTION: f64 = 0.3;
/// An ankle below this fraction of its top speed is slow.
pub const SLOW_FRACTION: f64 = 0.5;
/// Feet that rise less than this (m) over the clip are not stepping.
pub const MIN_LIFT_M: f64 = 0.03;
/// A swing is at least this long (s); shorter breaks in a stance are closed.
pub const MIN_SWING_S: f64 = 0.25;

/// One foot contact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contact {
    /// `left` or `right`.
    pub foot: &'static str,
    /// Position in the analysed frames (from 0), and the time.
    pub index: usize,
    /// Time from the first analysed frame, seconds.
    pub time_s: f64,
    /// The last frame of this stance, when it ends before the frames analysed do.
    pub stance_end_index: Option<usize>,
    /// Distance from the other ankle along the body's forward direction at the contact (m).
    pub step_length_m: f64,
}

/// The gait measures, or why there are none.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gait {
    /// Every foot contact found, in time order.
    pub contacts: Vec<Contact>,
    /// Null when the clip has no periodic stepping to measure (see `not_judged`).
    pub measures: Option<GaitMeasures>,
    /// Why there are no measures, when there are none.
    pub not_judged: Option<String>,
}

/// Cadence, stride and stance over the contacts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GaitMeasures {
    /// Steps from the first contact to the last (one fewer than the contacts).
    pub steps: usize,
    /// Steps per minute over that time.
    pub cadence_steps_per_min: f64,
    /// Mean of two consecutive step lengths, summed (m).
    pub stride_length_m: f64,
    /// Mean time from a contact to the next of the same foot (s).
    pub stride_time_s: f64,
    /// Mean share of a stride the foot is in stance (%).
    pub stance_percent: f64,
    /// "walk" at a stance of [`WALK_STANCE_PERCENT`] or more, "run" at [`RUN_STANCE_PERCENT`] or
    /// less, and [`UNNAMED_GAIT`] between them, where neither can be told.
    pub kind: &'static str,
}

/// The least stance (% of the stride) called a walk: walking keeps a foot down about 60 % of a
/// stride, a brisk walk about 55 %.
pub const WALK_STANCE_PERCENT: f64 = 55.0;

/// The most stance (% of the stride) called a run: running keeps a foot down 40 % or less. Between
/// the two, a reconstruction's contacts are not sure enough to name the gait, since a few frames
/// of contact more or less move the share by several points.
pub const RUN_STANCE_PERCENT: f64 = 40.0;

/// The kind of a gait whose stance lies between a run's and a walk's.
pub const UNNAMED_GAIT: &str = "walk or run";

/// For a gait that is not named: why, for a reader of the report.
pub fn unnamed_note(m: &GaitMeasures) -> Option<String> {
    (m.kind == UNNAMED_GAIT).then(|| {
        format!(
            "The stance ({:.1} % of the stride) lies between a run's ({RUN_STANCE_PERCENT:.0} % or less) and a walk's \
             ({WALK_STANCE_PERCENT:.0} % or more): from these contacts the gait cannot be named.",
            m.stance_percent
        )
    })
}

/// The kind of gait a stance share shows.
fn kind(stance_percent: f64) -> &'static str {
    if stance_percent >= WALK_STANCE_PERCENT {
        "walk"
    } else if stance_percent <= RUN_STANCE_PERCENT {
        "run"
    } else {
        UNNAMED_GAIT
    }
}

const FEET: [(Joint, &str); 2] = [(Joint::LeftAnkle, "left"), (Joint::RightAnkle, "right")];

/// Foot contacts from the ankles' height and speed, and the gait measures when the clip has periodic stepping.
pub fn gait(k: &Kinematics) -> Gait {
    gait_with(k, None)
}

/// [`gait`], the stance of each foot in each frame given (`[left, right]`, one per frame of the
/// sequence) instead of read off the ankles' height and speed.
pub fn gait_with(k: &Kinematics, on_ground: Option<&[[bool; 2]]>) -> Gait {
    let interior = k.interior();
    let mut contacts = Vec::new();
    let mut still = Vec::new();
    for (side, (ankle, foot)) in FEET.into_iter().enumerate() {
        let at = |f: usize, j: Joint| k.positions[f * JOINT_COUNT + j.index()];
        let heights: Vec<f64> = interior
            .clone()
            .map(|f| dot(sub(at(f, ankle), midpoint(at(f, Joint::LeftHip), at(f, Joint::RightHip))), UP))
            .collect();
        let speeds: Vec<f64> = interior.clone().map(|f| k.speed(f, ankle)).collect();
        let (low, high) = heights.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
        if high - low < MIN_LIFT_M {
            still.push(foot);
            continue;
        }
        let top = speeds.iter().copied().fold(0.0, f64::max);
        let mut stance: Vec<bool> = match on_ground {
            Some(down) => interior.clone().map(|f| down[f][side]).collect(),
            None => (0..heights.len())
                .map(|i| heights[i] - low <= LOW_FRACTION * (high - low) && speeds[i] <= SLOW_FRACTION * top)
                .collect(),
        };
        close_short_gaps(&mut stance, (MIN_SWING_S * k.fps).round() as usize);
        for i in 1..stance.len() {
            if stance[i] && !stance[i - 1] {
                let end = (i..stance.len()).find(|&e| !stance[e]).map(|e| e - 1 + interior.start);
                contacts.push((foot, ankle, i + interior.start, end));
            }
        }
    }
    contacts.sort_by_key(|c| c.2);
    let contacts: Vec<Contact> = contacts
        .into_iter()
        .map(|(foot, ankle, index, stance_end_index)| {
            let other = if ankle == Joint::LeftAnkle { Joint::RightAnkle } else { Joint::LeftAnkle };
            let p = |j: Joint| k.positions[index * JOINT_COUNT + j.index()];
            let forward = unit(cross(UP, sub(p(Joint::RightHip), p(Joint::LeftHip))));
            Contact {
                foot,
                index,
                time_s: k.time(index),
                stance_end_index,
                step_length_m: dot(sub(p(ankle), p(other)), forward).abs(),
            }
        })
        .collect();
    let not_judged = if !still.is_empty() {
        Some(format!("not a walk or run: an ankle rises less than {MIN_LIFT_M} m ({})", still.join(", ")))
    } else if FEET.iter().any(|(_, foot)| contacts.iter().filter(|c| c.foot == *foot).count() < 2) {
        Some("not a walk or run: fewer than two contacts of each foot".to_string())
    } else if contacts.windows(2).any(|w| w[0].foot == w[1].foot) {
        Some("cannot be judged: the feet's contacts do not alternate".to_string())
    } else {
        None
    };
    let measures = not_judged.is_none().then(|| measures(&contacts));
    Gait { contacts, measures, not_judged }
}

/// Sets to true every run of false shorter than `shortest` that has true on both sides.
fn close_short_gaps(stance: &mut [bool], shortest: usize) {
    let mut i = 0;
    while i < stance.len() {
        if stance[i] {
            i += 1;
            continue;
        }
        let end = (i..stance.len()).find(|&e| stance[e]).unwrap_or(stance.len());
        if i > 0 && end < stance.len() && end - i < shortest {
            stance[i..end].iter_mut().for_each(|s| *s = true);
        }
        i = end;
    }
}

/// The measures of alternating contacts, at least two of each foot.
fn measures(contacts: &[Contact]) -> GaitMeasures {
    let steps = contacts.len() - 1;
    let span = contacts[steps].time_s - contacts[0].time_s;
    let strides: Vec<(&Contact, &Contact)> = contacts.iter().zip(&contacts[2..]).collect();
    let stride_time_s = strides.iter().map(|(a, b)| b.time_s - a.time_s).sum::<f64>() / strides.len() as f64;
    let stance: Vec<f64> = strides
        .iter()
        .filter_map(|(a, b)| a.stance_end_index.map(|end| (end + 1 - a.index) as f64 / (b.index - a.index) as f64))
        .collect();
    let stance_percent = 100.0 * stance.iter().sum::<f64>() / stance.len().max(1) as f64;
    let pairs = contacts.windows(2).map(|w| w[0].step_length_m + w[1].step_length_m);
    let stride_length_m = pairs.sum::<f64>() / steps as f64;
    GaitMeasures {
        steps,
        cadence_steps_per_min: 60.0 * steps as f64 / span,
        stride_length_m,
        stride_time_s,
        stance_percent,
        kind: kind(stance_percent),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::savgol::SavGol;
    use pointlight_skeleton::{Point3, Pose, Sequence, JOINT_COUNT};

    /// A walk along +z at `fps`: each foot rests for `stance` of the `period` (s) and swings
    /// forwards a stride `stride` (m) at constant speed, its ankle rising 0.1 m on a half sine; the
    /// right foot moves half a period after the left, so at a contact the feet are half a stride
    /// apart; the body glides at stride / period.
    fn walk(fps: f64, period: f64, stance: f64, stride: f64, seconds: f64) -> Sequence {
        let foot = |t: f64| -> (f64, f64) {
            let cycles = (t / period).floor();
            let phase = t / period - cycles;
            let (z, lift) = if phase < stance {
                (0.0, 0.0)
            } else {
                let s = (phase - stance) / (1.0 - stance);
                (s, 0.1 * (std::f64::consts::PI * s).sin())
            };
            ((cycles + z) * stride, lift)
        };
        let frames = (0..(seconds * fps) as usize)
            .map(|i| {
                let t = i as f64 / fps;
                let hip = stride * t / period;
                let mut p: [Point3; JOINT_COUNT] = [[0.0; 3]; JOINT_COUNT];
                for (side, x) in [(0usize, 0.1), (1, -0.1)] {
                    // Facing +z, so the person's left is +x.
                    let (z, lift) = foot(t - side as f64 * period / 2.0);
                    let z = z + side as f64 * stride / 2.0;
                    p[Joint::LeftShoulder.index() + side] = [x * 1.8, 1.5, hip];
                    p[Joint::LeftElbow.index() + side] = [x * 1.8, 1.2, hip];
                    p[Joint::LeftWrist.index() + side] = [x * 1.8, 0.95, hip];
                    p[Joint::LeftHip.index() + side] = [x, 1.0, hip];
                    p[Joint::LeftAnkle.index() + side] = [x, 0.1 + lift, z + stride / 2.0];
                    p[Joint::LeftKnee.index() + side] = [x, 0.55, (hip + z) / 2.0];
                }
                Pose::new(p)
            })
            .collect();
        Sequence { fps, frames }
    }

    #[test]
    fn a_synthetic_walk_has_its_cadence_stride_and_stance() {
        // 1.1 s strides of 1.4 m, 62 % stance: 109.1 steps a minute.
        let k = Kinematics::compute(&walk(100.0, 1.1, 0.62, 1.4, 6.0), SavGol::new(9, 3).unwrap()).unwrap();
        let g = gait(&k);
        let m = g.measures.as_ref().unwrap_or_else(|| panic!("{:?}", g.not_judged));
        assert!((m.cadence_steps_per_min - 120.0 / 1.1).abs() < 0.5, "{m:?}");
        assert!((m.stride_time_s - 1.1).abs() < 0.011, "{m:?}");
        // At a contact the feet are half a stride apart along the walk.
        assert!((m.stride_length_m - 1.4).abs() < 0.03, "{m:?}");
        assert!((m.stance_percent - 62.0).abs() < 2.5, "{m:?}");
        assert_eq!(m.kind, "walk");
        assert!(m.steps >= 8, "{m:?}");
        assert!(g.contacts.windows(2).all(|w| w[0].foot != w[1].foot));
    }

    #[test]
    fn given_contacts_make_the_stance_whatever_the_ankles_do() {
        // The synthetic walk's ankles say 62 % stance; contacts given at 45 % of each 1.1 s stride
        // (left from 0, right half a stride later) make it a run's share and its contacts theirs.
        let fps = 100.0;
        let sequence = walk(fps, 1.1, 0.62, 1.4, 6.0);
        let k = Kinematics::compute(&sequence, SavGol::new(9, 3).unwrap()).unwrap();
        let down: Vec<[bool; 2]> = (0..sequence.frames.len())
            .map(|i| {
                let phase = |offset: f64| ((i as f64 / fps + offset) / 1.1).rem_euclid(1.0) < 0.45;
                [phase(0.0), phase(0.55)]
            })
            .collect();
        let g = gait_with(&k, Some(&down));
        let m = g.measures.as_ref().unwrap_or_else(|| panic!("{:?}", g.not_judged));
        assert!((m.stance_percent - 45.0).abs() < 1.5, "{m:?}");
        assert!((m.cadence_steps_per_min - 120.0 / 1.1).abs() < 0.5, "{m:?}");
        for c in &g.contacts {
            let side = usize::from(c.foot == "right");
            assert!(down[c.index][side] && !down[c.index - 1][side], "a contact starts a given stance: {c:?}");
        }
    }

    #[test]
    fn a_run_has_less_than_half_the_stride_in_stance() {
        let k = Kinematics::compute(&walk(100.0, 0.7, 0.35, 2.4, 5.0), SavGol::new(9, 3).unwrap()).unwrap();
        let m = gait(&k).measures.unwrap();
        assert_eq!(m.kind, "run");
        assert!((m.cadence_steps_per_min - 120.0 / 0.7).abs() < 1.0, "{m:?}");
        assert!((m.stance_percent - 35.0).abs() < 3.0, "{m:?}");
    }

    #[test]
    fn a_stance_near_half_the_stride_names_no_gait() {
        let k = Kinematics::compute(&walk(100.0, 1.0, 0.47, 1.2, 6.0), SavGol::new(9, 3).unwrap()).unwrap();
        let m = gait(&k).measures.unwrap();
        assert!((m.stance_percent - 47.0).abs() < 3.0, "{m:?}");
        assert_eq!(m.kind, "walk or run");
        assert_eq!([kind(55.0), kind(54.9), kind(40.1), kind(40.0)], ["walk", "walk or run", "walk or run", "run"]);
    }

    #[test]
    fn only_short_gaps_between_stances_are_closed() {
        let parse = |s: &str| s.chars().map(|c| c == '#').collect::<Vec<bool>>();
        let mut stance = parse("..##.###...#..#");
        close_short_gaps(&mut stance, 3);
        assert_eq!(stance, parse("..######...####"));
    }

    #[test]
    fn standing_still_or_a_single_step_is_not_a_walk() {
        let standing = Sequence { fps: 30.0, frames: vec![walk(30.0, 1.0, 0.6, 1.0, 0.1).frames[0]; 60] };
        let g = gait(&Kinematics::compute(&standing, SavGol::new(9, 3).unwrap()).unwrap());
        assert_eq!(g.measures, None);
        assert!(g.not_judged.unwrap().contains("rises less than 0.03 m"));
        // 1.3 s of a 1.1 s stride: one contact of each foot at most.
        let k = Kinematics::compute(&walk(100.0, 1.1, 0.62, 1.4, 1.3), SavGol::new(9, 3).unwrap()).unwrap();
        let g = gait(&k);
        assert_eq!(g.measures, None);
        assert_eq!(g.not_judged.as_deref(), Some("not a walk or run: fewer than two contacts of each foot"));
    }
}
