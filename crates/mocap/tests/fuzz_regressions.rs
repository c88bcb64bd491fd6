//! Inputs found by the fuzz targets (`fuzz/`), kept in `tests/fixtures/fuzz-regressions/`.
//!
//! The BVH ones make bvh_anim 0.4.0 itself fail when fed directly: a forged
//! `CHANNELS` count makes it allocate 1 TiB (an abort that `catch_unwind` cannot
//! stop), the others make it panic. `read_bvh` must turn each into an error.

use std::path::PathBuf;

use pointlight_mocap::bvh::read_bvh;

fn regression(name: &str) -> (String, PathBuf) {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/fuzz-regressions")).join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (String::from_utf8(bytes).expect("fuzz targets feed UTF-8 only"), path)
}

fn assert_rejected(name: &str) {
    let (text, path) = regression(name);
    let err = read_bvh(&text, &path).expect_err(name);
    assert_eq!(err.path, Some(path), "{err}");
    println!("{name}: {err}");
}

#[test]
fn bvh_forged_channel_count_is_rejected_before_bvh_anim() {
    assert_rejected("bvh-channels-overflow.bvh");
}

#[test]
fn bvh_inputs_that_panic_inside_bvh_anim_are_errors() {
    for name in ["bvh-divide-by-zero.bvh", "bvh-root-without-name.bvh", "bvh-stray-end.bvh"] {
        assert_rejected(name);
    }
}
