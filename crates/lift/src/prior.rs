//! The pose prior as the search sees it: three terms, each reading only part of the body.
//!
//! The factoring is what makes the search cheap: the upper term reads only the torso, shoulders
//! and arms (so it depends on `u` alone), the lower term only the torso, hips and legs (`l` and the
//! torso bit of `u`), the coupling term only torso, shoulders and hips (3 bits). Implementations
//! must honour that; the search never evaluates a full 2048-pose scan.

use pointlight_skeleton::Pose;

/// A log-prior log p(pose) = upper + lower + coupling, each term reading only its segments.
pub trait FactoredPrior {
    /// Reads only torso, shoulders and the four arm segments.
    fn upper_term(&self, pose: &Pose) -> f64;
    /// Reads only torso, hips and the four leg segments.
    fn lower_term(&self, pose: &Pose) -> f64;
    /// Reads only torso, shoulders and hips.
    fn coupling_term(&self, pose: &Pose) -> f64;

    /// Batch hook: `out[i] = upper_term(&poses[i])`. Override to use a vectorised density.
    fn upper_terms(&self, poses: &[Pose], out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(poses) {
            *o = self.upper_term(p);
        }
    }

    /// Batch hook for [`FactoredPrior::lower_term`].
    fn lower_terms(&self, poses: &[Pose], out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(poses) {
            *o = self.lower_term(p);
        }
    }

    /// Batch hook for [`FactoredPrior::coupling_term`].
    fn coupling_terms(&self, poses: &[Pose], out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(poses) {
            *o = self.coupling_term(p);
        }
    }

    /// The whole log-prior of one pose (used by references and reports, not by the search).
    fn log_prior(&self, pose: &Pose) -> f64 {
        self.upper_term(pose) + self.lower_term(pose) + self.coupling_term(pose)
    }
}
