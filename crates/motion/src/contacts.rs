//! Which foot is on the ground in each frame: an ankle near the floor and nearly still, with
//! short gaps in a contact filled and contacts too short to be a step dropped, so that the
//! decision does not flicker from frame to frame.

/// The thresholds of a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRules {
    /// Highest an ankle may be above the floor, metres.
    pub max_height: f64,
    /// Fastest an ankle may move along the floor, metres per second.
    pub max_speed: f64,
    /// Gaps in a contact up to this long are filled, seconds.
    pub fill_gap_s: f64,
    /// Contacts shorter than this are dropped, seconds.
    pub min_contact_s: f64,
}

impl Default for ContactRules {
    fn default() -> ContactRules {
        ContactRules { max_height: 0.10, max_speed: 0.9, fill_gap_s: 0.1, min_contact_s: 0.1 }
    }
}

/// Each frame's contacts, `[left, right]`, from each ankle's height above the floor and speed
/// along it, at `fps`.
pub fn detect(heights: &[[f64; 2]], speeds: &[[f64; 2]], fps: f64, rules: &ContactRules) -> Vec<[bool; 2]> {
    let mut contacts: Vec<[bool; 2]> = heights
        .iter()
        .zip(speeds)
        .map(|(h, v)| [0, 1].map(|f| h[f] <= rules.max_height && v[f] <= rules.max_speed))
        .collect();
    let frames = |seconds: f64| (seconds * fps).round() as usize;
    for foot in 0..2 {
        let mut track: Vec<bool> = contacts.iter().map(|c| c[foot]).collect();
        set_short_runs(&mut track, false, frames(rules.fill_gap_s), true);
        set_short_runs(&mut track, true, frames(rules.min_contact_s).max(1) - 1, false);
        contacts.iter_mut().zip(track).for_each(|(c, t)| c[foot] = t);
    }
    contacts
}

/// Sets every run of `value` at most `max_len` long to `!value`; with `inner`, only runs with
/// the other value on both sides (a gap inside a contact, not before the first).
fn set_short_runs(track: &mut [bool], value: bool, max_len: usize, inner: bool) {
    let mut start = 0;
    while start < track.len() {
        let len = track[start..].iter().take_while(|t| **t == track[start]).count();
        let end = start + len;
        let enclosed = start > 0 && end < track.len();
        if track[start] == value && len <= max_len && (enclosed || !inner) {
            track[start..end].iter_mut().for_each(|t| *t = !value);
        }
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(s: &str) -> Vec<bool> {
        s.bytes().map(|b| b == b'#').collect()
    }

    #[test]
    fn short_gaps_are_filled_and_short_contacts_dropped() {
        let rules = ContactRules { fill_gap_s: 0.2, min_contact_s: 0.3, ..ContactRules::default() };
        // At 10 fps: gaps of up to 2 frames filled, contacts of up to 2 frames dropped.
        let raw = track("..###..###...#....####.###");
        let heights: Vec<[f64; 2]> = raw.iter().map(|c| [if *c { 0.0 } else { 1.0 }, 0.0]).collect();
        let speeds = vec![[0.0, 10.0]; raw.len()];
        let got: Vec<bool> = detect(&heights, &speeds, 10.0, &rules).iter().map(|c| c[0]).collect();
        assert_eq!(got, track("..########........########"));
        assert!(detect(&heights, &speeds, 10.0, &rules).iter().all(|c| !c[1]), "too fast");
    }

    #[test]
    fn a_foot_is_on_the_ground_when_low_and_still() {
        let rules = ContactRules { fill_gap_s: 0.0, min_contact_s: 0.0, ..ContactRules::default() };
        let heights = [[0.01, 0.2], [0.10, 0.01], [0.11, 0.0]];
        let speeds = [[0.1, 0.1], [0.9, 0.91], [0.0, 0.0]];
        assert_eq!(detect(&heights, &speeds, 30.0, &rules), [[true, false], [true, false], [false, true]]);
    }
}
