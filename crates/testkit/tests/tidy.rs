//! Checks on the repository itself: promises the manifests make that no compiler checks.

use std::path::Path;
use std::process::Command;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// `1.88` and `1.88.0` as the same `[1, 88, 0]`.
fn version(text: &str) -> [u64; 3] {
    let mut parts = text.split('.').map(|part| part.parse().unwrap());
    std::array::from_fn(|_| parts.next().unwrap_or(0))
}

/// `rust-version` is the oldest compiler that builds the workspace, so no locked dependency of a
/// platform we build on may need a newer one (clippy's `incompatible_msrv` checks our own code).
#[test]
fn rust_version_is_at_least_every_locked_dependencys() {
    let manifest = std::fs::read_to_string(Path::new(WORKSPACE).join("Cargo.toml")).unwrap();
    let ours = manifest.lines().find_map(|l| l.strip_prefix("rust-version = ")).expect("rust-version is set");
    let ours = version(ours.trim_matches('"'));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let metadata = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--offline", "--filter-platform"])
        .arg(env!("TARGET_TRIPLE"))
        .current_dir(WORKSPACE)
        .output()
        .unwrap();
    assert!(metadata.status.success(), "{}", String::from_utf8_lossy(&metadata.stderr));
    let metadata: serde_json::Value = serde_json::from_slice(&metadata.stdout).unwrap();
    let resolved: Vec<&str> =
        metadata["resolve"]["nodes"].as_array().unwrap().iter().map(|n| n["id"].as_str().unwrap()).collect();
    let newer: Vec<String> = metadata["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| resolved.contains(&p["id"].as_str().unwrap()))
        .filter_map(|p| Some((p["name"].as_str()?, p["version"].as_str()?, p["rust_version"].as_str()?)))
        .filter(|(_, _, needs)| version(needs) > ours)
        .map(|(name, v, needs)| format!("{name} {v} needs {needs}"))
        .collect();
    assert!(newer.is_empty(), "rust-version {ours:?} is older than: {newer:?}");
}
