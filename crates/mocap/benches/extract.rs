//! Extraction throughput: one BVH file in MB/s, and the whole shared mocap folder (BVH and
//! ASF/AMC) as the training run sees it, on the machine's cores.
//!
//! Uses `../shared/data` when present, else the repository's BVH fixtures.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pointlight_mocap::{bvh::read_bvh, extract_tree, read_motion_file, to_sequence, ExtractOptions, FrameRates};
use std::path::{Path, PathBuf};
use std::time::Duration;

const SHARED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");
const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/bvh");

fn bvh_file() -> PathBuf {
    let shared = Path::new(SHARED).join("cmu-cc-bvh/002/002_04.bvh");
    if shared.exists() {
        shared
    } else {
        eprintln!("{SHARED} is absent: benchmarking a fixture");
        Path::new(FIXTURES).join("mb_cm_yup.bvh")
    }
}

fn folder_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                folder_bytes(&p)
            } else if p.extension().is_some_and(|x| x == "bvh" || x == "amc") {
                e.metadata().map_or(0, |m| m.len())
            } else {
                0
            }
        })
        .sum()
}

fn single_file(c: &mut Criterion) {
    let path = bvh_file();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut group = c.benchmark_group("bvh");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.bench_function("read_bvh", |b| b.iter(|| read_bvh(&text, &path).unwrap()));
    // The parser alone, to tell its share from the validation scan's and the kinematics'.
    group.bench_function("bvh_anim::from_bytes", |b| b.iter(|| bvh_anim::from_bytes(text.as_bytes()).unwrap()));
    let options = ExtractOptions::default();
    group.bench_function("read_bvh+normalise", |b| {
        b.iter(|| to_sequence(&read_bvh(&text, &path).unwrap(), &options).unwrap())
    });
    group.finish();
}

fn amc_file(c: &mut Criterion) {
    let amc = Path::new(SHARED).join("asf-amc/endorphin-walk/walking.amc");
    if !amc.exists() {
        eprintln!("{SHARED} is absent: no AMC benchmark");
        return;
    }
    let mut group = c.benchmark_group("amc");
    group.throughput(Throughput::Bytes(std::fs::metadata(&amc).unwrap().len()));
    let options = ExtractOptions::default();
    group.bench_function("read_motion_file", |b| b.iter(|| read_motion_file(&amc, None, &options).unwrap()));
    group.finish();
}

/// An ASF of `bones` bones chained one to the next: reading it is linear in the bone count
/// (looking bones up by scanning the list made 100,000 of them take 26 s).
fn chained_asf(bones: usize) -> String {
    let mut text = String::from(":version 1.10\n:units\n  length 1\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n");
    for i in 0..bones {
        text.push_str(&format!(
            "  begin\n    id {i}\n    name b{i}\n    direction 0 1 0\n    length 0.01\n    axis 0 0 0 XYZ\n  end\n"
        ));
    }
    text.push_str(":hierarchy\n  begin\n    root b0\n");
    for i in 1..bones {
        text.push_str(&format!("    b{} b{i}\n", i - 1));
    }
    text.push_str("  end\n");
    text
}

fn many_bones(c: &mut Criterion) {
    let mut group = c.benchmark_group("asf");
    group.sample_size(10);
    for bones in [10_000, 100_000] {
        let text = chained_asf(bones);
        group.bench_function(format!("parse_asf_{bones}_chained_bones"), |b| {
            b.iter(|| pointlight_mocap::acclaim::parse_asf(&text, Path::new("chain.asf")).unwrap())
        });
    }
    group.finish();
}

fn whole_folder(c: &mut Criterion) {
    let root = if Path::new(SHARED).exists() { PathBuf::from(SHARED) } else { PathBuf::from(FIXTURES) };
    let mut group = c.benchmark_group("tree");
    group.sample_size(10).measurement_time(Duration::from_secs(30));
    group.throughput(Throughput::Bytes(folder_bytes(&root)));
    let options = ExtractOptions::default();
    group.bench_function("extract_tree", |b| b.iter(|| extract_tree(&root, &options, &FrameRates::default(), &|_| {})));
    group.finish();
}

criterion_group!(benches, single_file, amc_file, many_bones, whole_folder);
criterion_main!(benches);
