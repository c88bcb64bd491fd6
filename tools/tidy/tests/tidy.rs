//! The invariants of ARCHITECTURE.md that a test can check (who depends on whom, which modules may
//! use which, where the rotation algebra lives) and the promises the manifests make that no
//! compiler checks (rust-version, the accepted advisories of docs/dependencies.md).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The crates `package` depends on through normal dependencies, by name, from `cargo tree`.
fn normal_dependencies(package: &str) -> BTreeSet<String> {
    let out = Command::new(env!("CARGO"))
        .args(["tree", "--offline", "-e", "normal", "--prefix", "none", "-p", package])
        .current_dir(workspace())
        .output()
        .expect("cargo runs");
    assert!(out.status.success(), "cargo tree -p {package}: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    text.lines().filter_map(|l| l.split_whitespace().next()).map(str::to_string).collect()
}

/// The crates of ours that `package` depends on, itself excluded.
fn our_dependencies(package: &str) -> BTreeSet<String> {
    let deps = normal_dependencies(package);
    assert!(deps.contains(package), "cargo tree -p {package} lists no {package}: {deps:?}");
    deps.into_iter().filter(|d| d.starts_with("pointlight-") && d != package).collect()
}

#[test]
fn import_annotate_and_detect_depend_on_no_crate_of_ours_but_the_skeleton_and_its_own() {
    for (package, extra) in
        [("pointlight-import", None), ("pointlight-annotate", None), ("pointlight-detect", Some("pointlight-import"))]
    {
        let allowed = ["pointlight-skeleton", "pointlight-fileio", "pointlight-maths"]
            .into_iter()
            .chain(extra)
            .collect::<Vec<_>>();
        let ours = our_dependencies(package);
        assert!(ours.contains("pointlight-skeleton"), "{package}: {ours:?}");
        let others: Vec<&String> = ours.iter().filter(|d| !allowed.contains(&d.as_str())).collect();
        assert!(others.is_empty(), "{package} depends on {others:?}");
        let heavy: Vec<String> = normal_dependencies(package)
            .into_iter()
            .filter(|d| d.starts_with("faer") || d.starts_with("linfa"))
            .collect();
        assert!(heavy.is_empty(), "{package} depends on {heavy:?}");
    }
}

/// The foundation crates take nothing of ours but each other, the GMM and MLP crates nothing but
/// file I/O and the CPU dispatch (no vocabulary of poses comes with them), and the mocap parsers
/// nothing of the prior or its GMMs.
#[test]
fn the_foundation_and_numeric_crates_depend_only_on_what_they_say() {
    let cases: [(&str, &[&str]); 7] = [
        ("pointlight-maths", &[]),
        ("pointlight-simd", &[]),
        ("pointlight-fileio", &[]),
        ("pointlight-skeleton", &["pointlight-fileio", "pointlight-maths"]),
        ("pointlight-gmm", &["pointlight-fileio", "pointlight-simd"]),
        ("pointlight-mlp", &[]),
        ("pointlight-mocap", &["pointlight-fileio", "pointlight-maths", "pointlight-skeleton"]),
    ];
    for (package, allowed) in cases {
        let ours = our_dependencies(package);
        let expected: BTreeSet<String> = allowed.iter().map(|d| d.to_string()).collect();
        assert_eq!(ours, expected, "{package}'s crates of ours");
    }
}

/// Temporary files and folders come from fileio alone, which lists each for the signal handler
/// to remove: no other product crate takes `tempfile` but for its tests.
#[test]
fn only_fileio_makes_temporary_files() {
    let mut takers = Vec::new();
    for entry in std::fs::read_dir(workspace().join("crates")).unwrap() {
        let manifest = entry.unwrap().path().join("Cargo.toml");
        let table: toml::Table = std::fs::read_to_string(&manifest).unwrap().parse().unwrap();
        let name = table["package"]["name"].as_str().unwrap().to_string();
        let takes = table.get("dependencies").and_then(|d| d.as_table()).is_some_and(|d| d.contains_key("tempfile"));
        if takes && name != "pointlight-fileio" {
            takers.push(name);
        }
    }
    assert!(takers.is_empty(), "tempfile outside fileio's dependencies: {takers:?}");
}

/// The library crates: product crates under `crates/`, the tooling (evaluation, test support)
/// under `tools/`.
fn library_sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for folder in ["crates", "tools"] {
        for entry in std::fs::read_dir(workspace().join(folder)).unwrap() {
            let src = entry.unwrap().path().join("src");
            if src.join("lib.rs").exists() {
                out.push(src);
            }
        }
    }
    out.sort();
    out
}

