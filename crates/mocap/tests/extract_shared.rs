//! Every shared mocap file extracts to a plausible body: metres, y up, rigid limbs.
//! Skips (with a message) where `../shared/data` is absent, except under POINTLIGHT_REQUIRE_DATA=1 (CI).

use pointlight_mocap::{detect_up, extract_tree, read_motion_file, Axis, ExtractOptions, FrameRates};
use pointlight_skeleton::{Segment, Sequence, SEGMENT_COUNT};
use std::path::{Path, PathBuf};

const FRAME_RATES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/frame-rates.txt");

fn shared() -> Option<PathBuf> {
    pointlight_testkit::shared_data()
}

/// Mean length of each segment, and its largest relative deviation from the mean over the frames.
fn segment_stats(sequence: &Sequence) -> [(f64, f64); SEGMENT_COUNT] {
    Segment::ALL.map(|s| {
        let lengths: Vec<f64> = sequence.frames.iter().map(|p| p.segment_length(s)).collect();
        let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
        let deviation = lengths.iter().map(|l| (l - mean).abs() / mean).fold(0.0, f64::max);
        (mean, deviation)
    })
}

/// Limbs and hips hang off one parent joint each in every shared rig, so they are rigid;
/// the shoulder line and the torso bend with clavicles and spine.
fn is_rigid(segment: Segment) -> bool {
    !matches!(segment, Segment::Shoulders | Segment::Torso)
}

fn check_body(path: &Path, sequence: &Sequence, rigid_tolerance: f64) -> [(f64, f64); SEGMENT_COUNT] {
    assert!(!sequence.frames.is_empty(), "{}", path.display());
    let stats = segment_stats(sequence);
    for (segment, (mean, deviation)) in Segment::ALL.iter().zip(&stats) {
        assert!((0.08..0.65).contains(mean), "{}: {} is {mean} m long", path.display(), segment.name());
        // Spines and clavicles bend: salsa-10's torso shortens by 42 % in a dip.
        let tolerance = if is_rigid(*segment) { rigid_tolerance } else { 0.45 };
        assert!(*deviation < tolerance, "{}: {} varies by {deviation}", path.display(), segment.name());
    }
    // Y up: the spine points up, and the ankles are below the hips, on average.
    let n = sequence.frames.len() as f64;
    let up: f64 = sequence.frames.iter().map(|p| p.segment_vector(Segment::Torso)[1]).sum::<f64>() / n;
    let leg: f64 = sequence.frames.iter().map(|p| p.mid_hip()[1] - p.points[10][1]).sum::<f64>() / n;
    // 009_10 ("run") tumbles in cgspeed's conversion: its hips drop to the floor and its feet rise
    // above them. The reading is right (limbs rigid, torso up); the motion is as the file has it.
    if path.ends_with("009/009_10.bvh") {
        assert!(leg > 0.05, "{}: left ankle is only {leg} m below the hips", path.display());
        return stats;
    }
    // (Torso 0.5, not 1: 002_06 bends over to scoop something up; leg 0.4: martial-arts-10
    // kicks and crouches.)
    assert!(up > 0.5 * stats[Segment::Torso.index()].0, "{}: torso is not along +y ({up} m)", path.display());
    assert_eq!(detect_up(&sequence.frames), Axis::PosY, "{}", path.display());
    assert!(leg > 0.4, "{}: left ankle is only {leg} m below the hips", path.display());
    stats
}

fn print_row(name: &str, frames: usize, stats: &[(f64, f64); SEGMENT_COUNT]) {
    let cells: String = stats.iter().map(|(mean, _)| format!(" {:>6.1}", mean * 100.0)).collect();
    let worst = Segment::ALL.iter().zip(stats).filter(|(s, _)| is_rigid(**s)).map(|(_, st)| st.1).fold(0.0, f64::max);
    println!("{name:<32} {frames:>6}{cells}  {worst:>9.2e}");
}

fn print_header() {
    let names: String =
        ["shld", "l_uarm", "l_farm", "r_uarm", "r_farm", "hips", "l_thig", "l_shin", "r_thig", "r_shin", "torso"]
            .iter()
            .map(|n| format!(" {n:>6}"))
            .collect();
    println!("{:<32} {:>6}{names}  {:>9}", "file (mean segment lengths, cm)", "frames", "rigid dev");
}

