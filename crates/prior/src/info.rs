//! What a model records of how it was made: the training parameters, the data, the likelihoods.
//!
//! Plain values, shown in the model card (hence `Serialize`); the model file stores them
//! through its own structs in `format`, which alone fix their byte layout.

use serde::Serialize;

/// Everything that determines a trained model besides the data. Stored in the model file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainParams {
    /// Components of the upper and of the lower GMM.
    pub components: usize,
    /// Components of the (3-D) coupling GMM.
    pub coupling_components: usize,
    /// Seed of EM's initialisation.
    pub seed: u64,
    /// EM stops when the mean log-likelihood gains less than this.
    pub tolerance: f64,
    /// Most EM iterations per restart.
    pub max_iter: usize,
    /// EM restarts per GMM; the best is kept.
    pub n_init: usize,
    /// Lloyd iterations of the k-means initialisation (which stops early at `tolerance`).
    pub kmeans_iter: usize,
    /// Add the left-right mirror image of every training pose.
    pub mirror: bool,
    /// Poses kept per second of motion, picked by time whatever the file's frame rate
    /// (neighbouring frames of 60 or 120 fps capture are near duplicates).
    pub sample_hz: f64,
    /// How long takes are kept from drowning out short ones.
    pub weighting: Weighting,
    /// Added to covariance diagonals, so that a component cannot collapse on a held pose.
    pub reg_covar: f64,
    /// The depth-sign network's shape and training.
    pub signs: SignTraining,
}

/// The most epochs of the depth-sign network's training ([`SignTraining::epochs`]).
pub const MAX_SIGN_EPOCHS: usize = pointlight_mlp::MAX_EPOCHS;

/// The depth-sign network (`signs`): its shape, and how its training views are drawn.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SignTraining {
    /// Hidden layers.
    pub layers: usize,
    /// Width of each hidden layer.
    pub hidden: usize,
    /// Passes over the training poses; 0 trains no sign network.
    pub epochs: usize,
    /// Fresh random cameras per pose and epoch (orthographic and pinhole alternately).
    pub views: usize,
    /// Rows per Adam step.
    pub batch: usize,
    /// Adam's step size in the first epoch.
    pub learning_rate: f64,
    /// The step size's factor from one epoch to the next.
    pub decay: f64,
    /// Click noise of each view: a standard deviation drawn uniformly up to this, pixels.
    pub max_noise_px: f64,
}

impl Default for SignTraining {
    fn default() -> SignTraining {
        SignTraining {
            layers: 2,
            hidden: 128,
            epochs: 20,
            views: 2,
            batch: 256,
            learning_rate: 1e-3,
            decay: 0.9,
            max_noise_px: 5.0,
        }
    }
}

impl Default for TrainParams {
    fn default() -> TrainParams {
        TrainParams {
            components: 10,
            coupling_components: 5,
            seed: 2026,
            tolerance: 1e-4,
            max_iter: 200,
            n_init: 1,
            kmeans_iter: 100,
            mirror: true,
            sample_hz: 30.0,
            // Chosen on the validation subjects (docs/eval.md): salsa's 917 s would be half the data.
            weighting: Weighting { take_seconds: None, subject_seconds: Some(60.0) },
            reg_covar: 3e-3,
            signs: SignTraining::default(),
        }
    }
}

/// Caps on how much motion one take, and one subject, contribute. A take longer than its cap is
/// sampled more sparsely over its whole length (all of its motion is seen, at a lower rate), so
/// that it counts as long as the cap; then a subject whose takes add up to more than its cap has
/// all of them thinned alike. `None` counts every second the same.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Weighting {
    /// Cap on one take's seconds; `None`: no cap.
    pub take_seconds: Option<f64>,
    /// Cap on one subject's seconds; `None`: no cap.
    pub subject_seconds: Option<f64>,
}

impl Weighting {
    /// What command-line flags ask for: exactly the caps given, none at all when `uncapped`, and
    /// the released default ([`TrainParams::default`]) when neither.
    pub fn from_flags(take_seconds: Option<f64>, subject_seconds: Option<f64>, uncapped: bool) -> Weighting {
        let given = Weighting { take_seconds, subject_seconds };
        if uncapped || given != Weighting::default() {
            given
        } else {
            TrainParams::default().weighting
        }
    }
}

