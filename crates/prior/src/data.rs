//! Which mocap files a model was trained on: subject ids and the training-data digest.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The subject of a trial file, the unit a held-out evaluation leaves out and the weighting caps:
/// the CMU subject, the digits before the first `_` of the file name (`002_05.bvh` → `002`), else
/// the name of the file's folder (`017/walk.bvh` → `017`, `salsa/salsa-01.bvh` → `salsa`: the takes
/// of one dance or one studio session). None for a file with no folder.
pub fn subject_of(path: &Path) -> Option<String> {
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let stem = path.file_stem()?.to_str()?;
    if let Some((head, _)) = stem.split_once('_') {
        if all_digits(head) {
            return Some(head.to_string());
        }
    }
    let parent = path.parent()?.file_name()?.to_str()?;
    Some(parent.to_string())
}

/// SHA-256 (hex) of the sorted relative paths and contents of `files`, given as
/// `(root, file)` pairs: each path is taken relative to its root (the folder the user named),
/// so the digest depends neither on the order of `files` nor on where the data folder lives.
pub fn data_digest(files: &[(PathBuf, PathBuf)]) -> std::io::Result<String> {
    let mut named: Vec<(String, &PathBuf)> = files
        .iter()
        .map(|(root, f)| (f.strip_prefix(root).unwrap_or(f).to_string_lossy().replace('\\', "/"), f))
        .collect();
    named.sort();
    named.dedup();
    let mut hasher = Sha256::new();
    for (name, path) in named {
        let contents =
            std::fs::read(path).map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        // Lengths first, so that no two different file lists hash the same byte stream.
        hasher.update((name.len() as u64).to_le_bytes());
        hasher.update(name.as_bytes());
        hasher.update((contents.len() as u64).to_le_bytes());
        hasher.update(&contents);
    }
    Ok(crate::format::hex(&hasher.finalize()))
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
    }

    fn in_dir(root: &Path, files: &[&PathBuf]) -> Vec<(PathBuf, PathBuf)> {
        files.iter().map(|f| (root.to_path_buf(), (*f).clone())).collect()
    }

    #[test]
    fn digest_is_order_free_and_sees_names_and_contents() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.bvh");
        let b = dir.path().join("b.bvh");
        std::fs::write(&a, b"one").unwrap();
        std::fs::write(&b, b"two").unwrap();
        let d1 = data_digest(&in_dir(dir.path(), &[&a, &b])).unwrap();
        assert_eq!(d1, data_digest(&in_dir(dir.path(), &[&b, &a, &b])).unwrap());
        // The same contents under another root give the same digest.
        let other = tempfile::tempdir().unwrap();
        std::fs::copy(&a, other.path().join("a.bvh")).unwrap();
        std::fs::copy(&b, other.path().join("b.bvh")).unwrap();
        let moved = [other.path().join("a.bvh"), other.path().join("b.bvh")];
        assert_eq!(d1, data_digest(&in_dir(other.path(), &[&moved[0], &moved[1]])).unwrap());
        std::fs::write(&b, b"twO").unwrap();
        assert_ne!(d1, data_digest(&in_dir(dir.path(), &[&a, &b])).unwrap());
        assert_eq!(d1.len(), 64);
        let e = data_digest(&in_dir(dir.path(), &[&dir.path().join("missing.bvh")])).unwrap_err();
        assert!(e.to_string().contains("missing.bvh"));
    }
}
