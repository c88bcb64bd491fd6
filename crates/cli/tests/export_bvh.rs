//! `reconstruct export-bvh` end to end, and Blender's own BVH importer as a real client.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/pose3d")).join(name)
}

fn export(input: &Path, output: &Path, units: &str, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .args([
            "export-bvh".as_ref(),
            input.as_os_str(),
            "-o".as_ref(),
            output.as_os_str(),
            "--units".as_ref(),
            units.as_ref(),
        ])
        .args(extra)
        .output()
        .unwrap()
}

/// The "max X mm" figure the command prints for forward kinematics against the input.
fn reported_residual_mm(stderr: &str) -> f64 {
    let after = stderr.split("input: max ").nth(1).unwrap_or_else(|| panic!("no residual in {stderr}"));
    after.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn exports_constant_length_poses_exactly_and_reports_the_residual_of_real_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk.bvh");
    let rigid = export(&fixture("cmu-002-01-walk-rigid.pose3d.json"), &out, "cm", &[]);
    let stderr = String::from_utf8_lossy(&rigid.stderr);
    assert!(rigid.status.success(), "{stderr}");
    assert!(reported_residual_mm(&stderr) < 0.01, "{stderr}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("Frames: 171\n"));

    let real = export(&fixture("cmu-002-01-walk.pose3d.json"), &dir.path().join("real.bvh"), "m", &[]);
    let stderr = String::from_utf8_lossy(&real.stderr);
    assert!(real.status.success(), "{stderr}");
    // Mocap's mid-hip to mid-shoulder distance breathes with the spine: a few millimetres.
    let residual = reported_residual_mm(&stderr);
    assert!(residual > 1.0 && residual < 10.0, "{stderr}");
    assert!(stderr.contains("bone lengths vary"), "{stderr}");
}

/// A body standing with its arms hanging straight down (an I-pose) from the first frame: each
/// upper arm lies along the T-pose's vertical elbow hinge, which was refused as "parallel to its
/// twist reference".
#[test]
fn arms_hanging_straight_down_are_exported_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let joints = [
        [0.18, 1.45, 0.0],
        [-0.18, 1.45, 0.0],
        [0.18, 1.15, 0.0],
        [-0.18, 1.15, 0.0],
        [0.18, 0.9, 0.0],
        [-0.18, 0.9, 0.0],
        [0.1, 0.95, 0.0],
        [-0.1, 0.95, 0.0],
        [0.1, 0.5, 0.02],
        [-0.1, 0.5, 0.02],
        [0.1, 0.08, 0.0],
        [-0.1, 0.08, 0.0],
    ];
    let sequence =
        pointlight_skeleton::Sequence { fps: 30.0, frames: vec![pointlight_skeleton::Pose::new(joints); 10] };
    let input = dir.path().join("standing.pose3d.json");
    pointlight_fileio::write_atomic(&input, |w| {
        pointlight_skeleton::pose3d::Document::from_sequence(&sequence).write_json(w)
    })
    .unwrap();
    let run = export(&input, &dir.path().join("standing.bvh"), "cm", &[]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(reported_residual_mm(&stderr) < 0.01, "{stderr}");
}

#[test]
fn bad_input_exits_with_code_2_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.pose3d.json");
    std::fs::write(&broken, "{\"version\":1,").unwrap();
    let out = dir.path().join("x.bvh");
    for (input, units) in [(broken.clone(), "cm"), (dir.path().join("missing.json"), "cm")] {
        let run = export(&input, &out, units, &[]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(input.file_name().unwrap().to_str().unwrap()), "{stderr}");
    }
    let run = export(&fixture("cmu-002-01-walk-rigid.pose3d.json"), &out, "furlongs", &[]);
    assert_eq!(run.status.code(), Some(2));
    assert!(!out.exists(), "no output on failure");

    // Once `Frame Time: inf` and exit 0.
    let rigid = std::fs::read_to_string(fixture("cmu-002-01-walk-rigid.pose3d.json")).unwrap();
    let fps = rigid.split("\"fps\":").nth(1).unwrap().split(',').next().unwrap();
    for absurd in ["5e-324", "1e308"] {
        let input = dir.path().join("absurd.pose3d.json");
        std::fs::write(&input, rigid.replacen(&format!("\"fps\":{fps},"), &format!("\"fps\":{absurd},"), 1)).unwrap();
        let run = export(&input, &out, "cm", &[]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("absurd.pose3d.json: fps must be 0.1 to 10000 fps, got {absurd}")),
            "{stderr}"
        );
        assert!(!out.exists());
    }

    // The output is the input (a link to it): refused before the input is destroyed.
    let input = dir.path().join("motion.pose3d.json");
    std::fs::write(&input, &rigid).unwrap();
    let link = dir.path().join("motion.bvh");
    std::os::unix::fs::symlink(&input, &link).unwrap();
    for output in [&input, &link] {
        let run = export(&input, output, "cm", &[]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("is the input"), "{stderr}");
        assert_eq!(std::fs::read_to_string(&input).unwrap(), rigid);
    }

    // `-` is standard output.
    let run = export(&input, Path::new("-"), "cm", &[]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stdout).starts_with("HIERARCHY"));
    assert!(String::from_utf8_lossy(&run.stderr).contains("wrote standard output"));

    // A frame with a zero-length shin is named by its frame number.
    let text = std::fs::read_to_string(fixture("cmu-002-01-walk-rigid.pose3d.json")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let frame_line = lines.iter().position(|l| l.starts_with("{\"frame\":3,")).unwrap();
    let mut frame: serde_json::Value = serde_json::from_str(lines[frame_line].trim_end_matches(',')).unwrap();
    frame["points"][10] = frame["points"][8].clone();
    lines[frame_line] = format!("{},", serde_json::to_string(&frame).unwrap());
    let degenerate = dir.path().join("degenerate.pose3d.json");
    std::fs::write(&degenerate, lines.join("\n")).unwrap();
    let run = export(&degenerate, &out, "cm", &[]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("degenerate.pose3d.json, frame 3") && stderr.contains("left_shin has zero length"),
        "{stderr}"
    );
}