#[test]
fn every_shared_bvh_extracts_with_constant_bone_lengths() {
    let Some(root) = shared() else { return };
    // The shipped frame-rate rules: the salsa takes claim 120 fps and are 60.
    let rates = FrameRates::read(Path::new(FRAME_RATES)).unwrap();
    let report = extract_tree(&root, &ExtractOptions::default(), &rates, &|_| {});
    assert!(report.skipped.is_empty(), "skipped: {:?}", report.skipped);
    // (folder, files, frames, frame rate); the README's counts.
    let folders = [
        ("cmu-cc-bvh/", 49, Some(24_281), 60.0),
        ("cmu-daz-bvh/salsa/", 28, None, 60.0),
        ("cmu-daz-bvh/", 43, None, 120.0),
        ("cmu-asf-bvh/", 2, None, 30.0),
    ];
    print_header();
    let mut files = 0;
    for (folder, count, frame_count, fps) in folders {
        let of_folder: Vec<_> = report
            .extracted
            .iter()
            .filter(|f| f.relative.starts_with(folder) && !(folder == "cmu-daz-bvh/" && f.relative.contains("/salsa/")))
            .collect();
        assert_eq!(of_folder.len(), count, "{folder}");
        files += count;
        let frames: usize = of_folder.iter().map(|f| f.sequence.frames.len()).sum();
        if let Some(expected) = frame_count {
            assert_eq!(frames, expected, "{folder}: the README's frame count");
        }
        for file in of_folder {
            let (path, sequence) = (&file.path, &file.sequence);
            assert!((sequence.fps - fps).abs() < 0.01, "{}: {} fps", path.display(), sequence.fps);
            assert_eq!(file.fps_overridden, folder.contains("salsa"), "{}", file.relative);
            // The BVH values are written with 4 to 6 decimals and read as f32.
            let stats = check_body(path, sequence, 1e-3);
            print_row(&file.relative, sequence.frames.len(), &stats);
        }
    }
    assert_eq!(files, 122, "the README's BVH count");
}

#[test]
fn shared_asf_amc_pairs_extract_with_constant_bone_lengths() {
    let Some(root) = shared() else { return };
    print_header();
    for amc in ["asf-amc/cmu-vicon-walk/walk_01.amc", "asf-amc/endorphin-walk/walking.amc"] {
        let path = root.join(amc);
        let sequence = read_motion_file(&path, None, &ExtractOptions::default()).unwrap();
        // Angles in the AMC files have 6 significant digits.
        let stats = check_body(&path, &sequence, 1e-4);
        print_row(amc, sequence.frames.len(), &stats);
    }
}

/// The lowest ankle of the clip and the median height of the mid-hip, in metres.
fn floor_and_hips(sequence: &Sequence) -> (f64, f64) {
    let lowest = sequence.frames.iter().map(|p| p.points[10][1].min(p.points[11][1])).fold(f64::INFINITY, f64::min);
    let mut hips: Vec<f64> = sequence.frames.iter().map(|p| p.mid_hip()[1]).collect();
    hips.sort_by(f64::total_cmp);
    (lowest, hips[hips.len() / 2])
}

#[test]
fn every_file_of_the_third_batch_extracts_standing_or_lying_on_the_floor() {
    let Some(root) = shared() else { return };
    // (folder, files, frame rates): ACCAD says 30 fps but for 13 of Male2's takes, whose 120 fps
    // their walking speed confirms (Male2_B3_Walk: 1.6 m/s at 120 fps).
    let folders: [(&str, usize, &[f64]); 4] = [
        ("accad/", 230, &[30.0, 120.0]),
        ("cmu-asf-amc/", 6, &[120.0]),
        ("reactidle/", 22, &[24.0]),
        ("asf-amc/", 2, &[120.0]),
    ];
    let mut total = 0;
    for (folder, count, rates) in folders {
        let report = extract_tree(&root.join(folder), &ExtractOptions::default(), &FrameRates::default(), &|_| {});
        assert!(report.skipped.is_empty(), "{folder}: skipped {:?}", report.skipped);
        assert_eq!(report.extracted.len(), count, "{folder}");
        total += count;
        for file in &report.extracted {
            let (name, sequence) = (format!("{folder}{}", file.relative), &file.sequence);
            assert!(rates.iter().any(|r| (sequence.fps - r).abs() < 0.01), "{name}: {} fps", sequence.fps);
            let stats = segment_stats(sequence);
            for (segment, (mean, deviation)) in Segment::ALL.iter().zip(&stats) {
                assert!((0.08..0.65).contains(mean), "{name}: {} is {mean} m long", segment.name());
                if is_rigid(*segment) {
                    assert!(*deviation < 1e-3, "{name}: {} varies by {deviation}", segment.name());
                }
            }
            // The floor at y = 0 under every take, lying and crawling ones too: ACCAD's root
            // OFFSET, which repeats a frame's position, is not added twice, and a take that never
            // stands keeps the file's y up.
            let (lowest, hips) = floor_and_hips(sequence);
            assert!((0.0..0.25).contains(&lowest), "{name}: lowest ankle at {lowest} m");
            assert!((0.08..1.2).contains(&hips), "{name}: the hips' median height is {hips} m");
            let lying = ["Lie", "Crawl", "Crouch", "RandomStuff"].iter().any(|k| name.contains(k));
            if !lying {
                assert!(hips > 0.55, "{name}: the hips' median height is {hips} m");
                assert_eq!(detect_up(&sequence.frames), Axis::PosY, "{name}");
            }
        }
    }
    assert_eq!(total, 260, "the README's third batch and the two ASF/AMC pairs");
}
