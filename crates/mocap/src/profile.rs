//! Which source joint is which of the 12 canonical joints: built-in rig profiles, detected
//! from the set of names in a file, or a user's own mapping file.

use crate::{Anchor, MocapError};
use pointlight_fileio::input::{read_text, Content};
use pointlight_skeleton::json::UniqueMap;
use pointlight_skeleton::{Joint, JOINT_COUNT};
use std::collections::BTreeMap;
use std::path::Path;

/// A naming convention of a rig: the source name of each canonical joint, in canonical order.
///
/// For BVH a joint's origin is the joint; for ASF a track is its bone's far end, so the
/// CMU shoulder is `lclavicle` in an AMC file but `lhumerus` in a BVH written from the ASF.
#[derive(Debug, PartialEq, Eq)]
pub struct Profile {
    /// The profile's name, as printed in messages.
    pub name: &'static str,
    /// The kind of track the names refer to: a profile only fits files of its kind.
    pub anchor: Anchor,
    /// The source name of each canonical joint, in canonical order.
    pub joints: [&'static str; JOINT_COUNT],
    /// Other names characteristic of the rig; they break ties when two profiles' joints are all present.
    pub markers: &'static [&'static str],
}

/// The rigs recognised without a `--joint-map`.
pub const PROFILES: &[Profile] = &[
    Profile {
        name: "character-creator",
        anchor: Anchor::BoneStart,
        joints: [
            "CC_Base_L_Upperarm",
            "CC_Base_R_Upperarm",
            "CC_Base_L_Forearm",
            "CC_Base_R_Forearm",
            "CC_Base_L_Hand",
            "CC_Base_R_Hand",
            "CC_Base_L_Thigh",
            "CC_Base_R_Thigh",
            "CC_Base_L_Calf",
            "CC_Base_R_Calf",
            "CC_Base_L_Foot",
            "CC_Base_R_Foot",
        ],
        markers: &["CC_Base_Hip", "CC_Base_L_Clavicle", "CC_Base_R_Clavicle"],
    },
    Profile {
        // `LeftShoulder` is the clavicle here.
        name: "cgspeed-motionbuilder",
        anchor: Anchor::BoneStart,
        joints: [
            "LeftArm",
            "RightArm",
            "LeftForeArm",
            "RightForeArm",
            "LeftHand",
            "RightHand",
            "LeftUpLeg",
            "RightUpLeg",
            "LeftLeg",
            "RightLeg",
            "LeftFoot",
            "RightFoot",
        ],
        markers: &["Hips", "LeftShoulder", "RightShoulder", "LHipJoint", "RHipJoint"],
    },
    Profile {
        // `LeftShoulder` is the upper arm here; the clavicle is `LeftCollar`.
        name: "cgspeed-3dsmax",
        anchor: Anchor::BoneStart,
        joints: [
            "LeftShoulder",
            "RightShoulder",
            "LeftElbow",
            "RightElbow",
            "LeftWrist",
            "RightWrist",
            "LeftHip",
            "RightHip",
            "LeftKnee",
            "RightKnee",
            "LeftAnkle",
            "RightAnkle",
        ],
        markers: &["Hips", "LeftCollar", "RightCollar", "LHipJoint", "RHipJoint"],
    },
    Profile {
        // cgspeed's "Daz-friendly" conversion of CMU: `lShldr` is the upper arm, the clavicle `lCollar`.
        name: "cgspeed-daz",
        anchor: Anchor::BoneStart,
        joints: [
            "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand", "lThigh", "rThigh", "lShin", "rShin",
            "lFoot", "rFoot",
        ],
        markers: &["hip", "abdomen", "chest", "lCollar", "rCollar", "lButtock", "rButtock"],
    },
    Profile {
        // BVH written straight from a CMU ASF: joints carry the bone names, each at its bone's start.
        name: "cmu-asf-bvh",
        anchor: Anchor::BoneStart,
        joints: [
            "lhumerus", "rhumerus", "lradius", "rradius", "lwrist", "rwrist", "lfemur", "rfemur", "ltibia", "rtibia",
            "lfoot", "rfoot",
        ],
        markers: &["lhipjoint", "rhipjoint", "lowerback", "thorax", "lclavicle", "rclavicle"],
    },
    Profile {
        // Blender's Rigify metarig, exported by Blender's BVH exporter.
        name: "blender-rigify",
        anchor: Anchor::BoneStart,
        joints: [
            "upper_arm.L",
            "upper_arm.R",
            "forearm.L",
            "forearm.R",
            "hand.L",
            "hand.R",
            "thigh.L",
            "thigh.R",
            "shin.L",
            "shin.R",
            "foot.L",
            "foot.R",
        ],
        markers: &["spine", "shoulder.L", "shoulder.R", "pelvis.L", "pelvis.R"],
    },
    Profile {
        // ReActIdle's Blender rig has no hand bones: the wrist is the End Site of the forearm.
        name: "blender-no-hands",
        anchor: Anchor::BoneStart,
        joints: [
            "upper_arm.L",
            "upper_arm.R",
            "forearm.L",
            "forearm.R",
            "forearm.L/End Site",
            "forearm.R/End Site",
            "thigh.L",
            "thigh.R",
            "shin.L",
            "shin.R",
            "foot.L",
            "foot.R",
        ],
        markers: &["pelvis", "spine", "shoulder.L", "shoulder.R", "pelvis.L", "pelvis.R"],
    },
    Profile {
        name: "cmu-asf",
        anchor: Anchor::BoneEnd,
        joints: [
            "lclavicle",
            "rclavicle",
            "lhumerus",
            "rhumerus",
            "lradius",
            "rradius",
            "lhipjoint",
            "rhipjoint",
            "lfemur",
            "rfemur",
            "ltibia",
            "rtibia",
        ],
        markers: &["root", "lowerback", "thorax", "lwrist", "rwrist"],
    },
    Profile {
        // Bone far ends: the clavicle ends at the shoulder, the forearm twist bone at the wrist.
        name: "endorphin-asf",
        anchor: Anchor::BoneEnd,
        joints: [
            "LeftClavicleJoint",
            "RightClavicleJoint",
            "LeftShoulderJoint",
            "RightShoulderJoint",
            "LeftForearmTwistJoint",
            "RightForearmTwistJoint",
            "LeftHipJoint_dum",
            "RightHipJoint_dum",
            "LeftHipJoint",
            "RightHipJoint",
            "LeftKneeJoint",
            "RightKneeJoint",
        ],
        markers: &["LowerSpineJoint", "LeftElbowJoint", "RightElbowJoint", "LeftAnkleJoint", "RightAnkleJoint"],
    },
];