/// A source file's code before its test module, without comments (a doc link is no dependency).
fn library_text(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let library = text.split("#[cfg(test)]").next().unwrap();
    library.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n")
}

/// The first path segment of everything named after `crate::`, braced groups included.
fn crate_paths(text: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for (at, _) in text.match_indices("crate::") {
        let rest = &text[at + "crate::".len()..];
        let items = match rest.strip_prefix('{') {
            Some(group) => {
                let mut depth = 0;
                let end = group
                    .char_indices()
                    .find(|&(_, c)| {
                        depth += i32::from(c == '{') - i32::from(c == '}');
                        depth < 0
                    })
                    .map_or(group.len(), |(i, _)| i);
                // Items at the group's top level: splitting on commas inside nested groups only
                // adds their later items, whose first segments are names inside modules, not modules.
                group[..end].split(',').map(str::trim).collect::<Vec<_>>()
            }
            None => vec![rest],
        };
        for item in items {
            let name: String = item.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            names.insert(name);
        }
    }
    names
}

/// The modules of a crate's `src` that each file names through `crate::module`.
fn module_uses(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut modules = BTreeMap::new();
    for entry in std::fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rs") && !path.ends_with("lib.rs") {
            modules.insert(path.file_stem().unwrap().to_string_lossy().into_owned(), library_text(&path));
        }
    }
    let names: BTreeSet<String> = modules.keys().cloned().collect();
    modules
        .iter()
        .map(|(module, text)| {
            let uses = crate_paths(text).into_iter().filter(|n| names.contains(n) && n != module).collect();
            (module.clone(), uses)
        })
        .collect()
}

#[test]
fn crate_paths_reads_plain_and_grouped_uses() {
    let text = "use crate::kernel::{a, b};\nuse crate::{em::x, linalg, Gmm};\nlet y = crate::simd::f();";
    let names: Vec<String> = crate_paths(text).into_iter().collect();
    assert_eq!(names, ["Gmm", "em", "kernel", "linalg", "simd"]);
}

/// A cycle of the graph, if it has one (depth-first search).
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|n| n == node) {
            return Some(path[at..].to_vec());
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let graph = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
        }
        g
    };
    assert_eq!(cycle(&graph(&[("a", "b"), ("b", "c")])), None);
    assert_eq!(cycle(&graph(&[("a", "b"), ("b", "c"), ("c", "b")])), Some(vec!["b".into(), "c".into()]));
}

