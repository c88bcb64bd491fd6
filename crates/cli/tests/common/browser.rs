//! The workspace root, where the browser tests' scripts (tests/e2e) live; whether they can run
//! is `pointlight_testkit::browser`.

pub const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
