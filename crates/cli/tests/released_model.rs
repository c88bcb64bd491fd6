//! The committed model against this build, as `make check-model` checks it: it loads, its
//! checksum, fingerprint, layout and card hold, and with the shared mocap, the training data's
//! digest matches and retraining reproduces it bit for bit. Run here, the check uses the binary
//! the test build already made instead of building the workspace a second time.

use std::process::Command;

#[test]
fn the_released_model_matches_this_build_and_its_training_data() {
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/prior-v1.bin");
    let mut check = Command::new(env!("CARGO_BIN_EXE_train-prior"));
    check.args(["check-model", model]);
    if let Some(mocap) = pointlight_testkit::shared_data() {
        check.arg("--mocap").arg(mocap);
    }
    let run = check.output().unwrap();
    let printed = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert!(run.status.success(), "{printed}");
    println!("{printed}");
}