#[test]
fn the_modules_of_every_library_crate_form_no_cycle() {
    let sources = library_sources();
    assert!(sources.len() > 12, "{sources:?}");
    for src in sources {
        let uses = module_uses(&src);
        assert_eq!(cycle(&uses), None, "{}: {uses:?}", src.display());
    }
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn rotation_algebra_lives_only_in_maths() {
    let mut files = Vec::new();
    sources(&workspace().join("crates"), &mut files);
    sources(&workspace().join("tools"), &mut files);
    let home = workspace().join("crates/maths/src/mat3.rs");
    // mat3's own definitions, each of which must be found there (a pattern that matches nothing
    // checks nothing), and other names the same algebra has gone by.
    let definitions = [
        "pub type Mat3",
        "pub fn mul(a: &Mat3, b: &Mat3)",
        "pub fn transpose(a: &Mat3)",
        "pub fn apply(a: &Mat3, v: Point3)",
        "pub fn axis_rotation(",
        "pub fn from_euler_zxy(",
        "pub fn from_quaternion(",
    ];
    let home_text = std::fs::read_to_string(&home).unwrap();
    let missing: Vec<&str> = definitions.iter().copied().filter(|d| !home_text.contains(d)).collect();
    assert!(missing.is_empty(), "patterns that name nothing in maths::mat3: {missing:?}");
    // Outside mat3: its functions' names and the algebra's other names; `mul`, `apply` and
    // `transpose` are common names, so they count only with a matrix argument.
    let elsewhere = [
        ("fn mul(", true),
        ("fn transpose(", true),
        ("fn apply(", true),
        ("fn axis_rotation(", false),
        ("fn from_euler_zxy(", false),
        ("fn from_quaternion(", false),
        ("fn mat_mul(", false),
        ("fn mat_vec(", false),
        ("fn quaternion_to_matrix(", false),
        ("fn rotation(q: [f64; 4])", false),
        ("type Mat3 =", false),
    ];
    let mut found = Vec::new();
    for file in files.iter().filter(|f| **f != home) {
        let text = library_text(file);
        for (pattern, with_matrix) in elsewhere {
            let hit = text.match_indices(pattern).any(|(at, _)| {
                !with_matrix
                    || text[at..]
                        .split(')')
                        .next()
                        .is_some_and(|args| args.contains("[[f64; 3]; 3]") || args.contains("Mat3"))
            });
            if hit {
                found.push(format!("{}: {pattern}", file.display()));
            }
        }
    }
    assert!(found.is_empty(), "3×3 rotation algebra outside maths::mat3: {found:#?}");
}

#[test]
fn the_gmm_and_mlp_crates_know_nothing_of_poses() {
    let vocabulary = ["Pose", "Joint", "Segment", "pose2d", "pose3d", "JOINT_COUNT", "SEGMENT_COUNT"];
    for krate in ["gmm", "mlp"] {
        let mut files = Vec::new();
        sources(&workspace().join("crates").join(krate).join("src"), &mut files);
        assert!(!files.is_empty(), "crates/{krate}/src has no sources");
        for file in &files {
            let text = library_text(file);
            let words: BTreeSet<&str> = text.split(|c: char| !(c.is_alphanumeric() || c == '_')).collect();
            let named: Vec<&str> = vocabulary.iter().copied().filter(|w| words.contains(w)).collect();
            assert!(named.is_empty(), "{} names {named:?}", file.display());
        }
    }
}

/// The platform the tests run on (`rustc -vV`'s host), whose dependencies count.
fn host() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc).arg("-vV").output().expect("rustc runs");
    let text = String::from_utf8(out.stdout).unwrap();
    text.lines().find_map(|l| l.strip_prefix("host: ")).expect("rustc -vV names its host").to_string()
}

/// `1.88` and `1.88.0` as the same `[1, 88, 0]`.
fn version(text: &str) -> [u64; 3] {
    let mut parts = text.split('.').map(|part| part.parse().unwrap());
    std::array::from_fn(|_| parts.next().unwrap_or(0))
}

fn locked_metadata() -> serde_json::Value {
    let metadata = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked", "--offline", "--filter-platform"])
        .arg(host())
        .current_dir(workspace())
        .output()
        .unwrap();
    assert!(metadata.status.success(), "{}", String::from_utf8_lossy(&metadata.stderr));
    serde_json::from_slice(&metadata.stdout).unwrap()
}

