//! Segment energies and limb work from anthropometric tables.
//!
//! Masses, centre-of-mass positions and radii of gyration are Dempster's, as tabulated by
//! D. A. Winter, "Biomechanics and Motor Control of Human Movement" (4th ed., 2009), Table 4.1.
//! Hands and feet are not tracked, so the table's combined rows are used for the distal
//! segments: "forearm and hand" (elbow to ulnar styloid) and "foot and leg" (knee to
//! medial malleolus), whose centres of mass lie on the tracked segment's line.

use crate::angles::UP;
use crate::coordination::Limb;
use crate::kinematics::Kinematics;
use pointlight_maths::vec3::{cross, dot, lerp, norm, sub};
use pointlight_skeleton::{Joint, JOINT_COUNT};
use serde::Serialize;

/// One row of Winter's Table 4.1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SegmentParameters {
    /// Winter's name of the segment.
    pub name: &'static str,
    /// Segment mass / total body mass.
    pub mass_fraction: f64,
    /// Centre of mass from the proximal end / segment length.
    pub com_from_proximal: f64,
    /// Radius of gyration about the centre of mass / segment length.
    pub gyration_about_com: f64,
}

/// Winter Table 4.1: upper arm (0.028, 0.436, 0.322), forearm and hand (0.022, 0.682, 0.468),
/// thigh (0.100, 0.433, 0.323), foot and leg (0.061, 0.606, 0.416).
pub const UPPER_ARM: SegmentParameters =
    SegmentParameters { name: "upper_arm", mass_fraction: 0.028, com_from_proximal: 0.436, gyration_about_com: 0.322 };
/// Forearm and hand, from Winter's Table 4.1.
pub const FOREARM_AND_HAND: SegmentParameters = SegmentParameters {
    name: "forearm_and_hand",
    mass_fraction: 0.022,
    com_from_proximal: 0.682,
    gyration_about_com: 0.468,
};
/// Thigh, from Winter's Table 4.1.
pub const THIGH: SegmentParameters =
    SegmentParameters { name: "thigh", mass_fraction: 0.100, com_from_proximal: 0.433, gyration_about_com: 0.323 };
/// Shin and foot, from Winter's Table 4.1.
pub const FOOT_AND_LEG: SegmentParameters = SegmentParameters {
    name: "foot_and_leg",
    mass_fraction: 0.061,
    com_from_proximal: 0.606,
    gyration_about_com: 0.416,
};

/// Standard gravity (m/s²), for the potential energy of the segments.
pub const GRAVITY: f64 = 9.80665;

/// The two segments of a limb, proximal first.
pub fn limb_segments(limb: Limb) -> [SegmentParameters; 2] {
    match limb {
        Limb::LeftArm | Limb::RightArm => [UPPER_ARM, FOREARM_AND_HAND],
        Limb::LeftLeg | Limb::RightLeg => [THIGH, FOOT_AND_LEG],
    }
}

/// Energies of each limb segment over time, and the work of each limb.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Energetics {
    /// The body mass the segment masses are shares of.
    pub body_mass_kg: f64,
    /// The anthropometric table used, cited.
    pub table: &'static str,
    /// How work is defined ([`WORK_DEFINITION`]).
    pub work_definition: &'static str,
    /// Each limb's energies and work.
    pub limbs: Vec<LimbEnergy>,
}

/// One limb's segment energies, mechanical energy and work.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimbEnergy {
    /// The limb's name ([`crate::Limb::name`]).
    pub limb: &'static str,
    /// Its two segments, proximal first.
    pub segments: Vec<SegmentEnergy>,
    /// Kinetic + potential energy of the limb's segments per frame (J).
    pub mechanical_energy_j: Vec<f64>,
    /// Sum of the increases and of the decreases of the limb's mechanical energy (J).
    pub positive_work_j: f64,
    /// Sum of the decreases (J, negative or zero).
    pub negative_work_j: f64,
}

/// One segment's energies per frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentEnergy {
    /// Winter's name of the segment, with the limb's side.
    pub segment: String,
    /// Its mass, kg.
    pub mass_kg: f64,
    /// ½ m v_com², per frame (J).
    pub translational_kinetic_j: Vec<f64>,
    /// ½ I ω², with ω the segment's angular speed about axes across it (spin about its own long
    /// axis is not observable from two points, and small for slender segments), per frame (J).
    pub rotational_kinetic_j: Vec<f64>,
    /// m g h_com relative to the lowest point of the clip's centre of mass, per frame (J).
    pub potential_j: Vec<f64>,
}

/// The definition of work the report states, with its source.
pub const WORK_DEFINITION: &str = "positive work = sum over frames of the increases of the limb's mechanical energy \
    (kinetic + potential of its two segments), negative work = sum of the decreases; energy may flow between \
    the two segments of the limb within a frame (Winter, section 5.2, work within segments)";

/// Energies of the segments of every limb for a body of `body_mass_kg`.
pub fn energetics(kinematics: &Kinematics, body_mass_kg: f64) -> Energetics {
    let limbs = Limb::ALL
        .iter()
        .map(|&limb| {
            let chain = limb.chain();
            let segments: Vec<SegmentEnergy> = limb_segments(limb)
                .iter()
                .zip([[chain[0], chain[1]], [chain[1], chain[2]]])
                .map(|(parameters, [a, b])| segment_energy(kinematics, parameters, a, b, body_mass_kg, limb))
                .collect();
            let mechanical_energy_j: Vec<f64> = (0..kinematics.frames)
                .map(|f| {
                    segments
                        .iter()
                        .map(|s| s.translational_kinetic_j[f] + s.rotational_kinetic_j[f] + s.potential_j[f])
                        .sum()
                })
                .collect();
            let (positive_work_j, negative_work_j) = work(&mechanical_energy_j);
            LimbEnergy { limb: limb.name(), segments, mechanical_energy_j, positive_work_j, negative_work_j }
        })
        .collect();
    Energetics {
        body_mass_kg,
        table: "Winter (2009), Biomechanics and Motor Control of Human Movement, Table 4.1 (Dempster)",
        work_definition: WORK_DEFINITION,
        limbs,
    }
}