/// The source name of each canonical joint, in canonical order: a built-in profile or a user's file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JointMap {
    /// Where the mapping came from (a profile name or a file path), for messages.
    pub origin: String,
    /// The source name of each canonical joint, in canonical order.
    pub names: [String; JOINT_COUNT],
}

impl JointMap {
    /// The mapping of a built-in profile.
    pub fn from_profile(profile: &Profile) -> JointMap {
        JointMap { origin: format!("profile {}", profile.name), names: profile.joints.map(str::to_string) }
    }

    /// Reads `{"left_shoulder": "MyLShoulder", ...}`, which must name all 12 joints and nothing else.
    pub fn from_json_str(text: &str, path: &Path) -> Result<JointMap, MocapError> {
        let UniqueMap(entries) = serde_json::from_str::<UniqueMap<String>>(text).map_err(|e| {
            MocapError::syntax(format!("joint map must be a JSON object of joint name to source name: {e}"))
                .at_line(path, Some(e.line()))
        })?;
        let mut names: [Option<String>; JOINT_COUNT] = Default::default();
        let mut sources: BTreeMap<&str, &str> = BTreeMap::new();
        for (key, source) in &entries {
            let joint = Joint::from_name(key).ok_or_else(|| {
                MocapError::value(format!("unknown joint {key:?} (the 12 joints are {})", canonical_list()))
                    .at_line(path, None)
            })?;
            if let Some(other) = sources.insert(source, key) {
                let m = format!("joints {other} and {key} both name {source:?}: each joint needs its own");
                return Err(MocapError::value(m).at_line(path, None));
            }
            names[joint.index()] = Some(source.clone());
        }
        let missing: Vec<&str> = Joint::ALL.iter().filter(|j| names[j.index()].is_none()).map(|j| j.name()).collect();
        if !missing.is_empty() {
            return Err(
                MocapError::value(format!("joint map does not cover {}", missing.join(", "))).at_line(path, None)
            );
        }
        Ok(JointMap { origin: path.display().to_string(), names: names.map(Option::unwrap_or_default) })
    }

