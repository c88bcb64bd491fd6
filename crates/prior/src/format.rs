//! The model file: the only module that knows its byte layout (and the only user of bincode).
//!
//! ```text
//! offset  size  content
//! 0       8     MAGIC "PLPRIOR\x1a"
//! 8       4     format version, u32 little-endian
//! 12      8     payload length L, u64 little-endian
//! 20      L     payload: bincode 2.0.1 (little-endian, fixed-width integers) of `Payload`
//! 20+L    32    SHA-256 of bytes 0 .. 20+L
//! ```
//!
//! Loading checks, in order: magic, version, declared length against the bytes present (and a
//! hard cap, so a forged length cannot ask for a huge allocation), checksum, then decodes
//! under a bincode byte limit and validates every array shape through `GaussianMixture::from_parts`.

use crate::bones::BoneLengthStats;
use crate::features::{COUPLING_DIM, FEATURE_SET_ID, FEATURE_VERSION, LOWER_DIM, UPPER_DIM};
use crate::info::{
    DataOrigin, DataSummary, HeldOut, ModelInfo, SignFit, SignTraining, SourceSummary, TermLikelihoods, TrainParams,
    Weighting,
};
use crate::proportions::{ProportionPrior, GROUP_COUNT};
use crate::signs::SignModel;
use pointlight_gmm::GaussianMixture;
use pointlight_mlp::Mlp;
use pointlight_skeleton::SEGMENT_COUNT;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The first 8 bytes of every model file.
pub const MAGIC: [u8; 8] = *b"PLPRIOR\x1a";
/// The only layout this build reads and writes. Bump on any change to `Payload` or the header.
pub const FORMAT_VERSION: u32 = 5;
const HEADER_LEN: usize = 20;
const CHECKSUM_LEN: usize = 32;
/// Far above a real model (~300 KB); bounds every allocation made while decoding.
const MAX_PAYLOAD: usize = 16 << 20;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding().with_limit::<MAX_PAYLOAD>()
}

// The stored structs: bincode writes a struct as its fields in order, with fixed-width integers
// (u64 where the model has usize), so these definitions are the layout. The model's own types
// convert to and from them field by field; a change to those types (or their derives) cannot
// change the bytes.

