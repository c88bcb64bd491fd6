//! ASF/AMC bad input: every fault is an error naming the file and the line, never a panic.

use std::path::Path;

use pointlight_mocap::acclaim::{parse_asf, read_asf_amc};
use pointlight_mocap::MocapError;

/// A valid two-bone skeleton; line numbers below count from its first line.
const ASF: &str = "\
:version 1.10
:name test
:units
  length 0.45
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name femur
    direction 0 -1 0
    length 7
    axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
    id 2
    name tibia
    direction 0 -1 0
    length 7
    axis 0 0 20 XYZ
    dof rx
    limits (-10.0 170.0)
  end
:hierarchy
  begin
    root femur
    femur tibia
  end
";

const AMC: &str = "\
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 4 5 6
femur 10 20 30
tibia 40
2
root 1 2 3 4 5 6
femur 10 20 30
tibia 40
";

fn asf_error(asf: &str) -> MocapError {
    let err = read_asf_amc(asf, Path::new("bad.asf"), AMC, Path::new("good.amc")).unwrap_err();
    assert_eq!(err.path.as_deref(), Some(Path::new("bad.asf")), "{err}");
    err
}

fn amc_error(amc: &str) -> MocapError {
    let err = read_asf_amc(ASF, Path::new("good.asf"), amc, Path::new("bad.amc")).unwrap_err();
    assert_eq!(err.path.as_deref(), Some(Path::new("bad.amc")), "{err}");
    err
}

fn assert_fault(err: MocapError, line: usize, fragment: &str) {
    assert_eq!(err.line, Some(line), "{err}");
    assert!(err.message.contains(fragment), "'{}' lacks '{fragment}'", err.message);
    let shown = err.to_string();
    assert!(shown.starts_with(&format!("{}:{line}: ", err.path.as_ref().unwrap().display())), "{shown}");
}

#[test]
fn the_valid_pair_reads() {
    let tracks = read_asf_amc(ASF, Path::new("good.asf"), AMC, Path::new("good.amc")).unwrap();
    assert_eq!(tracks.frame_count(), 2);
    parse_asf(&ASF.replace('\n', "\r\n"), Path::new("crlf.asf")).unwrap();
}

#[test]
fn missing_hierarchy() {
    let asf = &ASF[..ASF.find(":hierarchy").unwrap()];
    assert_fault(asf_error(asf), 31, "no :hierarchy");
}

#[test]
fn missing_root() {
    let asf = ASF.replace(":root", ":rootless");
    assert_fault(asf_error(&asf), 36, "no :root");
}

#[test]
fn hierarchy_naming_an_unknown_bone() {
    assert_fault(asf_error(&ASF.replace("femur tibia", "femur fibula")), 35, "unknown bone 'fibula'");
    assert_fault(asf_error(&ASF.replace("root femur", "pelvis femur")), 34, "unknown bone 'pelvis'");
}

#[test]
fn bone_left_out_of_the_hierarchy() {
    assert_fault(asf_error(&ASF.replace("    femur tibia\n", "")), 23, "'tibia' is not attached");
}

#[test]
fn hierarchy_giving_two_parents() {
    assert_fault(asf_error(&ASF.replace("femur tibia", "femur tibia\n    root tibia")), 36, "second parent");
}

#[test]
fn bad_numbers() {
    assert_fault(
        asf_error(
            &ASF.replace("length 7\n    axis 0 0 20 XYZ\n    dof rx\n", "length 7x\n    axis 0 0 20 XYZ\n    dof rx\n"),
        ),
        27,
        "'7x' is not a number",
    );
    assert_fault(asf_error(&ASF.replace("length 0.45", "length zero")), 4, "'zero' is not a number");
    assert_fault(asf_error(&ASF.replace("length 0.45", "length -1")), 4, "must be 0.0001 to 10000");
    // 1e300 gave coordinates of 1e-301 m with exit 0.
    assert_fault(asf_error(&ASF.replace("length 0.45", "length 1e300")), 4, "units length must be 0.0001 to 10000");
    assert_fault(asf_error(&ASF.replace("id 2", "id two")), 24, "not an integer");
    assert_fault(asf_error(&ASF.replace("(-10.0 170.0)", "(-10.0 abc)")), 30, "'abc' is not a number");
}