    /// Reads a joint-map JSON file ([`JointMap::from_json_str`]).
    pub fn read(path: &Path) -> Result<JointMap, MocapError> {
        let text = read_text(path, Content::Json).map_err(|e| MocapError::read(&e).at_line(path, None))?;
        JointMap::from_json_str(&text, path)
    }

    /// The index in `names` of each canonical joint, or the list of joints whose name is absent.
    pub fn resolve(&self, names: &[String]) -> Result<[usize; JOINT_COUNT], String> {
        let mut found = [0; JOINT_COUNT];
        let mut missing = Vec::new();
        for joint in Joint::ALL {
            let wanted = &self.names[joint.index()];
            match find(names, wanted) {
                Some(i) => found[joint.index()] = i,
                None => missing.push(format!("{} ({wanted})", joint.name())),
            }
        }
        if missing.is_empty() {
            Ok(found)
        } else {
            Err(format!("{} names no joint of the file for {}", self.origin, missing.join(", ")))
        }
    }
}

/// Picks the profile of `anchor`'s kind whose 12 joint names are all present; among several,
/// the one with most markers present. The error names the joints the closest profile could not
/// find and lists the file's own names, from which a `--joint-map` can be written.
pub fn detect_profile(names: &[String], anchor: Anchor) -> Result<&'static Profile, String> {
    let present = |name: &str| find(names, name).is_some();
    let score = |p: &Profile| {
        let joints = p.joints.iter().filter(|j| present(j)).count();
        let markers = p.markers.iter().filter(|m| present(m)).count();
        (joints, markers)
    };
    let candidates = || PROFILES.iter().filter(|p| p.anchor == anchor);
    let best = candidates().max_by_key(|p| score(p)).expect("every anchor has a profile");
    let best_score = score(best);
    if best_score.0 < JOINT_COUNT {
        let missing: Vec<String> = Joint::ALL
            .iter()
            .filter(|j| !present(best.joints[j.index()]))
            .map(|j| format!("{} ({})", j.name(), best.joints[j.index()]))
            .collect();
        return Err(format!(
            "no joint-name profile fits the {} joints of this file; the closest, {}, lacks {}; \
             give a --joint-map (a JSON object from our joint names to the file's) naming joints of the file, which are: {}",
            names.len(),
            best.name,
            missing.join(", "),
            name_list(names)
        ));
    }
    let tied: Vec<&str> = candidates().filter(|p| score(p) == best_score).map(|p| p.name).collect();
    if tied.len() > 1 {
        return Err(format!("joint names fit several profiles equally ({}); give a --joint-map", tied.join(", ")));
    }
    Ok(best)
}

/// The index of `wanted` in `names`, exactly or else after a namespace prefix
/// (Mixamo writes `mixamorig:LeftArm`).
fn find(names: &[String], wanted: &str) -> Option<usize> {
    names
        .iter()
        .position(|n| n == wanted)
        .or_else(|| names.iter().position(|n| n.rsplit_once(':').is_some_and(|(_, bare)| bare == wanted)))
}

