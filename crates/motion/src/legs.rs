//! Two-bone reach: a leg from a fixed hip whose ankle goes to a target, both bones at their
//! lengths, the knee as near where it was as the lengths allow.

use pointlight_maths::vec3::{add, cross, dot, norm, scale, sub, unit};
use pointlight_skeleton::Point3;

/// The knee and ankle of a leg from `hip` with bones `(thigh, shin)` whose ankle is as near
/// `target` as the bones reach: on the line from the hip to the target, at the target's
/// distance clamped to what the bones can span, the knee on its circle nearest `knee`.
pub fn reach(hip: Point3, knee: Point3, target: Point3, (thigh, shin): (f64, f64)) -> (Point3, Point3) {
    let to_target = sub(target, hip);
    let axis = if norm(to_target) > 1e-9 { unit(to_target) } else { unit(sub(knee, hip)) };
    let span = norm(to_target).clamp((thigh - shin).abs(), thigh + shin);
    let ankle = add(hip, scale(axis, span));
    // The knee's circle: centre at `along` from the hip on the axis, radius `radius`.
    let along = if span > 0.0 { (thigh * thigh - shin * shin + span * span) / (2.0 * span) } else { 0.0 };
    let radius = (thigh * thigh - along * along).max(0.0).sqrt();
    let centre = add(hip, scale(axis, along));
    let off = sub(knee, centre);
    let sideways = sub(off, scale(axis, dot(off, axis)));
    let towards = if norm(sideways) > 1e-9 { unit(sideways) } else { any_perpendicular(axis) };
    (add(centre, scale(towards, radius)), ankle)
}

fn any_perpendicular(axis: Point3) -> Point3 {
    let other = if axis[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    unit(cross(axis, other))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn distance(a: Point3, b: Point3) -> f64 {
        norm(sub(a, b))
    }

    #[test]
    fn the_ankle_reaches_the_target_with_exact_bones_and_the_nearest_knee() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut point = |r: f64| [0, 1, 2].map(|_| rng.gen_range(-r..r));
        for _ in 0..200 {
            let hip = point(1.0);
            let knee = add(hip, point(0.5));
            let target = add(hip, point(0.6));
            let bones = (0.45, 0.42);
            let (k, a) = reach(hip, knee, target, bones);
            assert!((distance(hip, k) - bones.0).abs() < 1e-9 && (distance(k, a) - bones.1).abs() < 1e-9);
            let reachable = distance(hip, target) <= bones.0 + bones.1 && distance(hip, target) >= bones.0 - bones.1;
            if reachable {
                assert!(distance(a, target) < 1e-9);
                // Brute force over the knee's circle: no point of it is nearer the old knee.
                let axis = unit(sub(a, hip));
                let u = any_perpendicular(axis);
                let w = cross(axis, u);
                let centre_along = dot(sub(k, hip), axis);
                let radius = (bones.0 * bones.0 - centre_along * centre_along).sqrt();
                let centre = add(hip, scale(axis, centre_along));
                let best = (0..3600)
                    .map(|i| {
                        let t = i as f64 * std::f64::consts::TAU / 3600.0;
                        add(centre, add(scale(u, radius * t.cos()), scale(w, radius * t.sin())))
                    })
                    .map(|c| distance(c, knee))
                    .fold(f64::INFINITY, f64::min);
                assert!(distance(k, knee) <= best + 1e-6);
            } else {
                // Out of reach: the ankle stops on the way there.
                let dir = unit(sub(target, hip));
                assert!(dot(unit(sub(a, hip)), dir) > 1.0 - 1e-9);
            }
        }
    }
}