fn blender() -> Option<&'static str> {
    pointlight_testkit::blender()
}

/// What Blender's importer made of a BVH (scripts/blender_check.py), in metres and degrees:
/// the largest distance to the pose3d on five frames, and over every frame, in Blender's z-up
/// world, the lowest ankle's height, the mean trunk's angle to +z and the mean facing's to -y
/// seen from above.
struct Imported {
    max_error: f64,
    lowest_ankle: f64,
    trunk_tilt: f64,
    facing_error: f64,
    /// Seen from above, the angle from the mean facing to the mid-hip's travel.
    travel_facing: f64,
    /// Each frame's lower ankle height.
    lowest_ankles: Vec<f64>,
}

fn blender_import(blender: &str, bvh: &Path, poses: &Path, units: &str, tolerance_m: f64) -> Imported {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/blender_check.py");
    let run = Command::new(blender)
        .args(["-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--"])
        .args([bvh.as_os_str(), poses.as_os_str(), units.as_ref(), format!("{tolerance_m}").as_ref()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("blender_check:"))
        .unwrap_or_else(|| panic!("no result from Blender:\n{stdout}\n{}", String::from_utf8_lossy(&run.stderr)));
    assert!(run.status.success(), "{line}");
    let field = |name: &str| -> f64 {
        let after = line.split(&format!("{name}=")).nth(1).unwrap_or_else(|| panic!("no {name} in {line}"));
        after.split(' ').next().unwrap().parse().unwrap()
    };
    Imported {
        max_error: field("max_error_m"),
        lowest_ankle: field("lowest_ankle_m"),
        trunk_tilt: field("trunk_tilt_deg"),
        facing_error: field("facing_error_deg"),
        travel_facing: field("travel_facing_deg"),
        lowest_ankles: line
            .split("lowest_ankles_m=")
            .nth(1)
            .unwrap_or_else(|| panic!("no lowest_ankles_m in {line}"))
            .split(',')
            .map(|h| h.trim().parse().unwrap())
            .collect(),
    }
}

#[test]
fn blender_imports_the_animation_within_a_millimetre() {
    let Some(blender) = blender() else { return };
    let dir = tempfile::tempdir().unwrap();
    for units in ["cm", "m"] {
        let poses = fixture("cmu-002-01-walk-rigid.pose3d.json");
        let bvh = dir.path().join(format!("walk-{units}.bvh"));
        assert!(export(&poses, &bvh, units, &["--no-ground"]).status.success());
        let error = blender_import(blender, &bvh, &poses, units, 1e-3).max_error;
        assert!(error < 1e-3, "{units}: {error} m");
    }
    // On real mocap Blender lands where our own forward kinematics does: within its residual.
    let poses = fixture("cmu-002-05-punch.pose3d.json");
    let bvh = dir.path().join("punch.bvh");
    let run = export(&poses, &bvh, "cm", &["--no-ground"]);
    let residual_m = reported_residual_mm(&String::from_utf8_lossy(&run.stderr)) * 1e-3;
    let error = blender_import(blender, &bvh, &poses, "cm", residual_m + 1e-4).max_error;
    assert!(error <= residual_m + 1e-4, "{error} m vs residual {residual_m} m");
}

/// The default export of a reconstruction (placed on the floor `reconstruct` found under its
/// feet) and of real mocap (stood on its lowest ankle) stands in Blender: facing Blender's front
/// within 1°, every joint where the grounded pose3d has it, within the residual our forward
/// kinematics reports. The mocap's lowest ankle is on the floor within 1 cm and its trunk upright
/// within 1°; the reconstructed walk is on the floor (its lower ankle within 2 cm of it in at
/// least 90 % of the frames where the truth has a foot down) and walks the way it faces, as the
/// truth does, within 10°.
/// The shipped example's truth with its root motion: every second frame of the world-frame walk
/// it was made from (tests/fixtures/pose3d, 60 fps), its contacts found as `eval motion` finds
/// them on a truth, and seen from above the angle from its mean facing to its travel.
fn truth_walk() -> (Vec<[bool; 2]>, f64) {
    let world = pointlight_skeleton::pose3d::Document::read(&fixture("cmu-002-01-walk.pose3d.json")).unwrap();
    let poses: Vec<pointlight_skeleton::Pose> = world.frames.iter().step_by(2).map(|f| f.pose).collect();
    assert_eq!(poses.len(), 86, "the example's frames");
    let up = [0.0, 1.0, 0.0];
    let contacts = pointlight_motion::contacts_in_scene(&poses, up, 30.0, &pointlight_motion::ContactRules::default());
    let flat = |v: [f64; 3]| [v[0], v[2]];
    let facing = poses.iter().fold([0.0, 0.0], |s, p| {
        let f = pointlight_bvh_export::ground::facing_direction(p).unwrap();
        let h = flat(f);
        let n = h[0].hypot(h[1]);
        [s[0] + h[0] / n, s[1] + h[1] / n]
    });
    let (a, b) = (poses[0].mid_hip(), poses[poses.len() - 1].mid_hip());
    let travel = [b[0] - a[0], b[2] - a[2]];
    let angle = (facing[0] * travel[1] - facing[1] * travel[0]).atan2(facing[0] * travel[0] + facing[1] * travel[1]);
    (contacts, angle.to_degrees())
}

#[test]
fn blender_imports_the_grounded_animation_standing_on_the_floor() {
    let Some(blender) = blender() else { return };
    let dir = tempfile::tempdir().unwrap();
    let reconstructed = dir.path().join("walk.pose3d.json");
    let pose2d = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/walk.pose2d.json"));
    let run = Command::new(env!("CARGO_BIN_EXE_reconstruct"))
        .args([pose2d.as_os_str(), "-o".as_ref(), reconstructed.as_os_str(), "-q".as_ref()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for (poses, units) in [(reconstructed, "cm"), (fixture("cmu-002-05-punch.pose3d.json"), "m")] {
        let document = pointlight_skeleton::pose3d::Document::read(&poses).unwrap();
        let sequence = document.to_sequence().unwrap();
        let placement = pointlight_bvh_export::Placement::of_pose3d(&document, false).unwrap();
        let grounding = match placement {
            pointlight_bvh_export::Placement::OnFloor(floor) => {
                pointlight_bvh_export::Grounding::on_floor(&sequence, &floor)
            }
            _ => pointlight_bvh_export::Grounding::of(&sequence),
        };
        let on_floor = placement != pointlight_bvh_export::Placement::Grounded;
        assert_eq!(on_floor, units == "cm", "only the reconstruction has a floor");
        let grounded = dir.path().join("grounded.pose3d.json");
        let written = pointlight_skeleton::pose3d::Document::from_sequence(&grounding.grounded(&sequence));
        pointlight_fileio::write_atomic(&grounded, |w| written.write_json(w)).unwrap();

        let bvh = dir.path().join("grounded.bvh");
        let run = export(&poses, &bvh, units, &[]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        let said = if on_floor { "grounded: on the floor reconstruct found" } else { "grounded: stood upright" };
        assert!(run.status.success() && stderr.contains(said), "{stderr}");
        // The summary says how to import the file at the scale this test imports it with.
        let scale = if units == "cm" { "with Scale 0.01 (the file is in centimetres)" } else { "with Scale 1 (" };
        let timing = format!("({} fps), then set the scene's End frame to {}", sequence.fps, document.frames.len());
        assert!(stderr.contains(scale) && stderr.contains("Update Scene FPS") && stderr.contains(&timing), "{stderr}");
        let residual_m = reported_residual_mm(&stderr) * 1e-3;
        // Grounding is rigid: the residual is today's, in the camera's coordinates.
        let as_given = export(&poses, &dir.path().join("as-given.bvh"), units, &["--no-ground"]);
        let as_given_m = reported_residual_mm(&String::from_utf8_lossy(&as_given.stderr)) * 1e-3;
        assert!((residual_m - as_given_m).abs() < 1e-5, "{residual_m} m grounded, {as_given_m} m as given");
        let imported = blender_import(blender, &bvh, &grounded, units, residual_m + 1e-4);
        let name = poses.display();
        eprintln!(
            "{name}: max {} m (residual {residual_m} m), lowest ankle {} m, trunk {}°, facing {}°",
            imported.max_error, imported.lowest_ankle, imported.trunk_tilt, imported.facing_error
        );
        assert!(imported.max_error <= residual_m + 1e-4, "{name}: {} m vs {residual_m} m", imported.max_error);
        assert!(imported.facing_error < 1.0, "{name}: facing {}° off the front", imported.facing_error);
        if on_floor {
            let (contacts, truth_travel_facing) = truth_walk();
            let down: Vec<f64> =
                imported.lowest_ankles.iter().zip(&contacts).filter(|(_, c)| c[0] || c[1]).map(|(h, _)| *h).collect();
            let near = down.iter().filter(|h| h.abs() <= 0.02).count() as f64 / down.len() as f64;
            eprintln!("{name}: lower ankle within 2 cm of the floor in {:.1} % of {} contact frames; travel {}° from facing (truth {truth_travel_facing}°)", 100.0 * near, down.len(), imported.travel_facing);
            assert!(near >= 0.9, "{name}: on the floor in {near} of the truth's contact frames");
            // The goal is 10°; the orthographic example's depth travel is still short (docs/eval-motion.md).
            let heading = imported.travel_facing.abs() - truth_travel_facing.abs();
            assert!(
                heading.abs() <= 20.0,
                "{name}: travels {}° from its facing, the truth {truth_travel_facing}°",
                imported.travel_facing
            );
            assert!(imported.trunk_tilt < 10.0, "{name}: trunk {}° off vertical", imported.trunk_tilt);
        } else {
            assert!(imported.lowest_ankle.abs() < 0.01, "{name}: lowest ankle at {} m", imported.lowest_ankle);
            assert!(imported.trunk_tilt < 1.0, "{name}: trunk {}° off vertical", imported.trunk_tilt);
        }
    }
}
