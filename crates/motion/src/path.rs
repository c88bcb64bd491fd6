//! The root's depth in each frame (its position along the camera's axis), which the image does
//! not show: while a foot is on the ground it does not move, so the root moves along the axis by
//! what that leg does; between contacts the root keeps its velocity; a planted ankle on a known
//! floor, and through a pinhole the scale, give each frame's depth directly, with some noise.
//! One least squares over the clip ([`crate::banded::solve`]).

use crate::banded;
use pointlight_maths::vec3::cross;
use pointlight_skeleton::Point3;

/// How much each term of the path may be off, as standard deviations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathNoise {
    /// A planted ankle's speed along the camera's axis, metres per second.
    pub ankle_speed: f64,
    /// The root's acceleration, metres per second squared.
    pub root_accel: f64,
    /// A pinhole's depth from the scale, as a share of the depth.
    pub depth_share: f64,
    /// A planted ankle's height above the floor, metres.
    pub ankle_height: f64,
    /// The root's speed sideways to the way the body faces, metres per second.
    pub side_speed: f64,
}

impl Default for PathNoise {
    fn default() -> PathNoise {
        PathNoise { ankle_speed: 0.3, root_accel: 3.0, depth_share: 0.05, ankle_height: 0.03, side_speed: 0.3 }
    }
}

/// Weight of the pull towards depth 0 in every frame: it only fixes the orthographic path's
/// offset where nothing else does, which the image cannot tell.
pub const GAUGE_WEIGHT: f64 = 1e-6;

/// A term `weight · (z[t + 1] − z[t] − step)²` on one frame step, or `weight · (z[t] − depth)²`
/// on one frame: `(step or depth, weight)`, the weight 1 / σ².
pub type Term = (f64, f64);

/// The step terms of planted feet: while an ankle stays on the ground from frame t to t + 1,
/// the root moves along the axis by the opposite of what the ankle does relative to it.
/// `ankle_z` is each ankle's depth relative to the root, `[left, right]`.
pub fn planted_steps(ankle_z: &[[f64; 2]], contacts: &[[bool; 2]], fps: f64, noise: &PathNoise) -> Vec<Vec<Term>> {
    let weight = (fps / noise.ankle_speed).powi(2);
    (0..ankle_z.len().saturating_sub(1))
        .map(|t| {
            (0..2)
                .filter(|&f| contacts[t][f] && contacts[t + 1][f])
                .map(|f| (ankle_z[t][f] - ankle_z[t + 1][f], weight))
                .collect()
        })
        .collect()
}

/// The step terms of a body that moves the way it faces: each step's root velocity has little
/// part along the floor sideways to the facing (`up × facing`), and that part is linear in the
/// step's depth change; nothing where the sideways direction lies in the image plane. `roots` are
/// the mid-hips (their depths as far as known), `facings` each frame's unit facing along the floor.
pub fn facing_steps(roots: &[Point3], facings: &[Point3], up: Point3, fps: f64, noise: &PathNoise) -> Vec<Vec<Term>> {
    (0..roots.len().saturating_sub(1))
        .map(|t| {
            let side = cross(up, facings[t]);
            if side[2].abs() < 1e-3 {
                return Vec::new();
            }
            let (dx, dy) = (roots[t + 1][0] - roots[t][0], roots[t + 1][1] - roots[t][1]);
            vec![(-(side[0] * dx + side[1] * dy) / side[2], (fps * side[2] / noise.side_speed).powi(2))]
        })
        .collect()
}

