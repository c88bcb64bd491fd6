//! What the tests need from outside the repository, found or skipped in one way.
//!
//! A fresh clone has no shared mocap, Blender, Chromium or pose detector, and its tests should still pass, so a
//! test whose requirement is missing is skipped with a message. CI has all three and sets a
//! switch per requirement (`.ci/run`), and there a missing requirement fails the test instead,
//! so that a test can never pass in CI by skipping.
//!
//! The CPU clocks the benchmarks time themselves with ([`cpu`]) are here too, written once for
//! every crate's benchmarks, and the irregular points that geometry tests build poses from
//! ([`irregular_points`]).
#![warn(missing_docs)]

pub mod cpu;

use std::path::{Path, PathBuf};
use std::process::Command;

/// `N` points with no symmetry (no two coordinates alike, no plane through them all), so that a
/// geometry test cannot pass by accident of a special configuration.
pub fn irregular_points<const N: usize>() -> [[f64; 3]; N] {
    std::array::from_fn(|i| {
        let t = i as f64;
        [(t * 0.9).cos() * 0.4, 1.5 - 0.11 * t, 0.3 * (t * 1.7).sin()]
    })
}

/// Something a test needs that a fresh clone may not have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Requirement {
    /// The shared motion capture beside the clone (`../shared/data`).
    Data,
    /// Blender on the `PATH`, for the BVH import checks.
    Blender,
    /// Chromium at `/usr/bin/chromium`, driven by node with tests/e2e's playwright-core.
    Browser,
    /// A Python interpreter with MediaPipe Pose (`pointlight_detect::PACKAGE`), for `detect`.
    Detector,
}

impl Requirement {
    /// The environment variable that, set to `1`, turns a skip into a failure.
    pub fn switch(self) -> &'static str {
        match self {
            Requirement::Data => "POINTLIGHT_REQUIRE_DATA",
            Requirement::Blender => "POINTLIGHT_REQUIRE_BLENDER",
            Requirement::Browser => "POINTLIGHT_REQUIRE_BROWSER",
            Requirement::Detector => "POINTLIGHT_REQUIRE_DETECTOR",
        }
    }

    fn required(self) -> bool {
        std::env::var(self.switch()).as_deref() == Ok("1")
    }
}

/// Decides a test whose requirement is missing (`Some(reason)`): returns whether to skip it,
/// after printing why; panics instead when the requirement's switch is set.
pub fn skip(requirement: Requirement, missing: Option<String>) -> bool {
    let Some(reason) = missing else { return false };
    assert!(!requirement.required(), "{}=1 but {reason}", requirement.switch());
    eprintln!("SKIPPED: {reason}");
    true
}

/// The shared mocap folder (`../shared/data` beside the workspace), or `None` when a test may skip.
pub fn shared_data() -> Option<PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    let missing = (!path.is_dir()).then(|| format!("no shared mocap at {}", path.display()));
    (!skip(Requirement::Data, missing)).then_some(path)
}

/// One file or folder of the shared mocap, or `None` when a test may skip.
pub fn shared_file(relative: &str) -> Option<PathBuf> {
    let path = shared_data()?.join(relative);
    let missing = (!path.exists()).then(|| format!("{} is absent from the shared mocap", path.display()));
    (!skip(Requirement::Data, missing)).then_some(path)
}

/// The Blender executable, or `None` when a test may skip.
pub fn blender() -> Option<&'static str> {
    let missing = (!runs("blender")).then(|| "Blender is not installed (apt-get install -y blender)".to_string());
    (!skip(Requirement::Blender, missing)).then_some("blender")
}

/// Whether the browser tests can run (node, Chromium, and tests/e2e's playwright-core, which
/// drives it); `false` means skip, and only where the browser is not required.
pub fn browser() -> bool {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let missing = if !runs("node") {
        Some("node is not installed (apt-get install nodejs npm)".to_string())
    } else if !Path::new("/usr/bin/chromium").exists() {
        Some("/usr/bin/chromium is missing (apt-get install chromium)".to_string())
    } else if !workspace.join("tests/e2e/node_modules/playwright-core").exists() {
        Some("tests/e2e/node_modules is missing (npm ci --prefix tests/e2e)".to_string())
    } else {
        None
    };
    !skip(Requirement::Browser, missing)
}

/// The Python interpreter with MediaPipe Pose (`$POINTLIGHT_PYTHON`, else `python3`), or `None`
/// when a test may skip.
pub fn detector_python() -> Option<PathBuf> {
    let python = std::env::var_os("POINTLIGHT_PYTHON").map_or_else(|| PathBuf::from("python3"), PathBuf::from);
    let has = Command::new(&python)
        .args(["-c", "import cv2, mediapipe"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    let missing = (!has)
        .then(|| format!("{} cannot import mediapipe (python3 -m pip install mediapipe==0.10.21)", python.display()));
    (!skip(Requirement::Detector, missing)).then_some(python)
}

fn runs(program: &str) -> bool {
    Command::new(program).arg("--version").output().map(|o| o.status.success()).unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_present_requirement_is_never_skipped() {
        assert!(!skip(Requirement::Data, None));
    }

    #[test]
    fn each_requirement_has_its_own_switch() {
        let all = [Requirement::Data, Requirement::Blender, Requirement::Browser, Requirement::Detector];
        let switches = all.map(Requirement::switch);
        assert_eq!(
            switches,
            [
                "POINTLIGHT_REQUIRE_DATA",
                "POINTLIGHT_REQUIRE_BLENDER",
                "POINTLIGHT_REQUIRE_BROWSER",
                "POINTLIGHT_REQUIRE_DETECTOR"
            ]
        );
    }

    /// The only test here that touches the environment, and only the Blender switch.
    #[test]
    fn a_missing_requirement_skips_locally_and_fails_when_required() {
        let missing = || Some("it is missing".to_string());
        std::env::remove_var("POINTLIGHT_REQUIRE_BLENDER");
        assert!(skip(Requirement::Blender, missing()));
        std::env::set_var("POINTLIGHT_REQUIRE_BLENDER", "1");
        let failure = std::panic::catch_unwind(|| skip(Requirement::Blender, missing())).unwrap_err();
        let message = failure.downcast_ref::<String>().unwrap();
        assert_eq!(message, "POINTLIGHT_REQUIRE_BLENDER=1 but it is missing");
    }
}
