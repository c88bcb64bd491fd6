//! Acclaim forward kinematics: rotation matrices and bone-end positions.
//!
//! For bone b with axis rotation C (its columns: the bone's local axes in world
//! coordinates at rest) and motion rotation M (built from its dof values), the
//! rotation that carries the bone from its rest pose to the current frame is `Q_b = Q_parent · C · M · C⁻¹`, and its far
//! end is `end_b = end_parent + Q_b · (direction · length)`. The root is a bone whose
//! axis is its `orientation` and whose end is its translation.

use super::amc::Motion;
use super::asf::{Axis, AxisOrder, Dof, Skeleton};
use pointlight_maths::mat3::{apply, axis_rotation, mul, transpose, Mat3, IDENTITY};

/// Rotations about x, y, z by `angles` (radians), applied in `order` (first letter
/// first): `XYZ` gives `Rz · Ry · Rx`.
pub(super) fn ordered_rotation(order: AxisOrder, angles: [f64; 3]) -> Mat3 {
    order.0.iter().fold(IDENTITY, |acc, &axis| mul(&axis_rotation(axis.index(), angles[axis.index()]), &acc))
}

/// A bone's local motion from its dof values: rotations composed in dof order
/// (the first listed is applied first), plus the offset added by translation dofs
/// (`tx ty tz` along the local axes, `l` along the bone), in file units.
fn local_motion(dofs: &[Dof], values: &[f64]) -> (Mat3, [f64; 3], f64) {
    let mut rotation = IDENTITY;
    let mut translation = [0.0; 3];
    let mut stretch = 0.0;
    for (&dof, &value) in dofs.iter().zip(values) {
        match dof {
            Dof::Rx => rotation = mul(&axis_rotation(Axis::X.index(), value), &rotation),
            Dof::Ry => rotation = mul(&axis_rotation(Axis::Y.index(), value), &rotation),
            Dof::Rz => rotation = mul(&axis_rotation(Axis::Z.index(), value), &rotation),
            Dof::Tx => translation[0] += value,
            Dof::Ty => translation[1] += value,
            Dof::Tz => translation[2] += value,
            Dof::L => stretch += value,
        }
    }
    (rotation, translation, stretch)
}

/// What forward kinematics needs of a skeleton, precomputed once per file.
struct Chain<'a> {
    skeleton: &'a Skeleton,
    /// Axis rotation C of each bone, and its inverse; the root's comes from `orientation`.
    axes: Vec<(Mat3, Mat3)>,
    root_axis: (Mat3, Mat3),
    /// First channel of each bone within a frame of motion values.
    offsets: Vec<usize>,
}

impl<'a> Chain<'a> {
    fn new(skeleton: &'a Skeleton) -> Chain<'a> {
        let with_inverse = |c: Mat3| (c, transpose(&c));
        Chain {
            skeleton,
            axes: skeleton.bones.iter().map(|b| with_inverse(ordered_rotation(b.axis_order, b.axis))).collect(),
            root_axis: with_inverse(ordered_rotation(skeleton.root.axis, skeleton.root.orientation)),
            offsets: skeleton.channel_offsets(),
        }
    }

    /// World positions for one frame of channel values: `out[0]` is the root,
    /// `out[1 + b]` the far end of bone `b`. File units.
    fn pose(&self, values: &[f64], out: &mut [[f64; 3]]) {
        let root = &self.skeleton.root;
        let (root_motion, root_translation, _) = local_motion(&root.order, &values[..root.order.len()]);
        let (c, c_inv) = &self.root_axis;
        let root_rotation = mul(&mul(c, &root_motion), c_inv);
        out[0] = [0, 1, 2].map(|i| root.position[i] + root_translation[i]);

        let mut rotations = vec![IDENTITY; self.skeleton.bones.len()];
        for &b in self.skeleton.order() {
            let bone = &self.skeleton.bones[b];
            let (parent_rotation, start) = match bone.parent {
                Some(p) => (rotations[p], out[1 + p]),
                None => (root_rotation, out[0]),
            };
            let first = self.offsets[b];
            let (motion, translation, stretch) = local_motion(&bone.dofs, &values[first..first + bone.dofs.len()]);
            let (c, c_inv) = &self.axes[b];
            let rotation = mul(&parent_rotation, &mul(&mul(c, &motion), c_inv));
            let along = bone.length + stretch;
            let across = apply(c, translation);
            let rest = [0, 1, 2].map(|i| bone.direction[i] * along + across[i]);
            let offset = apply(&rotation, rest);
            out[1 + b] = [0, 1, 2].map(|i| start[i] + offset[i]);
            rotations[b] = rotation;
        }
    }
}

impl Skeleton {
    /// World positions of every frame, frame-major: per frame the root, then the
    /// far end of each bone in file order (file units and axes).
    pub fn forward_kinematics(&self, motion: &Motion) -> Vec<[f64; 3]> {
        let chain = Chain::new(self);
        let stride = self.bones.len() + 1;
        let mut positions = vec![[0.0; 3]; motion.frames * stride];
        for (frame, out) in positions.chunks_exact_mut(stride).enumerate() {
            chain.pose(motion.frame(frame), out);
        }
        positions
    }

    /// The pose with zero motion: root at `position`, bones along their directions.
    pub fn rest_pose(&self) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; self.bones.len() + 1];
        Chain::new(self).pose(&vec![0.0; self.channel_count()], &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// Rodrigues' formula: the closed form of a rotation about a unit axis.
    fn rodrigues(axis: [f64; 3], angle: f64, v: [f64; 3]) -> [f64; 3] {
        let (s, c) = angle.sin_cos();
        let dot: f64 = (0..3).map(|i| axis[i] * v[i]).sum();
        let cross = [axis[1] * v[2] - axis[2] * v[1], axis[2] * v[0] - axis[0] * v[2], axis[0] * v[1] - axis[1] * v[0]];
        [0, 1, 2].map(|i| v[i] * c + cross[i] * s + axis[i] * dot * (1.0 - c))
    }

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn ordered_rotation_applies_first_letter_first() {
        let angles = [0.3, -0.8, 1.1];
        let v = [1.0, 2.0, -0.5];
        let units = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for order in ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"] {
            let order = AxisOrder::parse(order).unwrap();
            let expected = order.0.iter().fold(v, |w, &axis| rodrigues(units[axis.index()], angles[axis.index()], w));
            assert!(close(apply(&ordered_rotation(order, angles), v), expected), "{order:?}");
        }
    }

    #[test]
    fn matrix_helpers_agree_with_each_other() {
        let a = ordered_rotation(AxisOrder::parse("ZXY").unwrap(), [0.2, 0.9, -1.4]);
        let b = ordered_rotation(AxisOrder::parse("XYZ").unwrap(), [-0.5, 0.1, 2.2]);
        let v = [0.7, -0.1, 0.4];
        assert!(close(apply(&mul(&a, &b), v), apply(&a, apply(&b, v))));
        let back = apply(&transpose(&a), apply(&a, v));
        assert!(close(back, v));
    }

    #[test]
    fn dof_order_sets_composition_order() {
        let (m, _, _) = local_motion(&[Dof::Rx, Dof::Rz], &[FRAC_PI_2, FRAC_PI_2]);
        // x first leaves the x axis alone, then z carries it to y.
        assert!(close(apply(&m, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        let (m, _, _) = local_motion(&[Dof::Rz, Dof::Rx], &[FRAC_PI_2, FRAC_PI_2]);
        assert!(close(apply(&m, [1.0, 0.0, 0.0]), [0.0, 0.0, 1.0]));
    }
}