/// The names a message lists, at most [`LISTED_NAMES`] of them, each clipped.
fn name_list(names: &[String]) -> String {
    let clip = |n: &String| match n.char_indices().nth(LISTED_NAME_CHARS) {
        Some((i, _)) => format!("{}...", &n[..i]),
        None => n.clone(),
    };
    let mut list: Vec<String> = names.iter().take(LISTED_NAMES).map(clip).collect();
    if names.len() > LISTED_NAMES {
        list.push(format!("and {} more", names.len() - LISTED_NAMES));
    }
    list.join(" ")
}

/// How many of a file's names an error lists, and how much of each: a rig of 100,000 joints
/// gets a message of a few kilobytes, not of megabytes.
const LISTED_NAMES: usize = 200;
const LISTED_NAME_CHARS: usize = 64;

fn canonical_list() -> String {
    Joint::ALL.iter().map(|j| j.name()).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    fn rig(profile: &str, extra: &[&str]) -> Vec<String> {
        let p = PROFILES.iter().find(|p| p.name == profile).unwrap();
        let mut all = names(&p.joints);
        all.extend(names(extra));
        all
    }

    #[test]
    fn cgspeed_conventions_are_told_apart_by_the_whole_name_set() {
        // Both cgspeed rigs have a `LeftShoulder`; it is the clavicle in one, the upper arm in the other.
        let mb = rig("cgspeed-motionbuilder", &["Hips", "LHipJoint", "LeftShoulder", "RightShoulder", "Spine"]);
        assert_eq!(detect_profile(&mb, Anchor::BoneStart).unwrap().name, "cgspeed-motionbuilder");
        let max = rig("cgspeed-3dsmax", &["Hips", "LHipJoint", "LeftCollar", "RightCollar"]);
        assert_eq!(detect_profile(&max, Anchor::BoneStart).unwrap().name, "cgspeed-3dsmax");
        let mb_map = JointMap::from_profile(detect_profile(&mb, Anchor::BoneStart).unwrap());
        assert_eq!(mb[mb_map.resolve(&mb).unwrap()[Joint::LeftShoulder.index()]], "LeftArm");
    }

    #[test]
    fn a_wrist_that_is_only_an_end_site_is_named_by_it() {
        // ReActIdle's rig: no hand bones, the forearm's End Site is the wrist.
        let end_sites = ["forearm.L/End Site", "forearm.R/End Site", "foot.L/End Site", "face/End Site"];
        let mut reactidle = rig("blender-rigify", &["pelvis", "spine", "shoulder.L", "shoulder.R"]);
        reactidle.retain(|n| !n.starts_with("hand."));
        reactidle.extend(names(&end_sites));
        let profile = detect_profile(&reactidle, Anchor::BoneStart).unwrap();
        assert_eq!(profile.name, "blender-no-hands");
        let columns = JointMap::from_profile(profile).resolve(&reactidle).unwrap();
        assert_eq!(reactidle[columns[Joint::LeftWrist.index()]], "forearm.L/End Site");
        // With hand bones the forearm has no End Site, and the hand is the wrist.
        let rigify = rig("blender-rigify", &["spine", "shoulder.L", "hand.L/End Site"]);
        assert_eq!(detect_profile(&rigify, Anchor::BoneStart).unwrap().name, "blender-rigify");
        // A map naming an End Site the file lacks says which.
        let mut map = JointMap::from_profile(profile);
        map.names[Joint::RightWrist.index()] = "hand.R/End Site".into();
        let err = map.resolve(&reactidle).unwrap_err();
        assert!(err.contains("right_wrist (hand.R/End Site)"), "{err}");
    }

    #[test]
    fn a_long_name_list_is_capped() {
        let many: Vec<String> = (0..100_000).map(|i| format!("joint_{i}")).collect();
        let err = detect_profile(&many, Anchor::BoneStart).unwrap_err();
        assert!(err.len() < 4_000 && err.contains("and 99800 more"), "{} bytes", err.len());
    }

    #[test]
    fn namespaced_names_match_after_the_prefix() {
        let mixamo: Vec<String> =
            rig("cgspeed-motionbuilder", &["Hips"]).iter().map(|n| format!("mixamorig:{n}")).collect();
        let profile = detect_profile(&mixamo, Anchor::BoneStart).unwrap();
        assert_eq!(profile.name, "cgspeed-motionbuilder");
        let columns = JointMap::from_profile(profile).resolve(&mixamo).unwrap();
        assert_eq!(mixamo[columns[Joint::RightWrist.index()]], "mixamorig:RightHand");
        // An exact name wins over a namespaced one.
        let both = names(&["x:LeftArm", "LeftArm"]);
        assert_eq!(find(&both, "LeftArm"), Some(1));
    }

    #[test]
    fn markers_break_ties_and_equal_ties_are_refused() {
        // Every joint of both cgspeed conventions present: only the markers can decide.
        let mut both = rig("cgspeed-motionbuilder", &[]);
        both.extend(rig("cgspeed-3dsmax", &["LeftCollar"]));
        // MotionBuilder's markers LeftShoulder and RightShoulder (2) against 3dsMax's LeftCollar (1).
        assert_eq!(detect_profile(&both, Anchor::BoneStart).unwrap().name, "cgspeed-motionbuilder");
        both.push("RightCollar".into());
        let err = detect_profile(&both, Anchor::BoneStart).unwrap_err();
        assert!(err.contains("several profiles") && err.contains("cgspeed-3dsmax"), "{err}");
    }

    #[test]
    fn no_match_lists_the_missing_joints_of_the_closest_profile() {
        let mut partial = rig("character-creator", &["CC_Base_Hip"]);
        partial.retain(|n| n != "CC_Base_L_Hand" && n != "CC_Base_R_Calf");
        let err = detect_profile(&partial, Anchor::BoneStart).unwrap_err();
        assert!(err.contains("character-creator"), "{err}");
        assert!(err.contains("left_wrist (CC_Base_L_Hand)") && err.contains("right_knee (CC_Base_R_Calf)"), "{err}");
        assert!(!err.contains("left_elbow"), "{err}");
    }

    #[test]
    fn joint_map_file_must_cover_all_joints() {
        let path = Path::new("map.json");
        let full: BTreeMap<&str, String> = Joint::ALL.iter().map(|j| (j.name(), format!("My_{}", j.name()))).collect();
        let text = serde_json::to_string(&full).unwrap();
        let map = JointMap::from_json_str(&text, path).unwrap();
        assert_eq!(map.names[Joint::RightKnee.index()], "My_right_knee");

        let short =
            text.replace("\"left_ankle\":\"My_left_ankle\",", "").replace(",\"right_wrist\":\"My_right_wrist\"", "");
        let err = JointMap::from_json_str(&short, path).unwrap_err().to_string();
        assert!(err.starts_with("map.json") && err.contains("right_wrist, left_ankle"), "{err}");
        let unknown = text.replace("\"left_ankle\"", "\"left_toe\"");
        assert!(JointMap::from_json_str(&unknown, path).unwrap_err().to_string().contains("left_toe"));
        let broken = JointMap::from_json_str("{\n\"left_ankle\": 3}", path).unwrap_err();
        assert_eq!(broken.line, Some(2));
        let repeated = text.replace("\"right_knee\"", "\"left_ankle\"");
        let err = JointMap::from_json_str(&repeated, path).unwrap_err().to_string();
        assert!(err.starts_with("map.json") && err.contains("\"left_ankle\" is given twice"), "{err}");
        let shared = text.replace("My_right_knee", "My_left_knee");
        let err = JointMap::from_json_str(&shared, path).unwrap_err().to_string();
        assert!(err.contains("left_knee and right_knee both name \"My_left_knee\""), "{err}");
    }
}
