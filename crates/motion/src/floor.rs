//! The floor: the plane through the ankles while they are on the ground.
//!
//! Contacts along a straight walk lie near two parallel lines a hip's width apart, so their own
//! plane is poorly tilted about the direction of travel; the fit is pulled towards the trunk's
//! mean direction (`prior_up`) with a weight worth [`PRIOR_SPREAD_M`] of scatter per point.

use pointlight_maths::vec3::{dot, scale, sub};
pub use pointlight_skeleton::pose3d::Floor;
use pointlight_skeleton::Point3;

/// The prior direction counts as much as contacts spread this far (metres) across it, per contact.
pub const PRIOR_SPREAD_M: f64 = 0.05;

/// The plane nearest `points` (least squares along its normal), its normal drawn towards the
/// unit vector `prior_up` by [`PRIOR_SPREAD_M`] per point and turned to its side. `None` without points.
pub fn fit(points: &[Point3], prior_up: Point3) -> Option<Floor> {
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let mut mean = [0.0; 3];
    for p in points {
        (0..3).for_each(|k| mean[k] += p[k] / n);
    }
    let mut m = [[0.0; 3]; 3];
    for p in points {
        let q = sub(*p, mean);
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += q[i] * q[j];
            }
        }
    }
    // nᵀ M n + κ (1 − (n · prior)²) = nᵀ (M + κ (I − prior priorᵀ)) n − κ: the smallest eigenvector.
    let kappa = n * PRIOR_SPREAD_M * PRIOR_SPREAD_M;
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] += kappa * (f64::from(u8::from(i == j)) - prior_up[i] * prior_up[j]);
        }
    }
    let (values, vectors) = pointlight_maths::eigen::symmetric(m);
    let smallest = (0..3).min_by(|a, b| values[*a].total_cmp(&values[*b])).expect("three eigenvalues");
    let mut up = [vectors[0][smallest], vectors[1][smallest], vectors[2][smallest]];
    if dot(up, prior_up) < 0.0 {
        up = scale(up, -1.0);
    }
    Some(Floor { up, height: dot(up, mean) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointlight_maths::vec3::{cross, norm, unit};
    use rand::{Rng, SeedableRng};

    #[test]
    fn a_tilted_floor_is_found_from_points_spread_over_it() {
        let up = unit([0.2, 0.9, -0.3]);
        let a = unit(cross(up, [1.0, 0.0, 0.0]));
        let b = cross(up, a);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let points: Vec<Point3> = (0..200)
            .map(|_| {
                let (s, t, h) = (rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0), rng.gen_range(-0.01..0.01));
                [0, 1, 2].map(|k| s * a[k] + t * b[k] + (0.7 + h) * up[k])
            })
            .collect();
        // A prior 10° off: the spread-out points win.
        let prior = unit([up[0] + 0.18, up[1], up[2]]);
        let floor = fit(&points, prior).unwrap();
        assert!(dot(floor.up, up) > (1.0f64).to_radians().cos(), "{:?}", floor.up);
        assert!((floor.height - 0.7).abs() < 0.01);
        assert!((norm(floor.up) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn points_on_a_line_keep_the_prior_tilt_across_it_and_the_normal_points_up() {
        // Contacts along x only: the tilt about x is the prior's, the tilt along x the points'.
        let points: Vec<Point3> = (0..40).map(|i| [i as f64 * 0.1, 0.1 * i as f64 * 0.1, 0.0]).collect();
        let prior = [0.0, -1.0, 0.0];
        let floor = fit(&points, unit([0.0, 1.0, 0.0])).unwrap();
        let expect = unit([-0.1, 1.0, 0.0]);
        assert!(dot(floor.up, expect) > 0.9999, "{:?}", floor.up);
        assert!(dot(fit(&points, prior).unwrap().up, prior) > 0.0);
        assert_eq!(fit(&[], prior), None);
    }
}