/// `rust-version` is the oldest compiler that builds the workspace, so no locked dependency of a
/// platform we build on may need a newer one (clippy's `incompatible_msrv` checks our own code).
#[test]
fn rust_version_is_at_least_every_locked_dependencys() {
    let manifest = std::fs::read_to_string(workspace().join("Cargo.toml")).unwrap();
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

/// Every crate of ours declares the workspace's `rust-version`, so that clippy's denied
/// `incompatible_msrv` lint checks each against it.
#[test]
fn every_crate_inherits_the_rust_version() {
    let manifest = std::fs::read_to_string(workspace().join("Cargo.toml")).unwrap();
    let ours = manifest.lines().find_map(|l| l.strip_prefix("rust-version = ")).expect("rust-version is set");
    let metadata = locked_metadata();
    let members = metadata["workspace_members"].as_array().unwrap();
    let without: Vec<&str> = metadata["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| members.contains(&p["id"]))
        .filter(|p| p["rust_version"].as_str() != Some(ours.trim_matches('"')))
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(members.len() > 10 && without.is_empty(), "crates without rust-version {ours}: {without:?}");
}

/// The RustSec advisories accepted (`deny.toml`, docs/dependencies.md): the crate, its locked
/// version and the only crate through which it may come in. A new path or version means the page
/// must be revisited.
const ACCEPTED_ADVISORIES: [(&str, &str, &str, &str); 3] = [
    ("RUSTSEC-2023-0055", "lexical", "2.2.4", "bvh_anim"),
    ("RUSTSEC-2023-0086", "lexical-core", "0.4.8", "lexical"),
    ("RUSTSEC-2025-0141", "bincode", "2.0.1", "pointlight-prior"),
];

#[test]
fn every_accepted_advisory_is_listed_with_its_reason_and_explained() {
    let deny: toml::Table = std::fs::read_to_string(workspace().join("deny.toml")).unwrap().parse().unwrap();
    let ignored = deny["advisories"]["ignore"].as_array().expect("deny.toml lists the accepted advisories");
    let listed: Vec<(&str, &str)> = ignored
        .iter()
        .map(|entry| (entry["id"].as_str().unwrap(), entry["reason"].as_str().unwrap_or_default()))
        .collect();
    let ids: Vec<&str> = listed.iter().map(|(id, _)| *id).collect();
    assert_eq!(ids, ACCEPTED_ADVISORIES.map(|(id, ..)| id), "deny.toml and the accepted list disagree");
    let page = std::fs::read_to_string(workspace().join("docs/dependencies.md")).unwrap();
    for ((id, reason), (_, name, version, _)) in listed.iter().zip(ACCEPTED_ADVISORIES) {
        assert!(reason.contains(name) && reason.contains(version), "{id}'s reason must name {name} {version}");
        assert!(page.contains(id) && page.contains(&format!("{name} {version}")), "docs/dependencies.md lacks {id}");
    }
}

#[test]
fn crates_with_accepted_advisories_come_in_only_as_documented() {
    let metadata = locked_metadata();
    let packages = metadata["packages"].as_array().unwrap();
    let name_of = |id: &str| packages.iter().find(|p| p["id"] == id).map(|p| p["name"].as_str().unwrap()).unwrap();
    for (_, name, version, through) in ACCEPTED_ADVISORIES {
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

/// The product's files opened or read other than through `pointlight_fileio::input`, each for a
/// reason: a folder handle, image bytes streamed to the browser unparsed, a zip archive whose
/// members are read through a reader bounded by their capped size.
const UNCAPPED_READS: [(&str, &str); 4] = [
    ("crates/annotate/src/source.rs", "File::open(path).map_err(unread)"),
    ("crates/annotate/src/server.rs", "File::open(path).and_then"),
    ("crates/mocap/src/archive.rs", "File::open(path).map_err(|e| e.to_string())"),
    ("crates/mocap/src/archive.rs", "(&mut member).take(declared + 1).read_to_end(&mut bytes)"),
];

#[test]
fn every_input_of_the_product_is_read_through_fileio() {
    let mut files = Vec::new();
    sources(&workspace().join("crates"), &mut files);
    let reads = ["fs::read(", "fs::read_to_string(", "File::open(", "read_to_end(", ".read_to_string("];
    let mut found = Vec::new();
    for file in files.iter().filter(|f| f.components().any(|c| c.as_os_str() == "src")) {
        let relative = file.strip_prefix(workspace()).unwrap().to_string_lossy().into_owned();
        if relative.starts_with("crates/fileio/") {
            continue;
        }
        for line in library_text(file).lines() {
            let allowed = UNCAPPED_READS.iter().any(|(f, text)| *f == relative && line.contains(text));
            if reads.iter().any(|r| line.contains(r)) && !allowed {
                found.push(format!("{relative}: {}", line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "reads outside pointlight_fileio::input: {found:#?}");
    for (file, text) in UNCAPPED_READS {
        let source = std::fs::read_to_string(workspace().join(file)).unwrap();
        assert!(source.contains(text), "{file} no longer has `{text}`: update UNCAPPED_READS");
    }
}

#[test]
fn only_the_model_format_module_names_bincode() {
    let mut files = Vec::new();
    sources(&workspace().join("crates"), &mut files);
    sources(&workspace().join("tools"), &mut files);
    let home = workspace().join("crates/prior/src/format.rs");
    assert!(library_text(&home).contains("bincode::"), "the model format no longer uses bincode");
    let named: Vec<String> = files
        .iter()
        .filter(|f| **f != home && !f.ends_with("tools/tidy/tests/tidy.rs"))
        .filter(|f| library_text(f).contains("bincode"))
        .map(|f| f.display().to_string())
        .collect();
    assert!(named.is_empty(), "bincode outside pointlight_prior::format: {named:?}");
}
