//! The trained prior: its three GMMs and bone lengths, scoring, and reading and writing its file.

use crate::bones::BoneLengthStats;
use crate::features::{coupling_features, lower_features, upper_features, COUPLING_DIM, LOWER_DIM, UPPER_DIM};
use crate::format::{self, hex, ModelError, ModelErrorKind};
use crate::info::{DataOrigin, HeldOut, ModelInfo, TermLikelihoods};
use crate::proportions::{ProportionPrior, PROPORTION_GROUPS};
use crate::signs::SignModel;
use pointlight_fileio::input::{read_input, Content};
use pointlight_gmm::GaussianMixture;
use pointlight_skeleton::{Pose, Segment};
use std::path::Path;

/// The pose prior: log p(pose) = upper + lower + coupling, each a GMM over body-frame features.
///
/// The split is what makes candidate search cheap: the upper term reads torso, shoulders and
/// arms, the lower term torso, hips and legs, the coupling term torso, shoulders and hips.
#[derive(Clone, Debug, PartialEq)]
pub struct Prior {
    pub(crate) upper: GaussianMixture,
    pub(crate) lower: GaussianMixture,
    pub(crate) coupling: GaussianMixture,
    pub(crate) bones: BoneLengthStats,
    pub(crate) signs: Option<SignModel>,
    pub(crate) info: ModelInfo,
}

/// The bytes of the released model file.
const RELEASED: &[u8] = include_bytes!("../../../models/prior-v1.bin");

/// The largest magnitude of a GMM mean's coordinate: the features are unit directions.
pub const MAX_FEATURE_MEAN: f64 = 2.0;
/// The lowest log-density a term may give a canonical pose: far below what a fit gives (the
/// released model's terms are above -50 there), far above a broken prior's.
pub const MIN_CANONICAL_LOG_DENSITY: f64 = -1e3;

impl Prior {
    /// Assembles a prior; shapes must match the current feature dimensions.
    pub(crate) fn from_parts(
        upper: GaussianMixture,
        lower: GaussianMixture,
        coupling: GaussianMixture,
        bones: BoneLengthStats,
        signs: Option<SignModel>,
        info: ModelInfo,
    ) -> Result<Prior, String> {
        for (name, gmm, dim) in
            [("upper", &upper, UPPER_DIM), ("lower", &lower, LOWER_DIM), ("coupling", &coupling, COUPLING_DIM)]
        {
            if gmm.dim() != dim {
                return Err(format!("{name} GMM has dimension {}, the features have {dim}", gmm.dim()));
            }
        }
        if bones.mean.iter().chain(&bones.std).any(|v| !v.is_finite() || *v < 0.0) {
            return Err("bone-length statistics must be finite and non-negative".into());
        }
        let prior = Prior { upper, lower, coupling, bones, signs, info };
        prior.check_meaningful()?;
        Ok(prior)
    }

    /// A prior that means something: every GMM mean is a feature vector (unit directions, so
    /// within ±[`MAX_FEATURE_MEAN`]), and every term has a finite log-density at the canonical
    /// poses. A checksum re-sealed over means of 1e300, or a fit with an enormous covariance
    /// floor, gives a null log-prior for every frame otherwise.
    fn check_meaningful(&self) -> Result<(), String> {
        for (name, gmm) in [("upper", &self.upper), ("lower", &self.lower), ("coupling", &self.coupling)] {
            if let Some(m) = gmm.means().iter().find(|m| m.is_nan() || m.abs() > MAX_FEATURE_MEAN) {
                return Err(format!("{name} GMM has a mean of {m:e}: its features are unit directions"));
            }
        }
        for (i, pose) in crate::features::canonical_poses().iter().enumerate() {
            let terms = [
                ("upper", self.upper_term(pose)),
                ("lower", self.lower_term(pose)),
                ("coupling", self.coupling_term(pose)),
            ];
            for (name, value) in terms {
                if !value.is_finite() || value < MIN_CANONICAL_LOG_DENSITY {
                    return Err(format!(
                        "the {name} term of canonical pose {i} has log-density {value:e}: the prior says nothing of real poses"
                    ));
                }
            }
        }
        Ok(())
    }

