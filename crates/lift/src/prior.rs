//! The pose prior as the search sees it: three terms, each reading only part of the body.
//!
//! The factoring is what makes the search cheap: the upper term reads only the torso, shoulders
//! and arms (so it depends on `u` alone), the lower term only the torso, hips and legs (`l` and the
//! torso bit of `u`), the coupling term only torso, shoulders and hips (3 bits). Implementations
//! must honour that; the search never evaluates a full 2048-pose scan.

use pointlight_prior::proportions::GROUP_COUNT;
use pointlight_skeleton::pose2d::Points2;
use pointlight_skeleton::{Pose, SEGMENT_COUNT};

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

    /// The mean body's segment lengths (metres) that the prior was trained with, which a
    /// [`crate::Request`] for the mean or estimated lengths starts from; `None` (the default)
    /// when the prior knows no body.
    fn mean_lengths(&self) -> Option<[f64; SEGMENT_COUNT]> {
        None
    }

    /// Minus the log-density (up to a constant) of the body proportions of `lengths`, from the
    /// bodies the prior was trained on; 0 (the default) when it knows none.
    fn proportion_penalty(&self, lengths: &[f64; SEGMENT_COUNT]) -> f64 {
        let _ = lengths;
        0.0
    }

    /// `lengths` with each proportion group not `known`
    /// ([`PROPORTION_GROUPS`](pointlight_prior::proportions::PROPORTION_GROUPS) order) at its
    /// most likely length given the known ones; `None` (the default) when the prior knows no
    /// bodies.
    fn proportions_given(
        &self,
        lengths: &[f64; SEGMENT_COUNT],
        known: &[bool; GROUP_COUNT],
    ) -> Option<[f64; SEGMENT_COUNT]> {
        let _ = (lengths, known);
        None
    }

    /// Per frame of a clip's 2D joints at `fps`, each segment's log-odds of pointing towards the
    /// camera, from a learned sign model; `None` (the default) when the prior has none.
    fn sign_logits(&self, frames: &[Points2], fps: f64) -> Option<Vec<[f64; SEGMENT_COUNT]>> {
        let _ = (frames, fps);
        None
    }

    /// The whole log-prior of one pose (used by references and reports, not by the search).
    fn log_prior(&self, pose: &Pose) -> f64 {
        self.upper_term(pose) + self.lower_term(pose) + self.coupling_term(pose)
    }
}

/// A prior with no opinion: every pose alike, so that a reconstruction rests on the geometry,
/// the travel and the overshoot alone (the references of tests and of the evaluation).
#[derive(Clone, Copy, Debug, Default)]
pub struct UniformPrior;

impl FactoredPrior for UniformPrior {
    fn upper_term(&self, _: &Pose) -> f64 {
        0.0
    }

    fn lower_term(&self, _: &Pose) -> f64 {
        0.0
    }

    fn coupling_term(&self, _: &Pose) -> f64 {
        0.0
    }
}

/// The trained prior: per-pose terms as defined by `pointlight-prior`, batches through the
/// mixtures' vectorised scorer (f32 inside, about 1e-5 relative to the f64 reference).
impl FactoredPrior for pointlight_prior::Prior {
    fn upper_term(&self, pose: &Pose) -> f64 {
        pointlight_prior::Prior::upper_term(self, pose)
    }

    fn lower_term(&self, pose: &Pose) -> f64 {
        pointlight_prior::Prior::lower_term(self, pose)
    }

    fn coupling_term(&self, pose: &Pose) -> f64 {
        pointlight_prior::Prior::coupling_term(self, pose)
    }

    fn upper_terms(&self, poses: &[Pose], out: &mut [f64]) {
        pointlight_prior::Prior::upper_terms(self, poses, out)
    }

    fn lower_terms(&self, poses: &[Pose], out: &mut [f64]) {
        pointlight_prior::Prior::lower_terms(self, poses, out)
    }

    fn coupling_terms(&self, poses: &[Pose], out: &mut [f64]) {
        pointlight_prior::Prior::coupling_terms(self, poses, out)
    }

    fn mean_lengths(&self) -> Option<[f64; SEGMENT_COUNT]> {
        Some(self.bone_lengths().mean)
    }

    fn sign_logits(&self, frames: &[Points2], fps: f64) -> Option<Vec<[f64; SEGMENT_COUNT]>> {
        self.signs().map(|model| model.logits(frames, fps))
    }

    fn proportion_penalty(&self, lengths: &[f64; SEGMENT_COUNT]) -> f64 {
        self.bone_lengths().proportions.as_ref().map_or(0.0, |p| p.penalty(lengths))
    }

    fn proportions_given(
        &self,
        lengths: &[f64; SEGMENT_COUNT],
        known: &[bool; GROUP_COUNT],
    ) -> Option<[f64; SEGMENT_COUNT]> {
        self.bone_lengths().proportions.as_ref()?.conditional(lengths, known)
    }
}