/// A GMM as plain arrays (see `GaussianMixture::from_parts`).
#[derive(Serialize, Deserialize)]
struct GmmArrays {
    dim: u64,
    weights: Vec<f64>,
    means: Vec<f64>,
    covariances: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct Payload {
    info: StoredInfo,
    upper: GmmArrays,
    lower: GmmArrays,
    coupling: GmmArrays,
    bones: StoredBones,
    signs: Option<Vec<StoredLayer>>,
}

/// One dense layer of the sign network (see `Mlp::from_parts`).
#[derive(Serialize, Deserialize)]
struct StoredLayer {
    inputs: u64,
    outputs: u64,
    weights: Vec<f64>,
    bias: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct StoredInfo {
    feature_set_id: String,
    feature_version: u32,
    feature_fingerprint: String,
    training: StoredTrainParams,
    data: StoredDataSummary,
    train_log_likelihood: StoredLikelihoods,
    held_out: Option<StoredHeldOut>,
    sign_fit: Option<StoredSignFit>,
    written_by: String,
}

#[derive(Serialize, Deserialize)]
struct StoredSignFit {
    final_loss: f64,
    accuracy: f64,
}

#[derive(Serialize, Deserialize)]
struct StoredTrainParams {
    components: u64,
    coupling_components: u64,
    seed: u64,
    tolerance: f64,
    max_iter: u64,
    n_init: u64,
    kmeans_iter: u64,
    mirror: bool,
    sample_hz: f64,
    take_seconds: Option<f64>,
    subject_seconds: Option<f64>,
    reg_covar: f64,
    sign_layers: u64,
    sign_hidden: u64,
    sign_epochs: u64,
    sign_views: u64,
    sign_batch: u64,
    sign_learning_rate: f64,
    sign_decay: f64,
    sign_max_noise_px: f64,
}

/// `DataSummary` with its `DataOrigin` inline (a struct's bytes are its fields').
#[derive(Serialize, Deserialize)]
struct StoredDataSummary {
    digest: String,
    files: u64,
    excluded_subjects: Vec<String>,
    sources: Vec<StoredSource>,
    frame_rates: Vec<(String, f64)>,
    lengths_from: Vec<String>,
    poses: u64,
    poses_digest: String,
}

#[derive(Serialize, Deserialize)]
struct StoredSource {
    folder: String,
    files: u64,
    subjects: u64,
    bodies: u64,
    seconds: f64,
    poses: u64,
}

#[derive(Serialize, Deserialize)]
struct StoredLikelihoods {
    upper: f64,
    lower: f64,
    coupling: f64,
    total: f64,
}

#[derive(Serialize, Deserialize)]
struct StoredHeldOut {
    subjects: Vec<String>,
    poses: u64,
    log_likelihood: StoredLikelihoods,
}

#[derive(Serialize, Deserialize)]
struct StoredBones {
    mean: [f64; SEGMENT_COUNT],
    std: [f64; SEGMENT_COUNT],
    proportions: Option<StoredProportions>,
}

/// See [`ProportionPrior::new`].
#[derive(Serialize, Deserialize)]
struct StoredProportions {
    mean: [f64; GROUP_COUNT],
    covariance: [[f64; GROUP_COUNT]; GROUP_COUNT],
    bodies: u32,
}

impl StoredInfo {
    /// Destructures every struct, so that a field added to the model's types fails to compile here.
    fn new(info: &ModelInfo) -> StoredInfo {
        let ModelInfo {
            feature_set_id,
            feature_version,
            feature_fingerprint,
            training,
            data,
            train_log_likelihood,
            held_out,
            sign_fit,
            written_by,
        } = info.clone();
        let TrainParams {
            components,
            coupling_components,
            seed,
            tolerance,
            max_iter,
            n_init,
            kmeans_iter,
            mirror,
            sample_hz,
            weighting: Weighting { take_seconds, subject_seconds },
            reg_covar,
            signs: SignTraining { layers, hidden, epochs, views, batch, learning_rate, decay, max_noise_px },
        } = training;
        let DataSummary { origin, poses, poses_digest } = data;
        let DataOrigin { digest, files, excluded_subjects, sources, frame_rates, lengths_from } = origin;
        let sources = sources
            .into_iter()
            .map(|SourceSummary { folder, files, subjects, bodies, seconds, poses }| StoredSource {
                folder,
                files,
                subjects,
                bodies,
                seconds,
                poses,
            })
            .collect();
        StoredInfo {
            feature_set_id,
            feature_version,
            feature_fingerprint,
            training: StoredTrainParams {
                components: components as u64,
                coupling_components: coupling_components as u64,
                seed,
                tolerance,
                max_iter: max_iter as u64,
                n_init: n_init as u64,
                kmeans_iter: kmeans_iter as u64,
                mirror,
                sample_hz,
                take_seconds,
                subject_seconds,
                reg_covar,
                sign_layers: layers as u64,
                sign_hidden: hidden as u64,
                sign_epochs: epochs as u64,
                sign_views: views as u64,
                sign_batch: batch as u64,
                sign_learning_rate: learning_rate,
                sign_decay: decay,
                sign_max_noise_px: max_noise_px,
            },
            data: StoredDataSummary {
                digest,
                files,
                excluded_subjects,
                sources,
                frame_rates,
                lengths_from,
                poses,
                poses_digest,
            },
            train_log_likelihood: StoredLikelihoods::new(train_log_likelihood),
            held_out: held_out.map(|HeldOut { subjects, poses, log_likelihood }| StoredHeldOut {
                subjects,
                poses,
                log_likelihood: StoredLikelihoods::new(log_likelihood),
            }),
            sign_fit: sign_fit.map(|SignFit { final_loss, accuracy }| StoredSignFit { final_loss, accuracy }),
            written_by,
        }
    }

    /// Every number of the card, named: a forged NaN there would be printed and compared
    /// (`check-model`), though no reconstruction reads it.
    fn numbers(&self) -> Vec<(&'static str, f64)> {
        let t = &self.training;
        let mut numbers = vec![
            ("tolerance", t.tolerance),
            ("sample_hz", t.sample_hz),
            ("reg_covar", t.reg_covar),
            ("sign_learning_rate", t.sign_learning_rate),
            ("sign_decay", t.sign_decay),
            ("sign_max_noise_px", t.sign_max_noise_px),
        ];
        numbers.extend(t.take_seconds.map(|v| ("take_seconds", v)));
        numbers.extend(t.subject_seconds.map(|v| ("subject_seconds", v)));
        let mut likelihoods = |l: &StoredLikelihoods| {
            numbers.extend([("log-likelihood", l.upper), ("log-likelihood", l.lower)]);
            numbers.extend([("log-likelihood", l.coupling), ("log-likelihood", l.total)]);
        };
        likelihoods(&self.train_log_likelihood);
        if let Some(held_out) = &self.held_out {
            likelihoods(&held_out.log_likelihood);
        }
        if let Some(fit) = &self.sign_fit {
            numbers.extend([("sign network loss", fit.final_loss), ("sign network accuracy", fit.accuracy)]);
        }
        numbers.extend(self.data.frame_rates.iter().map(|(_, fps)| ("frame rate", *fps)));
        numbers.extend(self.data.sources.iter().map(|s| ("seconds of a source", s.seconds)));
        numbers
    }

