//! Whether the browser tests can run (node, Chromium, tests/e2e's playwright-core), shared by
//! the annotate and analyze tests.

use std::path::Path;
use std::process::Command;

pub const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// Why the browser test cannot run here, if it cannot.
fn browser_missing() -> Option<String> {
    if !Command::new("node").arg("--version").output().is_ok_and(|o| o.status.success()) {
        return Some("node is not installed (apt-get install nodejs npm)".into());
    }
    if !Path::new("/usr/bin/chromium").exists() {
        return Some("/usr/bin/chromium is missing (apt-get install chromium)".into());
    }
    if !Path::new(WORKSPACE).join("tests/e2e/node_modules/playwright-core").exists() {
        return Some("tests/e2e/node_modules is missing (npm ci --prefix tests/e2e)".into());
    }
    None
}

/// Whether to skip the browser tests: yes with a printed reason, or a failure when
/// POINTLIGHT_REQUIRE_BROWSER=1 (CI with Chromium and the driver installed).
pub fn skip_without_browser() -> bool {
    let Some(reason) = browser_missing() else { return false };
    assert!(
        std::env::var("POINTLIGHT_REQUIRE_BROWSER").as_deref() != Ok("1"),
        "POINTLIGHT_REQUIRE_BROWSER=1 but {reason}"
    );
    eprintln!("SKIPPED: {reason}");
    true
}