    /// Log-density of the arms given torso and shoulders (−∞ for a degenerate frame).
    pub fn upper_term(&self, pose: &Pose) -> f64 {
        score(&self.upper, &upper_features(pose))
    }

    /// Log-density of the legs given torso and hips (−∞ for a degenerate frame).
    pub fn lower_term(&self, pose: &Pose) -> f64 {
        score(&self.lower, &lower_features(pose))
    }

    /// Log-density of the hip line against the shoulders and torso (−∞ for a degenerate frame).
    pub fn coupling_term(&self, pose: &Pose) -> f64 {
        score(&self.coupling, &coupling_features(pose))
    }

    /// `out[i]` = [`Prior::upper_term`] of `poses[i]`, through the mixture's vectorised scorer (f32
    /// inside, about 1e-5 relative to the f64 term).
    pub fn upper_terms(&self, poses: &[Pose], out: &mut [f64]) {
        score_batch(&self.upper, poses, upper_features, out)
    }

    /// [`Prior::upper_terms`] for [`Prior::lower_term`].
    pub fn lower_terms(&self, poses: &[Pose], out: &mut [f64]) {
        score_batch(&self.lower, poses, lower_features, out)
    }

    /// [`Prior::upper_terms`] for [`Prior::coupling_term`].
    pub fn coupling_terms(&self, poses: &[Pose], out: &mut [f64]) {
        score_batch(&self.coupling, poses, coupling_features, out)
    }

    /// Log-density of the pose: the sum of the three terms.
    pub fn log_prior(&self, pose: &Pose) -> f64 {
        self.upper_term(pose) + self.lower_term(pose) + self.coupling_term(pose)
    }

    /// The bone-length statistics of the training poses that make the default body.
    pub fn bone_lengths(&self) -> &BoneLengthStats {
        &self.bones
    }

    /// The depth-sign network, when the model has one.
    pub fn signs(&self) -> Option<&SignModel> {
        self.signs.as_ref()
    }

    /// The GMM of the upper features.
    pub fn upper_gmm(&self) -> &GaussianMixture {
        &self.upper
    }

    /// The GMM of the lower features.
    pub fn lower_gmm(&self) -> &GaussianMixture {
        &self.lower
    }

    /// The GMM of the coupling features.
    pub fn coupling_gmm(&self) -> &GaussianMixture {
        &self.coupling
    }

    /// How the model was made.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// The released model (`models/prior-v1.bin`), built into the library so that a program
    /// using it needs no file. The model-versioning test checks these bytes against the code.
    pub fn released() -> Prior {
        Prior::from_bytes(RELEASED, "the built-in model").expect("the released model matches this build")
    }

    /// Records where the training data came from (see [`crate::data::data_digest`]).
    pub fn with_data(mut self, origin: DataOrigin) -> Prior {
        self.info.data.origin = origin;
        self
    }

    /// Records the held-out evaluation made at training time.
    pub fn with_held_out(mut self, held_out: HeldOut) -> Prior {
        self.info.held_out = Some(held_out);
        self
    }