    fn into_info(self) -> ModelInfo {
        let StoredInfo {
            feature_set_id,
            feature_version,
            feature_fingerprint,
            training: t,
            data: d,
            train_log_likelihood,
            held_out,
            sign_fit,
            written_by,
        } = self;
        ModelInfo {
            feature_set_id,
            feature_version,
            feature_fingerprint,
            training: TrainParams {
                components: t.components as usize,
                coupling_components: t.coupling_components as usize,
                seed: t.seed,
                tolerance: t.tolerance,
                max_iter: t.max_iter as usize,
                n_init: t.n_init as usize,
                kmeans_iter: t.kmeans_iter as usize,
                mirror: t.mirror,
                sample_hz: t.sample_hz,
                weighting: Weighting { take_seconds: t.take_seconds, subject_seconds: t.subject_seconds },
                reg_covar: t.reg_covar,
                signs: SignTraining {
                    layers: t.sign_layers as usize,
                    hidden: t.sign_hidden as usize,
                    epochs: t.sign_epochs as usize,
                    views: t.sign_views as usize,
                    batch: t.sign_batch as usize,
                    learning_rate: t.sign_learning_rate,
                    decay: t.sign_decay,
                    max_noise_px: t.sign_max_noise_px,
                },
            },
            data: DataSummary {
                origin: DataOrigin {
                    digest: d.digest,
                    files: d.files,
                    excluded_subjects: d.excluded_subjects,
                    sources: d
                        .sources
                        .into_iter()
                        .map(|s| SourceSummary {
                            folder: s.folder,
                            files: s.files,
                            subjects: s.subjects,
                            bodies: s.bodies,
                            seconds: s.seconds,
                            poses: s.poses,
                        })
                        .collect(),
                    frame_rates: d.frame_rates,
                    lengths_from: d.lengths_from,
                },
                poses: d.poses,
                poses_digest: d.poses_digest,
            },
            train_log_likelihood: train_log_likelihood.into_likelihoods(),
            held_out: held_out.map(|h| HeldOut {
                subjects: h.subjects,
                poses: h.poses,
                log_likelihood: h.log_likelihood.into_likelihoods(),
            }),
            sign_fit: sign_fit.map(|f| SignFit { final_loss: f.final_loss, accuracy: f.accuracy }),
            written_by,
        }
    }
}

impl StoredLikelihoods {
    fn new(TermLikelihoods { upper, lower, coupling, total }: TermLikelihoods) -> StoredLikelihoods {
        StoredLikelihoods { upper, lower, coupling, total }
    }

    fn into_likelihoods(self) -> TermLikelihoods {
        TermLikelihoods { upper: self.upper, lower: self.lower, coupling: self.coupling, total: self.total }
    }
}

/// What a model file holds, decoded and checked against the current features.
pub(crate) struct Stored {
    pub upper: GaussianMixture,
    pub lower: GaussianMixture,
    pub coupling: GaussianMixture,
    pub bones: BoneLengthStats,
    pub signs: Option<SignModel>,
    pub info: ModelInfo,
}

/// What is wrong with a model file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelErrorKind {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Io(String),
    /// The file does not start with [`MAGIC`].
    #[error("not a pointlight prior model (bad magic number)")]
    BadMagic,
    /// The file is shorter than its header says.
    #[error("truncated: {needed} bytes expected, {got} present")]
    Truncated {
        /// Bytes the header announces.
        needed: u64,
        /// Bytes present.
        got: u64,
    },
    /// Written by a newer pointlight.
    #[error("model format version {found} is newer than this build reads (version {supported}); update pointlight")]
    NewerVersion {
        /// The file's format version.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// An older layout this build no longer reads.
    #[error("model format version {found} is not one this build reads (version {supported}): retrain the model with `train-prior fit`, or use the pointlight that wrote it")]
    UnknownVersion {
        /// The file's format version.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The SHA-256 of the payload does not match.
    #[error("checksum mismatch: the file is corrupt")]
    Checksum,
    /// The payload does not decode.
    #[error("corrupt payload: {0}")]
    Corrupt(String),
    /// Trained on other features than this build computes.
    #[error("trained with features {found} v{found_version}, this build computes {expected} v{expected_version}; retrain the model")]
    Features {
        /// The file's feature set.
        found: String,
        /// The file's feature version.
        found_version: u32,
        /// This build's feature set.
        expected: String,
        /// This build's feature version.
        expected_version: u32,
    },
    #[error(
        "feature fingerprint differs from the current feature code: the features changed without a new FEATURE_VERSION"
    )]
    /// Same feature version, different feature code.
    Fingerprint,
    /// Decoding then encoding does not give the file's bytes back.
    #[error("re-encoding the model gives different bytes: the file layout changed without a new FORMAT_VERSION")]
    Layout,
}

/// A model file that could not be used, naming the file (or other origin).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {kind}")]
pub struct ModelError {
    /// The file's path, or what else the bytes came from.
    pub origin: String,
    /// What is wrong.
    pub kind: ModelErrorKind,
}

impl ModelError {
    pub(crate) fn new(origin: &str, kind: ModelErrorKind) -> ModelError {
        ModelError { origin: origin.to_string(), kind }
    }

