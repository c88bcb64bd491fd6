//! Checks on the repository itself: promises the manifests make that no compiler checks.

use std::path::Path;
use std::process::Command;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// `1.88` and `1.88.0` as the same `[1, 88, 0]`.
fn version(text: &str) -> [u64; 3] {
    let mut parts = text.split('.').map(|part| part.parse().unwrap());
    std::array::from_fn(|_| parts.next().unwrap_or(0))
}

fn locked_metadata() -> serde_json::Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let metadata = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--offline", "--filter-platform"])
        .arg(env!("TARGET_TRIPLE"))
        .current_dir(WORKSPACE)
        .output()
        .unwrap();
    assert!(metadata.status.success(), "{}", String::from_utf8_lossy(&metadata.stderr));
    serde_json::from_slice(&metadata.stdout).unwrap()
}

/// `rust-version` is the oldest compiler that builds the workspace, so no locked dependency of a
/// platform we build on may need a newer one (clippy's `incompatible_msrv` checks our own code).
#[test]
fn rust_version_is_at_least_every_locked_dependencys() {
    let manifest = std::fs::read_to_string(Path::new(WORKSPACE).join("Cargo.toml")).unwrap();
    let ours = manifest.lines().find_map(|l| l.strip_prefix("rust-version = ")).expect("rust-version is set");
    let ours = version(ours.trim_matches('"'));
    let metadata = locked_metadata();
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

/// The crates with RustSec advisories that docs/dependencies.md accepts, and the only crate
/// through which each may come in: a new path or version means the page must be revisited.
const ACCEPTED_ADVISORIES: [(&str, &str, &str); 2] =
    [("lexical", "2.2.4", "bvh_anim"), ("lexical-core", "0.4.8", "lexical")];

#[test]
fn crates_with_accepted_advisories_come_in_only_as_documented() {
    let metadata = locked_metadata();
    let packages = metadata["packages"].as_array().unwrap();
    let name_of = |id: &str| packages.iter().find(|p| p["id"] == id).map(|p| p["name"].as_str().unwrap()).unwrap();
    for (name, version, through) in ACCEPTED_ADVISORIES {
        let locked: Vec<&serde_json::Value> = packages.iter().filter(|p| p["name"] == name).collect();
        let versions: Vec<&str> = locked.iter().map(|p| p["version"].as_str().unwrap()).collect();
        assert_eq!(versions, [version], "{name}: docs/dependencies.md accepts {version} only");
        let id = locked[0]["id"].as_str().unwrap();
        let dependents: Vec<&str> = metadata["resolve"]["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|n| n["dependencies"].as_array().unwrap().iter().any(|d| d == id))
            .map(|n| name_of(n["id"].as_str().unwrap()))
            .collect();
        assert_eq!(dependents, [through], "{name} comes in through {dependents:?}");
    }
}