#[test]
fn non_finite_asf_values() {
    assert_fault(asf_error(&ASF.replacen("direction 0 -1 0", "direction NaN -1 0", 1)), 15, "not a finite number");
    assert_fault(asf_error(&ASF.replacen("axis 0 0 20", "axis 0 inf 20", 1)), 17, "not a finite number");
}

#[test]
fn dof_count_mismatch_with_limits() {
    let asf = ASF.replace("           (-60.0 70.0)\n", "");
    assert_fault(asf_error(&asf), 19, "has 3 dofs but 2 limits");
}

#[test]
fn bad_dof_and_axis_tokens() {
    assert_fault(asf_error(&ASF.replacen("dof rx ry rz", "dof rx rq rz", 1)), 18, "unknown degree of freedom 'rq'");
    assert_fault(asf_error(&ASF.replacen("dof rx ry rz", "dof rx rx rz", 1)), 18, "listed twice");
    assert_fault(asf_error(&ASF.replacen("axis 0 0 20 XYZ", "axis 0 0 20 XXY", 1)), 17, "not an order");
    assert_fault(asf_error(&ASF.replacen("axis 0 0 20 XYZ", "axis 0 0 20", 1)), 17, "three angles and an order");
    assert_fault(asf_error(&ASF.replace("order TX TY TZ RX RY RZ", "order TX TY TZ RX RY L")), 7, "length dof");
}

#[test]
fn truncated_asf() {
    // Cut inside the second bone block: it never ends.
    let cut = &ASF[..ASF.find("    dof rx\n").unwrap()];
    assert_fault(asf_error(cut), 28, "bone block opened at line 23 has no 'end'");
    // Cut inside the hierarchy.
    let cut = &ASF[..ASF.rfind("  end").unwrap()];
    assert_fault(asf_error(cut), 35, ":hierarchy opened at line 32 has no 'end'");
}

#[test]
fn malformed_asf_structure() {
    assert_fault(asf_error(&format!("version 1.10\n{ASF}")), 1, "expected a ':section' keyword");
    assert_fault(asf_error(&ASF.replacen("  begin", "  start", 1)), 12, "expected 'begin'");
    assert_fault(asf_error(&ASF.replace("name tibia", "name femur")), 23, "defined twice (first at line 12)");
    assert_fault(asf_error(&ASF.replace("name tibia", "name root")), 25, "reserved");
    assert_fault(
        asf_error(&ASF.replace(
            "direction 0 -1 0\n    length 7\n    axis 0 0 20 XYZ\n    dof rx\n",
            "direction 0 0 0\n    length 7\n    axis 0 0 20 XYZ\n    dof rx\n",
        )),
        26,
        "zero direction",
    );
    assert_fault(asf_error(&format!("{ASF}:root\n  order TX\n")), 37, "second :root");
    assert_fault(asf_error(&format!("{ASF}:units\n  angle rad\n")), 37, ":units must come before");
}

#[test]
fn amc_wrong_number_of_values() {
    assert_fault(
        amc_error(&AMC.replacen("femur 10 20 30", "femur 10 20", 1)),
        5,
        "has 3 dofs but the line gives 2 values",
    );
    assert_fault(amc_error(&AMC.replacen("tibia 40", "tibia 40 50", 1)), 6, "has 1 dofs but the line gives 2 values");
}

#[test]
fn amc_non_finite_and_bad_numbers() {
    assert_fault(amc_error(&AMC.replacen("femur 10 20 30", "femur 10 nan 30", 1)), 5, "'nan' is not a finite number");
    assert_fault(amc_error(&AMC.replacen("tibia 40", "tibia -inf", 1)), 6, "not a finite number");
    assert_fault(amc_error(&AMC.replacen("root 1 2 3", "root 1 2.2.2 3", 1)), 4, "'2.2.2' is not a number");
}

#[test]
fn amc_unknown_bone() {
    assert_fault(amc_error(&AMC.replacen("tibia 40", "fibula 40", 1)), 6, "unknown bone 'fibula'");
}