    pub(crate) fn io(origin: &str, e: &std::io::Error) -> ModelError {
        ModelError::new(origin, ModelErrorKind::Io(e.to_string()))
    }
}

/// Hex SHA-256 of the file's bytes, as shown in the model card.
pub fn checksum_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The model file's bytes.
pub(crate) fn encode(
    upper: &GaussianMixture,
    lower: &GaussianMixture,
    coupling: &GaussianMixture,
    bones: &BoneLengthStats,
    signs: Option<&SignModel>,
    info: &ModelInfo,
) -> Vec<u8> {
    let arrays = |g: &GaussianMixture| GmmArrays {
        dim: g.dim() as u64,
        weights: g.weights().to_vec(),
        means: g.means().to_vec(),
        covariances: g.covariances().to_vec(),
    };
    let payload = Payload {
        info: StoredInfo::new(info),
        upper: arrays(upper),
        lower: arrays(lower),
        coupling: arrays(coupling),
        bones: StoredBones {
            mean: bones.mean,
            std: bones.std,
            proportions: bones.proportions.as_ref().map(|p| StoredProportions {
                mean: p.mean,
                covariance: p.covariance,
                bodies: p.bodies,
            }),
        },
        signs: signs.map(|m| {
            m.net()
                .layers()
                .iter()
                .map(|l| StoredLayer {
                    inputs: l.inputs() as u64,
                    outputs: l.outputs() as u64,
                    weights: l.weights().to_vec(),
                    bias: l.bias().to_vec(),
                })
                .collect()
        }),
    };
    // Encoding plain structs into a Vec only fails past the limit, which a model cannot reach.
    let body = bincode::serde::encode_to_vec(&payload, config()).expect("model payload exceeds MAX_PAYLOAD");
    let mut out = Vec::with_capacity(HEADER_LEN + body.len() + CHECKSUM_LEN);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    let sum = Sha256::digest(&out);
    out.extend_from_slice(&sum);
    out
}

/// What bincode found wrong with a payload, in words (its own Display is its Debug text).
fn described(e: &bincode::error::DecodeError) -> String {
    use bincode::error::DecodeError::*;
    match e {
        UnexpectedEnd { additional } => format!("the payload ends {additional} bytes early"),
        LimitExceeded => "a count in the payload is larger than the format allows".into(),
        Utf8 { .. } => "a text in the payload is not UTF-8".into(),
        UnexpectedVariant { found, .. } => format!("a variant number {found} that the format does not have"),
        InvalidBooleanValue(v) => format!("a true/false field holds {v}"),
        OutsideUsizeRange(v) => format!("a count of {v}, beyond this machine's range"),
        other => format!("the payload does not decode ({other})"),
    }
}

/// Parses a model file's bytes; `origin` (usually the file name) is named in every error.
pub(crate) fn decode(bytes: &[u8], origin: &str) -> Result<Stored, ModelError> {
    let err = |kind| ModelError::new(origin, kind);
    let truncated = |needed: usize| err(ModelErrorKind::Truncated { needed: needed as u64, got: bytes.len() as u64 });
    let magic_len = bytes.len().min(MAGIC.len());
    if bytes[..magic_len] != MAGIC[..magic_len] {
        return Err(err(ModelErrorKind::BadMagic));
    }
    if bytes.len() < HEADER_LEN {
        return Err(truncated(HEADER_LEN));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version > FORMAT_VERSION {
        return Err(err(ModelErrorKind::NewerVersion { found: version, supported: FORMAT_VERSION }));
    }
    if version != FORMAT_VERSION {
        return Err(err(ModelErrorKind::UnknownVersion { found: version, supported: FORMAT_VERSION }));
    }
    let declared = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    if declared > MAX_PAYLOAD as u64 {
        return Err(err(ModelErrorKind::Corrupt(format!(
            "declared payload of {declared} bytes exceeds the {MAX_PAYLOAD}-byte limit"
        ))));
    }
    let body_end = HEADER_LEN + declared as usize;
    let total = body_end + CHECKSUM_LEN;
    if bytes.len() < total {
        return Err(truncated(total));
    }
    if bytes.len() > total {
        return Err(err(ModelErrorKind::Corrupt(format!("{} bytes after the checksum", bytes.len() - total))));
    }
    if Sha256::digest(&bytes[..body_end])[..] != bytes[body_end..] {
        return Err(err(ModelErrorKind::Checksum));
    }
    let body = &bytes[HEADER_LEN..body_end];
    let (payload, used): (Payload, usize) =
        bincode::serde::decode_from_slice(body, config()).map_err(|e| err(ModelErrorKind::Corrupt(described(&e))))?;
    if used != body.len() {
        return Err(err(ModelErrorKind::Corrupt(format!("{} unread bytes in the payload", body.len() - used))));
    }
    if let Some((field, value)) = payload.info.numbers().into_iter().find(|(_, v)| !v.is_finite()) {
        return Err(err(ModelErrorKind::Corrupt(format!("the model card's {field} is {value}"))));
    }
    let info = payload.info.into_info();
    if info.feature_set_id != FEATURE_SET_ID || info.feature_version != FEATURE_VERSION {
        return Err(err(ModelErrorKind::Features {
            found: info.feature_set_id.clone(),
            found_version: info.feature_version,
            expected: FEATURE_SET_ID.to_string(),
            expected_version: FEATURE_VERSION,
        }));
    }
    // The dimension is checked before `from_parts` sees it: a forged one must not reach size arithmetic.
    let gmm = |name: &str, a: GmmArrays, dim: usize| {
        if a.dim != dim as u64 {
            return Err(err(ModelErrorKind::Corrupt(format!(
                "{name} GMM has dimension {}, the features have {dim}",
                a.dim
            ))));
        }
        GaussianMixture::from_parts(dim, a.weights, a.means, a.covariances)
            .map_err(|e| err(ModelErrorKind::Corrupt(format!("{name} GMM: {e}"))))
    };
    let upper = gmm("upper", payload.upper, UPPER_DIM)?;
    let lower = gmm("lower", payload.lower, LOWER_DIM)?;
    let coupling = gmm("coupling", payload.coupling, COUPLING_DIM)?;
    let proportions = payload
        .bones
        .proportions
        .map(|p| {
            ProportionPrior::new(p.mean, p.covariance, p.bodies).ok_or_else(|| {
                err(ModelErrorKind::Corrupt(
                    "the proportion prior's covariance is not symmetric positive definite, or a value is not finite"
                        .into(),
                ))
            })
        })
        .transpose()?;
    // The mean body is where a reconstruction without lengths starts: a forged one must be refused
    // here, naming the model, not later against the clicks.
    let lengths = pointlight_skeleton::ranges::BONE_LENGTH;
    if let Some(i) = (0..SEGMENT_COUNT).find(|&i| !lengths.contains(payload.bones.mean[i])) {
        return Err(err(ModelErrorKind::Corrupt(format!(
            "the mean body's {} is {} m, outside {} to {} m",
            pointlight_skeleton::Segment::ALL[i].name(),
            payload.bones.mean[i],
            lengths.min,
            lengths.max
        ))));
    }
    let height = pointlight_skeleton::ranges::HEIGHT;
    let tall = pointlight_skeleton::ranges::implied_height(&payload.bones.mean);
    if !height.contains(tall) {
        return Err(err(ModelErrorKind::Corrupt(format!(
            "the mean body stands {tall:.3} m tall, outside {} to {} m",
            height.min, height.max
        ))));
    }
    if payload.bones.std.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
        return Err(err(ModelErrorKind::Corrupt("a bone length's spread is negative or not finite".into())));
    }
    let bones = BoneLengthStats { mean: payload.bones.mean, std: payload.bones.std, proportions };
    let signs =
        payload.signs.map(|layers| sign_model(layers).map_err(|e| err(ModelErrorKind::Corrupt(e)))).transpose()?;
    Ok(Stored { upper, lower, coupling, bones, signs, info })
}

/// The sign network from its stored layers; widths are checked against `pointlight_mlp`'s caps
/// before any size arithmetic.
fn sign_model(layers: Vec<StoredLayer>) -> Result<SignModel, String> {
    let width = |w: u64| usize::try_from(w).ok().filter(|&w| w <= pointlight_mlp::MAX_WIDTH);
    let parts = layers
        .into_iter()
        .map(|l| match (width(l.inputs), width(l.outputs)) {
            (Some(inputs), Some(outputs)) => Ok((inputs, outputs, l.weights, l.bias)),
            _ => Err(format!("sign network layer of {} × {} exceeds the width limit", l.inputs, l.outputs)),
        })
        .collect::<Result<Vec<_>, String>>()?;
    let net = Mlp::from_parts(parts).map_err(|e| format!("sign network: {e}"))?;
    SignModel::new(net).map_err(|e| format!("sign network: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tests::test_prior;
    use crate::model::Prior;
    use rand::{RngCore, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn kind(bytes: &[u8]) -> ModelErrorKind {
        Prior::from_bytes(bytes, "m.bin").unwrap_err().kind
    }

    /// The test model's payload changed by `edit` and re-sealed, decoded: the message it is
    /// refused with as corrupt (any other outcome fails the test).
    fn corrupt_after(edit: impl FnOnce(&mut Payload)) -> String {
        let bytes = test_prior().to_bytes();
        let body = &bytes[HEADER_LEN..bytes.len() - CHECKSUM_LEN];
        let (mut payload, _): (Payload, usize) = bincode::serde::decode_from_slice(body, config()).unwrap();
        edit(&mut payload);
        let forged = reseal(&bytes, |b| *b = bincode::serde::encode_to_vec(&payload, config()).unwrap());
        match kind(&forged) {
            ModelErrorKind::Corrupt(message) => message,
            other => panic!("{other:?}"),
        }
    }

    /// Rewrites the payload with `edit` and a valid checksum: what a forger (or a buggy writer) produces.
    fn reseal(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
        let mut body = bytes[HEADER_LEN..bytes.len() - CHECKSUM_LEN].to_vec();
        edit(&mut body);
        let mut out = bytes[..12].to_vec();
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&body);
        let sum = Sha256::digest(&out);
        out.extend_from_slice(&sum);
        out
    }

    /// A model built by hand with every field set (1-D GMMs: the layout does not check shapes).
    fn golden_contents() -> (GaussianMixture, GaussianMixture, GaussianMixture, BoneLengthStats, SignModel, ModelInfo) {
        let gmm = |m: f64| GaussianMixture::from_parts(1, vec![0.25, 0.75], vec![m, -m], vec![0.5, 2.0]).unwrap();
        let info = ModelInfo {
            feature_set_id: "golden".into(),
            feature_version: 3,
            feature_fingerprint: "0123".into(),
            training: TrainParams {
                components: 2,
                coupling_components: 1,
                seed: 7,
                tolerance: 0.125,
                max_iter: 9,
                n_init: 2,
                kmeans_iter: 4,
                mirror: true,
                sample_hz: 30.0,
                weighting: Weighting { take_seconds: None, subject_seconds: Some(60.0) },
                reg_covar: 0.001,
                signs: SignTraining {
                    layers: 1,
                    hidden: 3,
                    epochs: 4,
                    views: 2,
                    batch: 8,
                    learning_rate: 0.5,
                    decay: 0.75,
                    max_noise_px: 2.5,
                },
            },
            data: DataSummary {
                origin: DataOrigin {
                    digest: "ab".into(),
                    files: 2,
                    excluded_subjects: vec!["002".into()],
                    sources: vec![SourceSummary {
                        folder: "cmu/001".into(),
                        files: 2,
                        subjects: 1,
                        bodies: 1,
                        seconds: 1.5,
                        poses: 3,
                    }],
                    frame_rates: vec![("salsa/*.bvh".into(), 60.0)],
                    lengths_from: vec!["cmu/**".into()],
                },
                poses: 3,
                poses_digest: "ef".into(),
            },
            train_log_likelihood: TermLikelihoods { upper: 1.0, lower: 2.0, coupling: 0.5, total: 3.5 },
            held_out: Some(HeldOut {
                subjects: vec!["002".into()],
                poses: 5,
                log_likelihood: TermLikelihoods { upper: -1.0, lower: -2.0, coupling: 0.25, total: -2.75 },
            }),
            sign_fit: Some(SignFit { final_loss: 0.375, accuracy: 0.9375 }),
            written_by: "0.1.0".into(),
        };
        let (inputs, hidden) = (crate::signs::SIGN_INPUTS, 3);
        let layer = |inputs: usize, outputs: usize| {
            let weights = (0..inputs * outputs).map(|i| (i % 9) as f64 / 8.0 - 0.5).collect();
            (inputs, outputs, weights, (0..outputs).map(|o| o as f64 / 4.0).collect())
        };
        let net = Mlp::from_parts(vec![layer(inputs, hidden), layer(hidden, SEGMENT_COUNT)]).unwrap();
        let covariance = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 0.01 } else { 0.002 }));
        let proportions = ProportionPrior::new(std::array::from_fn(|g| g as f64 / 8.0 - 0.375), covariance, 5);
        let bones = BoneLengthStats {
            mean: std::array::from_fn(|i| 0.25 + i as f64 / 16.0),
            std: std::array::from_fn(|i| i as f64 / 64.0),
            proportions: Some(proportions.unwrap()),
        };
        (gmm(1.0), gmm(2.0), gmm(0.5), bones, SignModel::new(net).unwrap(), info)
    }

