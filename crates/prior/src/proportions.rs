//! A prior over body proportions, learned from the distinct bodies of the training data: a
//! Gaussian over the log-lengths of the seven groups (a left-right pair counts once), free in
//! overall size. It tells which proportions are likely when a clip cannot show them (a segment
//! the clip never shows whole takes its conditional given the segments it measured), and can
//! penalise unlikely proportions in the lengths' refinement.

use pointlight_maths::{eigen, linear};
use pointlight_skeleton::{Pose, Segment, SEGMENT_COUNT};

/// Segments that share one proportion: a left-right pair, or a segment alone.
pub const PROPORTION_GROUPS: [&[Segment]; GROUP_COUNT] = [
    &[Segment::Shoulders],
    &[Segment::LeftUpperArm, Segment::RightUpperArm],
    &[Segment::LeftForearm, Segment::RightForearm],
    &[Segment::Hips],
    &[Segment::LeftThigh, Segment::RightThigh],
    &[Segment::LeftShin, Segment::RightShin],
    &[Segment::Torso],
];

/// Number of [`PROPORTION_GROUPS`].
pub const GROUP_COUNT: usize = 7;

/// Log-length spread added to every group's variance: a body's lengths are measured to about
/// a percent, and few bodies cannot pin a 7 × 7 covariance down.
pub const LOG_SPREAD_FLOOR: f64 = 0.01;

/// Two subjects are one body when every segment's length agrees to this share: the many CMU
/// subjects retargeted onto one rig are one body, not many.
pub const SAME_BODY_SHARE: f64 = 0.02;

/// Degrees of freedom of the proportion penalty's heavy tail ([`ProportionPrior::penalty`]).
pub const TAIL_DOF: f64 = 1.0;

/// Fewest distinct bodies a proportion prior is fitted from.
pub const MIN_BODIES: usize = 3;

/// The Gaussian over log group lengths, up to an additive constant (the overall size).
#[derive(Clone, Debug, PartialEq)]
pub struct ProportionPrior {
    /// Mean of the bodies' centred log group lengths (each body's mean log-length subtracted).
    pub mean: [f64; GROUP_COUNT],
    /// Their covariance, [`LOG_SPREAD_FLOOR`]² added on the diagonal.
    pub covariance: [[f64; GROUP_COUNT]; GROUP_COUNT],
    /// Distinct bodies it was fitted from.
    pub bodies: u32,
    precision: [[f64; GROUP_COUNT]; GROUP_COUNT],
}

/// The log of each group's length (the mean log of its segments).
pub fn log_groups(lengths: &[f64; SEGMENT_COUNT]) -> [f64; GROUP_COUNT] {
    PROPORTION_GROUPS.map(|g| g.iter().map(|s| lengths[s.index()].ln()).sum::<f64>() / g.len() as f64)
}

/// Each segment's median length over `poses` (`None` when empty).
pub fn median_lengths(poses: &[Pose]) -> Option<[f64; SEGMENT_COUNT]> {
    if poses.is_empty() {
        return None;
    }
    let mut column = Vec::with_capacity(poses.len());
    Some(Segment::ALL.map(|s| {
        column.clear();
        column.extend(poses.iter().map(|p| p.segment_length(s)));
        column.sort_by(f64::total_cmp);
        column[column.len() / 2]
    }))
}

/// The distinct bodies among `bodies`' lengths (one per subject), in order of first appearance,
/// and the body of each: one joins the first body whose every length is within
/// [`SAME_BODY_SHARE`] of its own.
pub fn distinct_bodies(lengths: &[[f64; SEGMENT_COUNT]]) -> (Vec<[f64; SEGMENT_COUNT]>, Vec<usize>) {
    let mut bodies: Vec<[f64; SEGMENT_COUNT]> = Vec::new();
    let same = |a: &[f64; SEGMENT_COUNT], b: &[f64; SEGMENT_COUNT]| {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= SAME_BODY_SHARE * x.abs().max(y.abs()))
    };
    let of_each = lengths
        .iter()
        .map(|l| match bodies.iter().position(|b| same(b, l)) {
            Some(i) => i,
            None => {
                bodies.push(*l);
                bodies.len() - 1
            }
        })
        .collect();
    (bodies, of_each)
}

