//! Which mocap files a model was trained on: subject ids and the training-data digest.

use sha2::{Digest, Sha256};
use std::path::Path;

/// The subject of a trial file, the unit a held-out evaluation leaves out and the weighting caps:
/// the CMU subject, the digits before the first `_` of a name of digits and `_` (`002_05.bvh` →
/// `002`); a person numbered within a data set whose takes are named by kind
/// (`reactidle/acted/001_acted.bvh` → `reactidle-001`, the folder above the take's); else the name
/// of the file's folder (`017/walk.bvh` → `017`, `salsa/salsa-01.bvh` → `salsa`: the takes of one
/// dance or one studio session). None for a file with no folder.
pub fn subject_of(path: &Path) -> Option<String> {
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let stem = path.file_stem()?.to_str()?;
    let folder = |p: &Path| p.file_name().and_then(|n| n.to_str()).map(str::to_string);
    let parent = path.parent()?;
    if let Some((head, tail)) = stem.split_once('_') {
        if all_digits(head) && tail.split('_').all(all_digits) {
            return Some(head.to_string());
        }
        if all_digits(head) {
            let set = parent.parent().and_then(folder).or_else(|| folder(parent))?;
            return Some(format!("{set}-{head}"));
        }
    }
    folder(parent)
}

/// SHA-256 (hex) of the training files, given as `(relative path, SHA-256 of the contents)`
/// pairs (paths relative to the folder or zip the user named, `/`-separated, as the extraction
/// reports them): the pairs are sorted and deduplicated, so the digest depends neither on their
/// order nor on where the data lives, and the data is not read a second time.
pub fn data_digest(files: &[(String, [u8; 32])]) -> String {
    let mut sorted: Vec<&(String, [u8; 32])> = files.iter().collect();
    sorted.sort();
    sorted.dedup();
    let mut hasher = Sha256::new();
    for (name, contents) in sorted {
        // The name's length first, so that no two different file lists hash the same byte stream.
        hasher.update((name.len() as u64).to_le_bytes());
        hasher.update(name.as_bytes());
        hasher.update(contents);
    }
    crate::format::hex(&hasher.finalize())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subjects_from_file_or_folder_names() {
        assert_eq!(subject_of(Path::new("data/cmu-cc-bvh/002/002_05.bvh")).as_deref(), Some("002"));
        assert_eq!(subject_of(Path::new("x/017/walk.bvh")).as_deref(), Some("017"));
        assert_eq!(subject_of(Path::new("asf-amc/cmu-vicon-walk/walk_01.amc")).as_deref(), Some("cmu-vicon-walk"));
        assert_eq!(subject_of(Path::new("cmu-daz-bvh/salsa/salsa-01.bvh")).as_deref(), Some("salsa"));
        assert_eq!(subject_of(Path::new("walking.amc")), None);
        assert_eq!(subject_of(Path::new("d/cmu-asf-amc/135/135_06.amc")).as_deref(), Some("135"));
        assert_eq!(subject_of(Path::new("reactidle/acted/001_acted.bvh")).as_deref(), Some("reactidle-001"));
        assert_eq!(subject_of(Path::new("reactidle/genuine/001_genuine.bvh")).as_deref(), Some("reactidle-001"));
        assert_eq!(subject_of(Path::new("accad/Female1/Female1_A01_Stand.bvh")).as_deref(), Some("Female1"));
    }

    fn file(name: &str, contents: &[u8]) -> (String, [u8; 32]) {
        (name.to_string(), Sha256::digest(contents).into())
    }

    #[test]
    fn digest_is_order_free_and_sees_names_and_contents() {
        let (a, b) = (file("x/a.bvh", b"one"), file("x/b.bvh", b"two"));
        let d1 = data_digest(&[a.clone(), b.clone()]);
        assert_eq!(d1, data_digest(&[b.clone(), a.clone(), b.clone()]));
        assert_ne!(d1, data_digest(&[a.clone(), file("x/b.bvh", b"twO")]));
        assert_ne!(d1, data_digest(&[a.clone(), file("x/c.bvh", b"two")]));
        assert_ne!(d1, data_digest(std::slice::from_ref(&a)));
        assert_eq!(d1.len(), 64);
    }
}