    /// The model file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        format::encode(&self.upper, &self.lower, &self.coupling, &self.bones, self.signs.as_ref(), &self.info)
    }

    /// Parses a model file's bytes; `origin` (usually the file name) is named in every error.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Prior, ModelError> {
        let stored = format::decode(bytes, origin)?;
        Prior::from_parts(stored.upper, stored.lower, stored.coupling, stored.bones, stored.signs, stored.info)
            .map_err(|m| ModelError::new(origin, ModelErrorKind::Corrupt(m)))
    }

    /// The checks of `check-model` that need no data: the file parses, its feature fingerprint
    /// matches the current feature code, and re-encoding it reproduces its bytes exactly.
    pub fn verify_bytes(bytes: &[u8], origin: &str) -> Result<Prior, ModelError> {
        let prior = Prior::from_bytes(bytes, origin)?;
        if prior.info.feature_fingerprint != hex(&crate::feature_fingerprint()) {
            return Err(ModelError::new(origin, ModelErrorKind::Fingerprint));
        }
        if prior.to_bytes() != bytes {
            return Err(ModelError::new(origin, ModelErrorKind::Layout));
        }
        Ok(prior)
    }

    /// Reads a model file; errors name the file.
    pub fn load(path: &Path) -> Result<Prior, ModelError> {
        Prior::from_bytes(&Prior::read_file(path)?, &path.display().to_string())
    }

    /// The bytes of a model file, refused at its first bytes when they are not a model's magic
    /// (`/dev/zero` is not read whole).
    pub fn read_file(path: &Path) -> Result<Vec<u8>, ModelError> {
        read_input(path, Content::Magic(&crate::format::MAGIC))
            .map_err(|e| ModelError::io(&path.display().to_string(), &e))
    }

    /// Writes the model file atomically.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let bytes = self.to_bytes();
        pointlight_fileio::write_atomic(path, |w| w.write_all(&bytes))
    }

    /// The readable model card: the metadata of the file plus sizes, bone lengths by name, the
    /// file's checksum and an optional evidence table (e.g. the held-out sweep over K).
    pub fn model_card(&self, evidence: Option<serde_json::Value>) -> serde_json::Value {
        let bones: serde_json::Map<String, serde_json::Value> = Segment::ALL
            .iter()
            .map(|s| {
                (
                    s.name().to_string(),
                    serde_json::json!({"mean_m": self.bones.mean_of(*s), "std_m": self.bones.std_of(*s)}),
                )
            })
            .collect();
        let sizes = |g: &GaussianMixture| serde_json::json!({"components": g.n_components(), "dim": g.dim()});
        let mut card = serde_json::json!({
            "format_version": format::FORMAT_VERSION,
            "checksum_sha256": format::checksum_hex(&self.to_bytes()),
            "model": self.info,
            "gmms": {"upper": sizes(&self.upper), "lower": sizes(&self.lower), "coupling": sizes(&self.coupling)},
            "sign_network_widths": self.signs.as_ref().map(|m| {
                let layers = m.net().layers();
                std::iter::once(layers[0].inputs()).chain(layers.iter().map(|l| l.outputs())).collect::<Vec<_>>()
            }),
            "bone_lengths": bones,
            "proportions": self.bones.proportions.as_ref().map(proportions_card),
        });
        if let Some(table) = evidence {
            card["evidence"] = table;
        }
        card
    }

    /// Bit-for-bit comparison of everything training computes (GMMs, bone lengths, training
    /// parameters, train log-likelihoods); provenance fields are not compared. The error names
    /// the first part that differs.
    pub fn same_parameters(&self, other: &Prior) -> Result<(), String> {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        for (name, a, b) in [
            ("upper", &self.upper, &other.upper),
            ("lower", &self.lower, &other.lower),
            ("coupling", &self.coupling, &other.coupling),
        ] {
            let parts = [
                ("weights", a.weights(), b.weights()),
                ("means", a.means(), b.means()),
                ("covariances", a.covariances(), b.covariances()),
            ];
            for (part, x, y) in parts {
                if a.dim() != b.dim() || bits(x) != bits(y) {
                    return Err(format!("{name} GMM {part} differ"));
                }
            }
        }
        if bits(&self.bones.mean) != bits(&other.bones.mean) || bits(&self.bones.std) != bits(&other.bones.std) {
            return Err("bone-length statistics differ".into());
        }
        let proportion_bits =
            |p: Option<&ProportionPrior>| p.map(|p| (bits(&p.mean), bits(p.covariance.as_flattened()), p.bodies));
        if proportion_bits(self.bones.proportions.as_ref()) != proportion_bits(other.bones.proportions.as_ref()) {
            return Err("proportion priors differ".into());
        }
        let net_bits = |m: Option<&SignModel>| {
            m.map(|m| m.net().layers().iter().map(|l| (bits(l.weights()), bits(l.bias()))).collect::<Vec<_>>())
        };
        if net_bits(self.signs()) != net_bits(other.signs()) {
            return Err("sign networks differ".into());
        }
        let fit_bits = |f: &Option<crate::info::SignFit>| f.map(|f| bits(&[f.final_loss, f.accuracy]));
        if fit_bits(&self.info.sign_fit) != fit_bits(&other.info.sign_fit) {
            return Err("sign network fits differ".into());
        }
        if self.info.training != other.info.training {
            return Err("training parameters differ".into());
        }
        let ll = |t: &TermLikelihoods| bits(&[t.upper, t.lower, t.coupling, t.total]);
        if ll(&self.info.train_log_likelihood) != ll(&other.info.train_log_likelihood) {
            return Err("train log-likelihoods differ".into());
        }
        Ok(())
    }
}