/// Each frame's root depth (camera z, metres) from the `steps` terms (one list per frame step),
/// the `depths` terms (one list per frame) and the root's acceleration at `fps`. `None` if the
/// system cannot be solved (sizes disagree, or a value is not finite).
pub fn root_depths(steps: &[Vec<Term>], depths: &[Vec<Term>], fps: f64, noise: &PathNoise) -> Option<Vec<f64>> {
    let n = depths.len();
    if steps.len() != n.saturating_sub(1) {
        return None;
    }
    let (mut d, mut e, mut f, mut b) =
        (vec![0.0; n], vec![0.0; n.saturating_sub(1)], vec![0.0; n.saturating_sub(2)], vec![0.0; n]);
    for (t, terms) in steps.iter().enumerate() {
        for &(step, weight) in terms {
            d[t] += weight;
            d[t + 1] += weight;
            e[t] -= weight;
            b[t] -= weight * step;
            b[t + 1] += weight * step;
        }
    }
    let smooth = (fps * fps / noise.root_accel).powi(2);
    for t in 1..n.saturating_sub(1) {
        let taps = [(t - 1, 1.0), (t, -2.0), (t + 1, 1.0)];
        for &(i, x) in &taps {
            for &(j, y) in &taps {
                match j.checked_sub(i) {
                    Some(0) => d[i] += smooth * x * y,
                    Some(1) => e[i] += smooth * x * y,
                    Some(2) => f[i] += smooth * x * y,
                    _ => {}
                }
            }
        }
    }
    for (t, terms) in depths.iter().enumerate() {
        d[t] += GAUGE_WEIGHT;
        for &(depth, weight) in terms {
            d[t] += weight;
            b[t] += weight * depth;
        }
    }
    banded::solve(&d, &e, &f, &b).filter(|z| z.iter().all(|v| v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walker moving along the camera's axis at 1.2 m/s, stepping every 15 frames at 30 fps:
    /// the planted foot's world depth stays put, its root-relative depth moves back.
    fn walker(frames: usize) -> (Vec<f64>, Vec<[f64; 2]>, Vec<[bool; 2]>) {
        let fps = 30.0;
        let root: Vec<f64> = (0..frames).map(|t| -1.2 * t as f64 / fps).collect();
        let mut planted = [root[0] + 0.3, root[0]];
        let mut ankles = Vec::new();
        let mut contacts = Vec::new();
        for (t, z) in root.iter().enumerate() {
            let stance = (t / 15) % 2; // which foot is down
            if t % 15 == 0 {
                planted[stance] = z - 0.3;
            }
            let mut a = [0.0; 2];
            let mut c = [false; 2];
            a[stance] = planted[stance] - z;
            c[stance] = true;
            a[1 - stance] = 0.3 * ((t % 15) as f64 / 15.0 - 0.5);
            ankles.push(a);
            contacts.push(c);
        }
        (root, ankles, contacts)
    }

    #[test]
    fn planted_feet_give_the_depth_travel_up_to_an_offset() {
        let (root, ankles, contacts) = walker(90);
        let noise = PathNoise::default();
        let none = vec![Vec::new(); root.len()];
        let z = root_depths(&planted_steps(&ankles, &contacts, 30.0, &noise), &none, 30.0, &noise).unwrap();
        let offset = z[0] - root[0];
        for (got, want) in z.iter().zip(&root) {
            assert!((got - offset - want).abs() < 0.02, "{got} vs {want}");
        }
    }

    #[test]
    fn a_measured_depth_fixes_the_offset_and_feet_smooth_its_noise() {
        let (root, ankles, contacts) = walker(90);
        let truth: Vec<f64> = root.iter().map(|z| z - 4.0).collect();
        // ±10 cm of alternating noise on the depth from the scale.
        let noisy: Vec<f64> = truth.iter().enumerate().map(|(t, z)| z + if t % 2 == 0 { 0.1 } else { -0.1 }).collect();
        let noise = PathNoise::default();
        let terms: Vec<Vec<Term>> = noisy.iter().map(|z| vec![(*z, 1.0 / (0.05 * z).powi(2))]).collect();
        let steps = planted_steps(&ankles, &contacts, 30.0, &noise);
        let z = root_depths(&steps, &terms, 30.0, &noise).unwrap();
        let error = z.iter().zip(&truth).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(error < 0.03, "{error}");
        // Without contacts the measured depth alone, smoothed.
        let none = vec![Vec::new(); root.len() - 1];
        let z = root_depths(&none, &terms, 30.0, &noise).unwrap();
        let mean = z.iter().zip(&truth).map(|(a, b)| a - b).sum::<f64>() / z.len() as f64;
        assert!(mean.abs() < 0.02, "{mean}");
        assert_eq!(root_depths(&none[1..], &terms, 30.0, &noise), None);
        assert_eq!(root_depths(&steps, &terms[1..], 30.0, &noise), None);
    }
}
