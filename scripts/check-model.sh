#!/usr/bin/env bash
# The committed model is consistent with this build: it loads, its checksum holds, its feature
# fingerprint and byte layout match the current code, and its card matches it. Where the mocap
# folder exists, the training-data digest must match and retraining with the card's parameters
# must reproduce the model bit for bit.
set -euo pipefail
cd "$(dirname "$0")/.."
MODEL=${MODEL:-models/prior-v1.bin}
MOCAP=${MOCAP:-../shared/data}
cargo build --release -p pointlight-cli --bin train-prior
if [ -d "$MOCAP" ]; then
    target/release/train-prior check-model "$MODEL" --mocap "$MOCAP"
else
    echo "check-model: $MOCAP not found: skipping the data digest and retraining checks"
    target/release/train-prior check-model "$MODEL"
fi