/// The proportion prior as the model card shows it: bodies, and each group's mean share of the
/// groups' summed lengths with its log-length spread.
fn proportions_card(p: &ProportionPrior) -> serde_json::Value {
    let lengths = p.mean.map(f64::exp);
    let total: f64 = lengths.iter().sum();
    let groups: serde_json::Map<String, serde_json::Value> = PROPORTION_GROUPS
        .iter()
        .enumerate()
        .map(|(g, segments)| {
            let name = segments.iter().map(|s| s.name()).collect::<Vec<_>>().join("+");
            let share = lengths[g] / total;
            (name, serde_json::json!({"mean_share": share, "log_sd": p.covariance[g][g].sqrt()}))
        })
        .collect();
    serde_json::json!({"bodies": p.bodies, "groups": groups})
}

/// Whether features can be scored: a degenerate pose (e.g. a zero-length segment) has non-finite
/// ones, and scores −∞ in every term, one pose or a batch.
fn scorable(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

fn score(gmm: &GaussianMixture, x: &[f64]) -> f64 {
    if scorable(x) {
        gmm.log_density(x)
    } else {
        f64::NEG_INFINITY
    }
}

/// Poses whose features are gathered on the stack per batch call: one frame's largest term (64).
const BATCH: usize = 64;

/// Scores the features of `poses` in batches of [`BATCH`] gathered on the stack (no allocation
/// per call).
fn score_batch<const D: usize>(
    gmm: &GaussianMixture,
    poses: &[Pose],
    features: fn(&Pose) -> [f64; D],
    out: &mut [f64],
) {
    let mut rows = [[0.0; D]; BATCH];
    let mut finite = [true; BATCH];
    for (poses, out) in poses.chunks(BATCH).zip(out.chunks_mut(BATCH)) {
        for ((row, ok), pose) in rows.iter_mut().zip(&mut finite).zip(poses) {
            *row = features(pose);
            *ok = scorable(row);
            if !*ok {
                *row = [0.0; D];
            }
        }
        gmm.log_density_batch(rows[..poses.len()].as_flattened(), out);
        for (o, ok) in out.iter_mut().zip(finite) {
            if !ok {
                *o = f64::NEG_INFINITY;
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::features::tests::{dyadic_pose, transform};
    use crate::features::FEATURE_SET_ID;
    use crate::info::{DataSummary, SourceSummary, TrainParams};
    use pointlight_maths::mat3::from_quaternion;
    use pointlight_skeleton::Joint;

    /// A GMM with one component per pose, centred on its features, with a fixed isotropic spread.
    fn gmm_around<const D: usize>(poses: &[Pose], features: fn(&Pose) -> [f64; D]) -> GaussianMixture {
        let k = poses.len();
        let means: Vec<f64> = poses.iter().flat_map(features).collect();
        let mut cov = vec![0.0; k * D * D];
        for c in 0..k {
            for i in 0..D {
                cov[c * D * D + i * D + i] = 0.04;
                if i + 1 < D {
                    // A little correlation, so that the covariance is not diagonal.
                    cov[c * D * D + i * D + i + 1] = 0.01;
                    cov[c * D * D + (i + 1) * D + i] = 0.01;
                }
            }
        }
        GaussianMixture::from_parts(D, vec![1.0 / k as f64; k], means, cov).unwrap()
    }

    /// A small prior around two dyadic poses, with complete metadata.
    pub(crate) fn test_prior() -> Prior {
        let poses = [dyadic_pose(0), dyadic_pose(5)];
        let info = ModelInfo {
            feature_set_id: FEATURE_SET_ID.to_string(),
            feature_version: crate::FEATURE_VERSION,
            feature_fingerprint: hex(&crate::feature_fingerprint()),
            training: TrainParams::default(),
            data: DataSummary {
                origin: DataOrigin {
                    digest: "ab".repeat(32),
                    files: 2,
                    excluded_subjects: vec!["002".into()],
                    sources: vec![SourceSummary {
                        folder: "cmu-cc-bvh/001".into(),
                        files: 2,
                        subjects: 1,
                        bodies: 1,
                        seconds: 1.5,
                        poses: 2,
                    }],
                    frame_rates: vec![("salsa/*.bvh".into(), 60.0)],
                    lengths_from: vec!["cmu-cc-bvh/**".into()],
                },
                poses: 2,
                poses_digest: "ef".repeat(32),
            },
            train_log_likelihood: TermLikelihoods { upper: 1.0, lower: 2.0, coupling: 0.5, total: 3.5 },
            held_out: Some(HeldOut {
                subjects: vec!["002".into()],
                poses: 7,
                log_likelihood: TermLikelihoods { upper: -1.0, lower: -2.0, coupling: 0.25, total: -2.75 },
            }),
            sign_fit: Some(crate::info::SignFit { final_loss: 0.25, accuracy: 0.875 }),
            written_by: env!("CARGO_PKG_VERSION").to_string(),
        };
        let net = pointlight_mlp::Mlp::new(&[crate::signs::SIGN_INPUTS, 3, pointlight_skeleton::SEGMENT_COUNT], 7);
        Prior::from_parts(
            gmm_around(&poses, upper_features),
            gmm_around(&poses, lower_features),
            gmm_around(&poses, coupling_features),
            BoneLengthStats::from_poses(poses.iter()).unwrap(),
            Some(SignModel::new(net.unwrap()).unwrap()),
            info,
        )
        .unwrap()
    }

    fn terms(prior: &Prior, pose: &Pose) -> [f64; 3] {
        [prior.upper_term(pose), prior.lower_term(pose), prior.coupling_term(pose)]
    }

    #[test]
    fn terms_match_the_gmms_and_sum_to_the_log_prior() {
        let prior = test_prior();
        let pose = dyadic_pose(3);
        let [u, l, c] = terms(&prior, &pose);
        assert_eq!(u, prior.upper_gmm().log_density(&upper_features(&pose)));
        assert_eq!(l, prior.lower_gmm().log_density(&lower_features(&pose)));
        assert_eq!(c, prior.coupling_gmm().log_density(&coupling_features(&pose)));
        assert_eq!(prior.log_prior(&pose), u + l + c);
    }

    #[test]
    fn terms_are_invariant_to_global_rotation_but_not_to_reflection() {
        let prior = test_prior();
        let pose = dyadic_pose(2);
        let base = terms(&prior, &pose);
        for q in [[0.2, 1.0, -0.4, 0.3], [1.0, 0.0, 0.7, 0.0], [0.5, 0.5, 0.5, -0.5]] {
            let turned = terms(&prior, &transform(&pose, from_quaternion(q), [0.3, -2.0, 5.0]));
            for (a, b) in turned.iter().zip(&base) {
                assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{a} vs {b}");
            }
        }
        // The depth reflection (what a wrong global depth sign gives) scores differently.
        let mirror_z = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        let reflected = terms(&prior, &transform(&pose, mirror_z, [0.0; 3]));
        for (a, b) in reflected.iter().zip(&base) {
            assert!((a - b).abs() > 1e-3, "reflection must change every term: {a} vs {b}");
        }
    }

    #[test]
    fn each_term_reads_only_its_stated_segments() {
        let prior = test_prior();
        let pose = dyadic_pose(4);
        let [u, l, c] = terms(&prior, &pose);
        let moved = |joints: &[Joint], delta: [f64; 3]| {
            let mut p = pose.points;
            for j in joints {
                for a in 0..3 {
                    p[j.index()][a] += delta[a];
                }
            }
            Pose::new(p)
        };
        // Legs (thighs, shins): upper and coupling identical.
        let legs = moved(&[Joint::LeftKnee, Joint::LeftAnkle, Joint::RightAnkle], [0.125, -0.0625, 0.25]);
        assert_eq!((prior.upper_term(&legs), prior.coupling_term(&legs)), (u, c));
        assert_ne!(prior.lower_term(&legs), l);
        // Arms: lower and coupling identical.
        let arms = moved(&[Joint::LeftElbow, Joint::RightWrist], [-0.25, 0.125, 0.0625]);
        assert_eq!((prior.lower_term(&arms), prior.coupling_term(&arms)), (l, c));
        assert_ne!(prior.upper_term(&arms), u);
        // Hip line turned about the mid-hip (torso unchanged, exactly: dyadic offsets), legs
        // carried along so thighs keep their vectors: only lower and coupling may change.
        let d = [0.0, 0.03125, 0.0625];
        let neg = [-d[0], -d[1], -d[2]];
        let mut p = moved(&[Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle], d).points;
        for j in [Joint::RightHip, Joint::RightKnee, Joint::RightAnkle] {
            for a in 0..3 {
                p[j.index()][a] += neg[a];
            }
        }
        let hips = Pose::new(p);
        assert_eq!(hips.mid_hip(), pose.mid_hip());
        assert_eq!(prior.upper_term(&hips), u);
        assert_ne!(prior.coupling_term(&hips), c);
        // Shoulder line turned about the mid-shoulder, arms carried along: lower identical.
        let mut p = moved(&[Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist], d).points;
        for j in [Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist] {
            for a in 0..3 {
                p[j.index()][a] += neg[a];
            }
        }
        let shoulders = Pose::new(p);
        assert_eq!(shoulders.mid_shoulder(), pose.mid_shoulder());
        assert_eq!(prior.lower_term(&shoulders), l);
        assert_ne!(prior.upper_term(&shoulders), u);
    }

    #[test]
    fn same_parameters_ignores_provenance_but_sees_one_bit() {
        let a = test_prior();
        let b = test_prior().with_data(DataOrigin { digest: "cd".repeat(32), files: 9, ..DataOrigin::default() });
        assert_eq!(a.same_parameters(&b), Ok(()));
        let mut c = test_prior();
        let mut means = c.lower.means().to_vec();
        means[3] = f64::from_bits(means[3].to_bits() ^ 1);
        c.lower =
            GaussianMixture::from_parts(LOWER_DIM, c.lower.weights().to_vec(), means, c.lower.covariances().to_vec())
                .unwrap();
        assert_eq!(a.same_parameters(&c), Err("lower GMM means differ".to_string()));
    }

    #[test]
    fn degenerate_pose_scores_minus_infinity() {
        let prior = test_prior();
        let mut p = dyadic_pose(0).points;
        // Shoulders on the torso line: the upper frame is undefined.
        p[Joint::LeftShoulder.index()] = [0.0, 1.5, 0.0];
        p[Joint::RightShoulder.index()] = [0.0, 1.5, 0.0];
        let pose = Pose::new(p);
        assert_eq!(prior.upper_term(&pose), f64::NEG_INFINITY);
        assert_eq!(prior.log_prior(&pose), f64::NEG_INFINITY);
        assert!(prior.lower_term(&pose).is_finite());
    }
}