    /// The bytes of `golden_contents` in format version 5 (version 4's, checked the same way, plus
    /// each source's body count and the proportion prior): a change of layout has to show here
    /// (and come with a new FORMAT_VERSION).
    const GOLDEN: &[u8] = include_bytes!("../testdata/golden-format-v5.bin");

    #[test]
    fn the_layout_is_the_committed_one() {
        let (upper, lower, coupling, bones, signs, info) = golden_contents();
        assert_eq!(encode(&upper, &lower, &coupling, &bones, Some(&signs), &info), GOLDEN);
        let body = &GOLDEN[HEADER_LEN..GOLDEN.len() - CHECKSUM_LEN];
        let (payload, used): (Payload, usize) = bincode::serde::decode_from_slice(body, config()).unwrap();
        assert_eq!(used, body.len());
        assert_eq!(payload.info.into_info(), info);
        assert_eq!((payload.bones.mean, payload.bones.std), (bones.mean, bones.std));
        let (stored, want) = (payload.bones.proportions.unwrap(), bones.proportions.unwrap());
        assert_eq!((stored.mean, stored.covariance, stored.bodies), (want.mean, want.covariance, want.bodies));
        for (stored, gmm) in [(payload.upper, upper), (payload.lower, lower), (payload.coupling, coupling)] {
            let parts = (gmm.dim() as u64, gmm.weights().to_vec(), gmm.means().to_vec(), gmm.covariances().to_vec());
            assert_eq!((stored.dim, stored.weights, stored.means, stored.covariances), parts);
        }
        let stored: Vec<_> =
            payload.signs.unwrap().into_iter().map(|l| (l.inputs, l.outputs, l.weights, l.bias)).collect();
        let layers: Vec<_> = signs
            .net()
            .layers()
            .iter()
            .map(|l| (l.inputs() as u64, l.outputs() as u64, l.weights().to_vec(), l.bias().to_vec()))
            .collect();
        assert_eq!(stored, layers);
    }