/// Sums of the positive and of the negative frame-to-frame changes.
pub fn work(energy: &[f64]) -> (f64, f64) {
    energy.windows(2).fold((0.0, 0.0), |(pos, neg), w| {
        let d = w[1] - w[0];
        if d > 0.0 {
            (pos + d, neg)
        } else {
            (pos, neg + d)
        }
    })
}

fn segment_energy(
    kinematics: &Kinematics,
    p: &SegmentParameters,
    a: Joint,
    b: Joint,
    body_mass: f64,
    limb: Limb,
) -> SegmentEnergy {
    let mass = p.mass_fraction * body_mass;
    let n = kinematics.frames;
    let (mut translational, mut rotational, mut heights) =
        (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    for f in 0..n {
        let at = |j: Joint| f * JOINT_COUNT + j.index();
        let (pa, pb) = (kinematics.positions[at(a)], kinematics.positions[at(b)]);
        let (va, vb) = (kinematics.velocities[at(a)], kinematics.velocities[at(b)]);
        // The centre of mass is a fixed fraction along the segment, so is its velocity.
        let v_com = lerp(va, vb, p.com_from_proximal);
        translational.push(0.5 * mass * dot(v_com, v_com));
        let axis = sub(pb, pa);
        let length = norm(axis);
        // ω⊥ = |u × (v_b − v_a)| / L for the unit direction u.
        let omega = if length > 0.0 { norm(cross(axis, sub(vb, va))) / (length * length) } else { 0.0 };
        let inertia = mass * (p.gyration_about_com * length).powi(2);
        rotational.push(0.5 * inertia * omega * omega);
        heights.push(dot(lerp(pa, pb, p.com_from_proximal), UP));
    }
    let lowest = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let potential = heights.iter().map(|h| mass * GRAVITY * (h - lowest)).collect();
    let side = if matches!(limb, Limb::LeftArm | Limb::LeftLeg) { "left" } else { "right" };
    SegmentEnergy {
        segment: format!("{side}_{}", p.name),
        mass_kg: mass,
        translational_kinetic_j: translational,
        rotational_kinetic_j: rotational,
        potential_j: potential,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::savgol::SavGol;
    use pointlight_skeleton::{Pose, Sequence};

    /// A rigid upper arm swinging in a horizontal plane about the shoulder at ω: kinetic energy
    /// ½ I_shoulder ω², with I_shoulder = m L² (ρ_com² + c²) by the parallel-axis theorem,
    /// which is Winter's tabulated 0.542 about the proximal end to within the table's rounding.
    #[test]
    fn a_segment_rotating_about_its_proximal_end() {
        let (fps, omega, length, body_mass) = (120.0, 2.0, 0.3, 80.0);
        let frames = (0..240)
            .map(|i| {
                let t = i as f64 / fps;
                let mut points = [[0.0, 1.0, 0.0]; JOINT_COUNT];
                points[Joint::LeftShoulder.index()] = [0.0, 1.4, 0.0];
                points[Joint::LeftElbow.index()] = [length * (omega * t).cos(), 1.4, length * (omega * t).sin()];
                points[Joint::LeftWrist.index()] =
                    [length * (omega * t).cos() * 1.5, 1.4, length * (omega * t).sin() * 1.5];
                Pose::new(points)
            })
            .collect();
        let k = Kinematics::compute(&Sequence { fps, frames }, SavGol::new(11, 4).unwrap()).unwrap();
        let e = energetics(&k, body_mass);
        let upper = &e.limbs[0].segments[0];
        assert_eq!(upper.segment, "left_upper_arm");
        let m = 0.028 * body_mass;
        let about_shoulder = m * length * length * (0.322_f64.powi(2) + 0.436_f64.powi(2));
        assert!((about_shoulder / (m * (0.542 * length).powi(2)) - 1.0).abs() < 2e-3, "Winter's columns agree");
        let expected = 0.5 * about_shoulder * omega * omega;
        for f in 0..k.frames {
            let total = upper.translational_kinetic_j[f] + upper.rotational_kinetic_j[f];
            assert!((total - expected).abs() < 1e-3 * expected, "frame {f}: {total} vs {expected}");
            assert!(upper.potential_j[f].abs() < 1e-9, "a horizontal swing keeps its height");
        }
        // Constant energy: next to no work either way (the filter's end windows wobble slightly).
        let level = e.limbs[0].mechanical_energy_j[0];
        let (pos, neg) = (e.limbs[0].positive_work_j, e.limbs[0].negative_work_j);
        assert!(pos < 1e-3 * level && neg > -1e-3 * level, "work {pos} / {neg} J on a level of {level} J");
    }

    #[test]
    fn work_sums_increases_and_decreases() {
        assert_eq!(work(&[0.0, 2.0, 1.0, 4.0, 4.0]), (5.0, -1.0));
        assert_eq!(work(&[3.0]), (0.0, 0.0));
    }
}