/// How sign training went, on fresh views of the training poses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SignFit {
    /// Mean cross-entropy per segment in the last epoch, nats.
    pub final_loss: f64,
    /// Share of counted segment signs the network gets right on one fresh view of every pose.
    pub accuracy: f64,
}

/// Mean log-likelihood per pose of each term and of their sum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TermLikelihoods {
    /// Of the upper term.
    pub upper: f64,
    /// Of the lower term.
    pub lower: f64,
    /// Of the coupling term.
    pub coupling: f64,
    /// Of the whole prior (the three terms' sum).
    pub total: f64,
}

/// The held-out evaluation recorded at training time: poses of the excluded subjects.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldOut {
    /// The excluded subjects.
    pub subjects: Vec<String>,
    /// Their poses scored.
    pub poses: u64,
    /// Mean log-likelihood per pose of their poses.
    pub log_likelihood: TermLikelihoods,
}

/// Where the training poses came from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DataSummary {
    /// What the caller of [`crate::train()`] recorded of the files (see [`crate::Prior::with_data`]).
    pub origin: DataOrigin,
    /// Poses fed to EM (after subsampling and mirroring).
    pub poses: u64,
    /// SHA-256 (hex) of the bits of the training poses before mirroring: tells a change of the
    /// mocap reader apart from a change of the files or of the EM.
    pub poses_digest: String,
}

/// What the training code cannot know of its data: where the files came from, and how they were read.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DataOrigin {
    /// SHA-256 (hex) of the sorted relative file list and the files' contents.
    pub digest: String,
    /// Files read.
    pub files: u64,
    /// Subjects left out of training (held out).
    pub excluded_subjects: Vec<String>,
    /// What each source folder gave, sorted by folder.
    pub sources: Vec<SourceSummary>,
    /// The frame rates the files were read at where their headers were overridden: (path
    /// pattern, fps) rules, first match wins (`train-prior fit --frame-rates`); retraining needs them.
    pub frame_rates: Vec<(String, f64)>,
    /// Globs of the files whose poses made the bone-length statistics (`--lengths-from`); empty: all.
    pub lengths_from: Vec<String>,
}

/// One folder of training files: how much motion it has and how many poses training kept of it
/// (before mirroring), which shows the weighting at work.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SourceSummary {
    /// Relative to the input folder it was found in.
    pub folder: String,
    /// Files read from the folder.
    pub files: u64,
    /// Subjects (people, as [`crate::data::subject_of`] names them) of those files.
    pub subjects: u64,
    /// Distinct bodies among them (subjects retargeted onto one rig are one body), as the
    /// proportion prior counts them ([`crate::proportions::distinct_bodies`]).
    pub bodies: u64,
    /// Seconds of motion in them.
    pub seconds: f64,
    /// Poses training kept of them.
    pub poses: u64,
}

/// Everything recorded about how a model was made, stored in the file and in the model card.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelInfo {
    /// [`crate::FEATURE_SET_ID`] when the model was trained.
    pub feature_set_id: String,
    /// [`crate::FEATURE_VERSION`] when the model was trained.
    pub feature_version: u32,
    /// Hex of [`crate::feature_fingerprint`] when the model was trained.
    pub feature_fingerprint: String,
    /// The training settings.
    pub training: TrainParams,
    /// Where the training poses came from.
    pub data: DataSummary,
    /// Mean log-likelihood per pose of the training poses.
    pub train_log_likelihood: TermLikelihoods,
    /// The held-out evaluation, when subjects were excluded.
    pub held_out: Option<HeldOut>,
    /// How the depth-sign network fitted, when one was trained.
    pub sign_fit: Option<SignFit>,
    /// `CARGO_PKG_VERSION` of the pointlight that wrote the file.
    pub written_by: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_give_the_caps_asked_for_or_the_default() {
        let default = TrainParams::default().weighting;
        assert_eq!(Weighting::from_flags(None, None, false), default);
        assert_ne!(default, Weighting::default());
        assert_eq!(Weighting::from_flags(None, None, true), Weighting::default());
        let take = Weighting::from_flags(Some(10.0), None, false);
        assert_eq!(take, Weighting { take_seconds: Some(10.0), subject_seconds: None });
    }
}