impl ProportionPrior {
    /// Fitted from `bodies`' lengths (metres, [`Segment`] order); `None` with fewer than
    /// [`MIN_BODIES`] or a length that is not positive and finite.
    pub fn fit(bodies: &[[f64; SEGMENT_COUNT]]) -> Option<ProportionPrior> {
        if bodies.len() < MIN_BODIES || bodies.iter().flatten().any(|l| !(l.is_finite() && *l > 0.0)) {
            return None;
        }
        let centred: Vec<[f64; GROUP_COUNT]> = bodies.iter().map(|b| centre(log_groups(b))).collect();
        let n = centred.len() as f64;
        let mean: [f64; GROUP_COUNT] = std::array::from_fn(|g| centred.iter().map(|c| c[g]).sum::<f64>() / n);
        let covariance: [[f64; GROUP_COUNT]; GROUP_COUNT] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let c = centred.iter().map(|c| (c[i] - mean[i]) * (c[j] - mean[j])).sum::<f64>() / n;
                c + if i == j { LOG_SPREAD_FLOOR * LOG_SPREAD_FLOOR } else { 0.0 }
            })
        });
        ProportionPrior::new(mean, covariance, bodies.len() as u32)
    }

    /// From stored parts; `None` when the covariance is not symmetric positive definite or a value
    /// is not finite.
    pub fn new(
        mean: [f64; GROUP_COUNT],
        covariance: [[f64; GROUP_COUNT]; GROUP_COUNT],
        bodies: u32,
    ) -> Option<ProportionPrior> {
        let finite = mean.iter().chain(covariance.iter().flatten()).all(|v| v.is_finite());
        let symmetric = (0..GROUP_COUNT).all(|i| (0..i).all(|j| covariance[i][j] == covariance[j][i]));
        if !finite || !symmetric {
            return None;
        }
        let (values, vectors) = eigen::symmetric(covariance);
        if values.iter().any(|v| v.is_nan() || *v <= 0.0) {
            return None;
        }
        let precision = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..GROUP_COUNT).map(|k| vectors[i][k] * vectors[j][k] / values[k]).sum())
        });
        Some(ProportionPrior { mean, covariance, bodies, precision })
    }

    /// The quadratic form (x − c·1 − mean)ᵀ P (x − c·1 − mean) at `log_lengths` x and size c.
    fn form(&self, x: &[f64; GROUP_COUNT], c: f64) -> f64 {
        let r: [f64; GROUP_COUNT] = std::array::from_fn(|g| x[g] - c - self.mean[g]);
        (0..GROUP_COUNT).map(|i| (0..GROUP_COUNT).map(|j| r[i] * self.precision[i][j] * r[j]).sum::<f64>()).sum()
    }

    /// The squared Mahalanobis distance of `lengths`' proportions from the mean, at the size that
    /// fits them best.
    pub fn distance_squared(&self, lengths: &[f64; SEGMENT_COUNT]) -> f64 {
        let x = log_groups(lengths);
        let p = &self.precision;
        let ones: f64 = p.iter().flatten().sum();
        let along: f64 =
            (0..GROUP_COUNT).map(|i| (0..GROUP_COUNT).map(|j| p[i][j] * (x[j] - self.mean[j])).sum::<f64>()).sum();
        self.form(&x, along / ones)
    }

    /// Minus the log-density (up to a constant) of `lengths`' proportions under a multivariate t
    /// of [`TAIL_DOF`] degrees of freedom with this mean and covariance: near the training bodies
    /// it grows as half the squared distance does, far from them (a body unlike any it has seen)
    /// only logarithmically, so it does not pull an unusual body back to the mean.
    pub fn penalty(&self, lengths: &[f64; SEGMENT_COUNT]) -> f64 {
        let dims = (GROUP_COUNT - 1) as f64;
        0.5 * (TAIL_DOF + dims) * (self.distance_squared(lengths) / TAIL_DOF).ln_1p()
    }

    /// `lengths` with each group not `known` replaced by its conditional mean given the known
    /// groups (at the size they imply); the known keep theirs. `None` when no group is known.
    pub fn conditional(
        &self,
        lengths: &[f64; SEGMENT_COUNT],
        known: &[bool; GROUP_COUNT],
    ) -> Option<[f64; SEGMENT_COUNT]> {
        if !known.iter().any(|k| *k) {
            return None;
        }
        let x = log_groups(lengths);
        let p = &self.precision;
        // Unknowns: the free groups' log-lengths and the size c; the known rows pin their values.
        const N: usize = GROUP_COUNT + 1;
        let mut a = [[0.0; N]; N];
        let mut b = [0.0; N];
        let free = |j: usize| !known[j];
        for i in 0..GROUP_COUNT {
            if known[i] {
                a[i][i] = 1.0;
                b[i] = x[i];
                continue;
            }
            // ∂/∂x_i: Σ_j P_ij (x_j − c − μ_j) = 0.
            for j in (0..GROUP_COUNT).filter(|&j| free(j)) {
                a[i][j] = p[i][j];
            }
            a[i][GROUP_COUNT] = -p[i].iter().sum::<f64>();
            b[i] = (0..GROUP_COUNT).map(|j| p[i][j] * (self.mean[j] - if free(j) { 0.0 } else { x[j] })).sum();
        }
        // ∂/∂c: Σ_ij P_ij (x_j − c − μ_j) = 0.
        let column = |j: usize| (0..GROUP_COUNT).map(|i| p[i][j]).sum::<f64>();
        for j in (0..GROUP_COUNT).filter(|&j| free(j)) {
            a[GROUP_COUNT][j] = column(j);
        }
        a[GROUP_COUNT][GROUP_COUNT] = -p.iter().flatten().sum::<f64>();
        b[GROUP_COUNT] = (0..GROUP_COUNT).map(|j| column(j) * (self.mean[j] - if free(j) { 0.0 } else { x[j] })).sum();
        let solved = linear::solve(a, b)?;
        let mut out = *lengths;
        for (g, group) in PROPORTION_GROUPS.iter().enumerate().filter(|(g, _)| free(*g)) {
            for s in group.iter() {
                out[s.index()] = solved[g].exp();
            }
        }
        Some(out)
    }
}