#[test]
fn truncated_amc() {
    // Cut in the middle of a line.
    let cut = &AMC[..AMC.rfind(" 30").unwrap()];
    assert_fault(amc_error(cut), 9, "has 3 dofs but the line gives 2 values");
    // Cut at a line boundary: a fully specified frame lacks bones.
    let cut = &AMC[..AMC.rfind("femur").unwrap()];
    assert_fault(amc_error(cut), 7, "frame 2 has no line for 'femur'");
}

#[test]
fn amc_frame_structure() {
    assert_fault(amc_error(&AMC.replacen("\n2\n", "\n3\n", 1)), 7, "frame 3 follows frame 1");
    assert_fault(amc_error(&AMC.replacen("\n1\n", "\nroot 0 0 0 0 0 0\n1\n", 1)), 3, "before the first frame");
    assert_fault(amc_error(":FULLY-SPECIFIED\n:DEGREES\n"), 2, "no frames");
    assert_fault(amc_error(&AMC.replacen("tibia 40", "tibia 40\nfemur 1 2 3", 1)), 7, "appears twice in frame 1");
    assert_fault(amc_error(&AMC.replacen("tibia 40\n2\n", "tibia 40\n:RADIANS\n2\n", 1)), 7, "after the first frame");
    assert_fault(
        amc_error(&AMC.replace("\n2\n", "\n18446744073709551615\n").replacen("\n1\n", "\n18446744073709551615\n", 1)),
        7,
        "must count up",
    );
}

#[test]
fn overflowing_positions() {
    let amc = AMC.replacen("root 1 2 3", "root 1 -1e308 3", 1).replacen("femur 10 20 30", "femur 0 0 0", 1);
    let asf = ASF.replacen("length 7", "length 1e308", 1);
    let err = read_asf_amc(&asf, Path::new("good.asf"), &amc, Path::new("bad.amc")).unwrap_err();
    assert_eq!(err.path.as_deref(), Some(Path::new("bad.amc")));
    assert_fault(err, 3, "frame 1: positions overflow");
}

#[test]
fn motion_too_large_for_its_size() {
    // A wide skeleton and many empty frames: a few bytes per frame would cost a whole pose each.
    let bones = 1000;
    let mut asf = String::from(":root\n  order TX TY TZ\n:bonedata\n");
    for b in 0..bones {
        asf.push_str(&format!("  begin\n    name b{b}\n    direction 0 1 0\n    length 1\n  end\n"));
    }
    asf.push_str(":hierarchy\n  begin\n    root");
    (0..bones).for_each(|b| asf.push_str(&format!(" b{b}")));
    asf.push_str("\n  end\n");
    let frames = pointlight_mocap::acclaim::MAX_POSITIONS / (bones + 1) + 1;
    let amc: String = (1..=frames).map(|f| format!("{f}\n")).collect();
    let err = read_asf_amc(&asf, Path::new("wide.asf"), &amc, Path::new("bad.amc")).unwrap_err();
    assert_eq!(err.path.as_deref(), Some(Path::new("bad.amc")));
    assert_fault(err, frames, "motion too large");
}

#[test]
fn faults_have_kinds() {
    use pointlight_mocap::{read_motion_file, ExtractOptions};
    use pointlight_skeleton::InputErrorKind::{Io, Parameter, Syntax, Value};
    let truncated = &AMC[..AMC.rfind("femur").unwrap()];
    assert_eq!(amc_error(truncated).kind(), Syntax);
    assert_eq!(amc_error(&AMC.replacen("root 1 2 3", "root 1 2.2.2 3", 1)).kind(), Syntax);
    assert_eq!(amc_error(&AMC.replacen("femur 10 20 30", "femur 10 nan 30", 1)).kind(), Value);
    assert_eq!(amc_error(&AMC.replacen("\n2\n", "\n3\n", 1)).kind(), Value);
    assert_eq!(asf_error(&ASF.replace("femur tibia", "femur fibula")).kind(), Syntax);
    assert_eq!(asf_error(&ASF.replacen("length 7", "length -7", 1)).kind(), Value);
    let options = ExtractOptions::default();
    let missing = read_motion_file(Path::new("/nonexistent/walk.bvh"), None, &options).unwrap_err();
    assert_eq!(missing.kind(), Io, "{missing}");
    let not_motion = read_motion_file(Path::new("walk.txt"), None, &options).unwrap_err();
    assert_eq!(not_motion.kind(), Parameter, "{not_motion}");
}
