#!/usr/bin/env bash
# The committed model is consistent with this build: it loads, its checksum holds, its feature
# fingerprint and byte layout match the current code, and its card matches it. Where the mocap
# folder exists, the training-data digest and the extracted poses must match, and retraining
# with the recorded parameters must reproduce the model bit for bit.
# Uses the dev build that `cargo test --workspace` already made (dependencies are optimised
# there, and the EM gives the same bits as in a release build).
set -euo pipefail
cd "$(dirname "$0")/.."
MODEL=${MODEL:-models/prior-v1.bin}
MOCAP=${MOCAP:-../shared/data}
run() { cargo run -q -p pointlight-cli --bin train-prior -- "$@"; }
if [ -d "$MOCAP" ]; then
    run check-model "$MODEL" --mocap "$MOCAP"
elif [ "${POINTLIGHT_REQUIRE_DATA:-}" = 1 ]; then
    echo "check-model: $MOCAP not found, and POINTLIGHT_REQUIRE_DATA=1 (CI) requires it" >&2
    exit 1
else
    echo "check-model: $MOCAP not found: skipping the data digest and retraining checks"
    run check-model "$MODEL"
fi
