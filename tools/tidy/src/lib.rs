//! No code: the workspace's checks are this package's tests (`tests/tidy.rs`), which read the
//! sources, the manifests and `cargo metadata`.
