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

use crate::bones::BoneLengths;
use crate::features::{feature_fingerprint, COUPLING_DIM, FEATURE_SET_ID, FEATURE_VERSION, LOWER_DIM, UPPER_DIM};
use crate::model::{ModelInfo, Prior};
use pointlight_gmm::GaussianMixture;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

pub const MAGIC: [u8; 8] = *b"PLPRIOR\x1a";
/// The only layout this build reads and writes. Bump on any change to `Payload` or the header.
pub const FORMAT_VERSION: u32 = 2;
const HEADER_LEN: usize = 20;
const CHECKSUM_LEN: usize = 32;
/// Far above a real model (~100 KB); bounds every allocation made while decoding.
const MAX_PAYLOAD: usize = 16 << 20;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding().with_limit::<MAX_PAYLOAD>()
}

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
    info: ModelInfo,
    upper: GmmArrays,
    lower: GmmArrays,
    coupling: GmmArrays,
    bones: BoneLengths,
}

/// What is wrong with a model file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelErrorKind {
    #[error("cannot read: {0}")]
    Io(String),
    #[error("not a pointlight prior model (bad magic number)")]
    BadMagic,
    #[error("truncated: {needed} bytes expected, {got} present")]
    Truncated { needed: u64, got: u64 },
    #[error("model format version {found} is newer than this build reads (version {supported}); update pointlight")]
    NewerVersion { found: u32, supported: u32 },
    #[error("model format version {found} is not one this build reads (version {supported}): retrain the model with `train-prior fit`, or use the pointlight that wrote it")]
    UnknownVersion { found: u32, supported: u32 },
    #[error("checksum mismatch: the file is corrupt")]
    Checksum,
    #[error("corrupt payload: {0}")]
    Corrupt(String),
    #[error("trained with features {found} v{found_version}, this build computes {expected} v{expected_version}; retrain the model")]
    Features { found: String, found_version: u32, expected: String, expected_version: u32 },
    #[error(
        "feature fingerprint differs from the current feature code: the features changed without a new FEATURE_VERSION"
    )]
    Fingerprint,
    #[error("re-encoding the model gives different bytes: the file layout changed without a new FORMAT_VERSION")]
    Layout,
}

/// A model file that could not be used, naming the file (or other origin).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {kind}")]
pub struct ModelError {
    pub origin: String,
    pub kind: ModelErrorKind,
}

impl ModelError {
    fn new(origin: &str, kind: ModelErrorKind) -> ModelError {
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

impl Prior {
    /// The model file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let arrays = |g: &GaussianMixture| GmmArrays {
            dim: g.dim() as u64,
            weights: g.weights().to_vec(),
            means: g.means().to_vec(),
            covariances: g.covariances().to_vec(),
        };
        let payload = Payload {
            info: self.info.clone(),
            upper: arrays(&self.upper),
            lower: arrays(&self.lower),
            coupling: arrays(&self.coupling),
            bones: self.bones.clone(),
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

    /// Parses a model file's bytes; `origin` (usually the file name) is named in every error.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Prior, ModelError> {
        let err = |kind| ModelError::new(origin, kind);
        let truncated =
            |needed: usize| err(ModelErrorKind::Truncated { needed: needed as u64, got: bytes.len() as u64 });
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
        let (payload, used): (Payload, usize) = bincode::serde::decode_from_slice(body, config())
            .map_err(|e| err(ModelErrorKind::Corrupt(e.to_string())))?;
        if used != body.len() {
            return Err(err(ModelErrorKind::Corrupt(format!("{} unread bytes in the payload", body.len() - used))));
        }
        let info = &payload.info;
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
        Prior::from_parts(upper, lower, coupling, payload.bones, payload.info)
            .map_err(|m| err(ModelErrorKind::Corrupt(m)))
    }

    /// The checks of `check-model` that need no data: the file parses, its feature fingerprint
    /// matches the current feature code, and re-encoding it reproduces its bytes exactly.
    pub fn verify_bytes(bytes: &[u8], origin: &str) -> Result<Prior, ModelError> {
        let prior = Prior::from_bytes(bytes, origin)?;
        if prior.info.feature_fingerprint != hex(&feature_fingerprint()) {
            return Err(ModelError::new(origin, ModelErrorKind::Fingerprint));
        }
        if prior.to_bytes() != bytes {
            return Err(ModelError::new(origin, ModelErrorKind::Layout));
        }
        Ok(prior)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tests::test_prior;

    fn kind(bytes: &[u8]) -> ModelErrorKind {
        Prior::from_bytes(bytes, "m.bin").unwrap_err().kind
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
        // A fixed xorshift stream: reproducible without a dependency.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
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
            assert!(matches!(kind(&forged), ModelErrorKind::Corrupt(_)), "cut at {cut}");
        }
        // Trailing bytes inside the payload.
        let forged = reseal(&bytes, |b| b.extend_from_slice(&[0; 4]));
        assert!(matches!(kind(&forged), ModelErrorKind::Corrupt(_)));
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