/// `x` less its mean.
fn centre(x: [f64; GROUP_COUNT]) -> [f64; GROUP_COUNT] {
    let m = x.iter().sum::<f64>() / GROUP_COUNT as f64;
    x.map(|v| v - m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bodies around a typical adult's lengths, each group scaled by a deterministic factor.
    fn bodies(n: usize) -> Vec<[f64; SEGMENT_COUNT]> {
        let base = [0.36, 0.28, 0.26, 0.28, 0.26, 0.2, 0.45, 0.45, 0.43, 0.43, 0.5];
        (0..n)
            .map(|b| {
                let size = 0.9 + 0.02 * b as f64;
                let mut l = base.map(|v| v * size);
                for (g, group) in PROPORTION_GROUPS.iter().enumerate() {
                    let wobble = 1.0 + 0.04 * (((b * 7 + g * 3) % 5) as f64 - 2.0) / 2.0;
                    group.iter().for_each(|s| l[s.index()] *= wobble);
                }
                l
            })
            .collect()
    }

    #[test]
    fn the_distance_is_the_form_at_its_best_size_and_ignores_the_size() {
        let prior = ProportionPrior::fit(&bodies(12)).unwrap();
        let body = bodies(20)[17];
        let x = log_groups(&body);
        // Brute force over the size: a fine scan of c.
        let scanned = (-20_000..20_000).map(|k| prior.form(&x, k as f64 * 1e-4)).fold(f64::INFINITY, f64::min);
        let d2 = prior.distance_squared(&body);
        assert!((d2 - scanned).abs() < 1e-6 * (1.0 + scanned), "{scanned}");
        let want = 0.5 * (TAIL_DOF + 6.0) * (1.0 + d2 / TAIL_DOF).ln();
        assert!((prior.penalty(&body) - want).abs() < 1e-9);
        let doubled = body.map(|l| 2.0 * l);
        assert!((prior.penalty(&doubled) - prior.penalty(&body)).abs() < 1e-9);

        // The mean body costs nothing.
        let mean_body: [f64; SEGMENT_COUNT] = std::array::from_fn(|i| {
            let g = PROPORTION_GROUPS.iter().position(|g| g.iter().any(|s| s.index() == i)).unwrap();
            prior.mean[g].exp()
        });
        assert!(prior.penalty(&mean_body) < 1e-12);
    }

    #[test]
    fn the_conditional_minimises_the_form_over_the_unknown_groups() {
        let prior = ProportionPrior::fit(&bodies(12)).unwrap();
        let body = bodies(20)[15];
        let mut known = [true; GROUP_COUNT];
        known[0] = false; // shoulders
        known[3] = false; // hips
        let filled = prior.conditional(&body, &known).unwrap();
        for (g, group) in PROPORTION_GROUPS.iter().enumerate() {
            for s in group.iter() {
                if known[g] {
                    assert_eq!(filled[s.index()], body[s.index()]);
                }
            }
        }
        // Brute force: no change of the two free groups or of the size lowers the form.
        let x = log_groups(&filled);
        let at = |x: &[f64; GROUP_COUNT]| {
            (-3000..3000).map(|k| prior.form(x, k as f64 * 1e-3)).fold(f64::INFINITY, f64::min)
        };
        let best = at(&x);
        for (dg0, dg3) in [(0.01, 0.0), (-0.01, 0.0), (0.0, 0.01), (0.0, -0.01), (0.01, 0.01), (-0.01, 0.01)] {
            let mut y = x;
            y[0] += dg0;
            y[3] += dg3;
            assert!(at(&y) > best, "{dg0} {dg3}");
        }
        assert_eq!(prior.conditional(&body, &[false; GROUP_COUNT]), None);
        assert_eq!(prior.conditional(&body, &[true; GROUP_COUNT]), Some(body));
    }

    #[test]
    fn one_rig_under_many_subjects_is_one_body() {
        let b = bodies(3);
        let nearly = b[0].map(|l| l * 1.01);
        let (distinct, of_each) = distinct_bodies(&[b[0], b[1], nearly, b[2], b[1]]);
        assert_eq!(distinct.len(), 3);
        assert_eq!(of_each, [0, 1, 0, 2, 1]);
    }

    #[test]
    fn too_few_or_broken_bodies_fit_nothing() {
        assert_eq!(ProportionPrior::fit(&bodies(2)), None);
        let mut bad = bodies(4);
        bad[1][3] = 0.0;
        assert_eq!(ProportionPrior::fit(&bad), None);
        let prior = ProportionPrior::fit(&bodies(4)).unwrap();
        let mut asymmetric = prior.covariance;
        asymmetric[0][1] += 1e-3;
        assert_eq!(ProportionPrior::new(prior.mean, asymmetric, 4), None);
        assert_eq!(ProportionPrior::new(prior.mean, [[0.0; GROUP_COUNT]; GROUP_COUNT], 4), None);
    }

    #[test]
    fn medians_are_per_segment() {
        let poses: Vec<Pose> = (1..=3).map(crate::features::tests::dyadic_pose).collect();
        let medians = median_lengths(&poses).unwrap();
        for s in Segment::ALL {
            let mut three: Vec<f64> = poses.iter().map(|p| p.segment_length(s)).collect();
            three.sort_by(f64::total_cmp);
            assert_eq!(medians[s.index()], three[1]);
        }
        assert_eq!(median_lengths(&[]), None);
    }
}