    #[test]
    fn a_forged_proportion_prior_is_refused_by_name() {
        let bytes = test_prior().to_bytes();
        let body = &bytes[HEADER_LEN..bytes.len() - CHECKSUM_LEN];
        let identity = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 0.01 } else { 0.0 }));
        let mut asymmetric = identity;
        asymmetric[0][1] = 0.005;
        let mut negative = identity;
        negative[3][3] = -0.01;
        for covariance in [asymmetric, negative, [[f64::NAN; GROUP_COUNT]; GROUP_COUNT]] {
            let (mut payload, _): (Payload, usize) = bincode::serde::decode_from_slice(body, config()).unwrap();
            payload.bones.proportions = Some(StoredProportions { mean: [0.0; GROUP_COUNT], covariance, bodies: 5 });
            let forged = reseal(&bytes, |b| *b = bincode::serde::encode_to_vec(&payload, config()).unwrap());
            let ModelErrorKind::Corrupt(message) = decode(&forged, "m.bin").err().unwrap().kind else {
                panic!("not refused as corrupt")
            };
            assert!(message.contains("proportion prior"), "{message}");
        }
    }

    #[test]
    fn a_forged_number_on_the_card_is_refused_by_name() {
        let message = corrupt_after(|p| p.info.training.sample_hz = f64::NAN);
        assert!(message.contains("sample_hz is NaN"), "{message}");
        let message = corrupt_after(|p| p.info.train_log_likelihood.total = f64::INFINITY);
        assert!(message.contains("log-likelihood is inf"), "{message}");
    }

    #[test]
    fn a_forged_mean_body_is_refused_by_name() {
        use pointlight_skeleton::Segment;
        for (segment, length, says) in [
            (Segment::Hips, 0.0, "hips is 0 m"),
            (Segment::Torso, f64::NAN, "torso is NaN m"),
            (Segment::LeftShin, 1e9, "outside"),
            (Segment::Torso, 1.5, "the mean body stands 3.1"),
        ] {
            let message = corrupt_after(|p| p.bones.mean[segment.index()] = length);
            assert!(message.contains(says), "{message}");
        }
    }

    #[test]
    fn round_trip_is_exact_and_re_encodes_to_the_same_bytes() {
        let prior = test_prior();
        let bytes = prior.to_bytes();
        let back = Prior::verify_bytes(&bytes, "m.bin").unwrap();
        assert_eq!(back, prior);
        assert_eq!(back.to_bytes(), bytes);
        assert_eq!(&bytes[..8], &MAGIC);
    }

    #[test]
    fn header_faults_are_named() {
        let bytes = test_prior().to_bytes();
        let mut bad = bytes.clone();
        bad[0] = b'X';
        assert_eq!(kind(&bad), ModelErrorKind::BadMagic);
        let mut newer = bytes.clone();
        newer[8..12].copy_from_slice(&7u32.to_le_bytes());
        assert_eq!(kind(&newer), ModelErrorKind::NewerVersion { found: 7, supported: FORMAT_VERSION });
        let msg = Prior::from_bytes(&newer, "models/prior-v7.bin").unwrap_err().to_string();
        assert!(
            msg.contains("models/prior-v7.bin")
                && msg.contains("version 7")
                && msg.contains(&format!("version {FORMAT_VERSION}")),
            "{msg}"
        );
        let mut zero = bytes.clone();
        zero[8..12].copy_from_slice(&0u32.to_le_bytes());
        assert_eq!(kind(&zero), ModelErrorKind::UnknownVersion { found: 0, supported: FORMAT_VERSION });
        let mut flipped = bytes.clone();
        flipped[HEADER_LEN + 5] ^= 0x10;
        assert_eq!(kind(&flipped), ModelErrorKind::Checksum);
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(matches!(kind(&longer), ModelErrorKind::Corrupt(_)));
        let mut huge = bytes.clone();
        huge[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(kind(&huge), ModelErrorKind::Corrupt(_)));
    }

    #[test]
    fn every_truncation_is_an_error() {
        let bytes = test_prior().to_bytes();
        for len in 0..bytes.len() {
            let k = kind(&bytes[..len]);
            if len >= MAGIC.len() || len == 0 {
                assert!(matches!(k, ModelErrorKind::Truncated { .. }), "length {len}: {k:?}");
            }
        }
    }

    #[test]
    fn random_byte_flips_never_panic_nor_load() {
        let bytes = test_prior().to_bytes();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut next = || rng.next_u64();
        for _ in 0..3000 {
            let mut bad = bytes.clone();
            for _ in 0..1 + next() % 3 {
                let at = (next() % bad.len() as u64) as usize;
                bad[at] ^= 1 << (next() % 8);
            }
            assert!(Prior::from_bytes(&bad, "m.bin").is_err());
        }
    }

    #[test]
    fn resealed_garbage_is_rejected_without_huge_allocations() {
        let bytes = test_prior().to_bytes();
        // Every single-byte change of the payload with a valid checksum: decoding may succeed
        // (a changed number) or fail, but must never panic. Lengths are fixed 8-byte integers,
        // so some of these declare vectors of ~2^60 elements.
        let body_len = bytes.len() - HEADER_LEN - CHECKSUM_LEN;
        for at in 0..body_len {
            let forged = reseal(&bytes, |b| b[at] ^= 0xA5);
            let _ = Prior::from_bytes(&forged, "m.bin");
        }
        // Cut payloads with a valid checksum are errors.
        for cut in [1, 8, body_len / 2, body_len - 1] {
            let forged = reseal(&bytes, |b| b.truncate(cut));
            let ModelErrorKind::Corrupt(message) = kind(&forged) else { panic!("cut at {cut}: not corrupt") };
            // In words, not bincode's Debug text ("UnexpectedEnd { additional: 6 }").
            assert!(!message.contains('{'), "cut at {cut}: {message}");
        }
        // Trailing bytes inside the payload.
        let forged = reseal(&bytes, |b| b.extend_from_slice(&[0; 4]));
        assert!(matches!(kind(&forged), ModelErrorKind::Corrupt(_)));
    }

    #[test]
    fn a_forged_sign_network_is_corrupt_not_an_allocation() {
        let forge = |edit: &dyn Fn(&mut Vec<StoredLayer>)| corrupt_after(|p| edit(p.signs.as_mut().unwrap()));
        assert!(forge(&|layers| layers[0].inputs = 1 << 40).contains("width limit"));
        assert!(forge(&|layers| layers[1].outputs = 3).contains("sign network"));
        assert!(forge(&|layers| layers[0].bias[0] = f64::NAN).contains("not finite"));
        assert!(forge(&|layers| layers.truncate(0)).contains("sign network"));
    }

    #[test]
    fn a_resealed_model_that_means_nothing_is_refused() {
        // Means of 1e300 with the checksum re-sealed gave a null log-prior for every frame.
        let m = corrupt_after(|p| p.upper.means.iter_mut().for_each(|m| *m = 1e300));
        assert!(m.contains("upper GMM has a mean of 1e300"), "{m}");
        let m = corrupt_after(|p| p.lower.covariances.iter_mut().for_each(|c| *c *= 1e-30));
        assert!(m.contains("lower term of canonical pose") || m.contains("covariance"), "{m}");
    }

    #[test]
    fn models_of_other_features_are_refused() {
        let mut prior = test_prior();
        prior.info.feature_version = crate::FEATURE_VERSION + 1;
        let msg = Prior::from_bytes(&prior.to_bytes(), "old.bin").unwrap_err();
        assert!(matches!(msg.kind, ModelErrorKind::Features { .. }), "{msg}");
        // Same id and version but a different fingerprint: loads, but fails verification.
        let mut prior = test_prior();
        prior.info.feature_fingerprint = "00".repeat(32);
        let bytes = prior.to_bytes();
        assert!(Prior::from_bytes(&bytes, "fp.bin").is_ok());
        assert_eq!(Prior::verify_bytes(&bytes, "fp.bin").unwrap_err().kind, ModelErrorKind::Fingerprint);
    }

    #[test]
    fn load_names_the_missing_file() {
        let e = Prior::load(std::path::Path::new("/nonexistent/prior-v1.bin")).unwrap_err();
        assert!(matches!(e.kind, ModelErrorKind::Io(_)));
        assert!(e.to_string().contains("/nonexistent/prior-v1.bin"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.bin");
        let prior = test_prior();
        prior.save(&path).unwrap();
        assert_eq!(Prior::load(&path).unwrap(), prior);
    }
}
