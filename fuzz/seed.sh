#!/usr/bin/env bash
# Seeds fuzz/corpus/<target>/ from the committed fixtures (and from the shared
# mocap folder when it is there, trimmed so the fuzzer stays fast).
set -euo pipefail
cd "$(dirname "$0")"
# The corpora of the last recorded runs, minimised (`cargo fuzz cmin`), first.
tar -xzf corpus.tar.gz
root=..
shared=../../shared/data/asf-amc
mkdir -p corpus/bvh corpus/asf_amc
cp "$root"/tests/fixtures/bvh/*.bvh corpus/bvh/
# One ASF + NUL + AMC input per pair; the shared AMC files are cut to their first frames.
pair() { { cat "$1"; printf '\0'; head -n "$3" "$2"; } > "corpus/asf_amc/$4"; }
pair "$root"/tests/fixtures/asf-amc/bent-elbow.asf "$root"/tests/fixtures/asf-amc/bent-elbow.amc 1000 bent-elbow
if [ -d "$shared" ]; then
    pair "$shared"/cmu-vicon-walk/walk.asf "$shared"/cmu-vicon-walk/walk_01.amc 70 cmu-vicon-walk
    pair "$shared"/endorphin-walk/skeleton.asf "$shared"/endorphin-walk/walking.amc 60 endorphin-walk
fi
# The JSON readers and the importers: the committed fixtures (the importers' files as they are,
# a single OpenPose frame file per input); the model file: the released model.
mkdir -p corpus/pose2d corpus/pose3d corpus/import_openpose corpus/import_coco corpus/import_mediapipe corpus/model
cp "$root"/tests/fixtures/pose2d/*.json corpus/pose2d/
cp "$root"/tests/fixtures/pose3d/*.json corpus/pose3d/
cp "$root"/tests/fixtures/import/openpose-*/*.json corpus/import_openpose/
cp "$root"/tests/fixtures/import/coco-*.json corpus/import_coco/
cp "$root"/tests/fixtures/import/mediapipe* corpus/import_mediapipe/
# The released model's payload: its bytes between the 20-byte header and the 32-byte checksum.
size=$(stat -c %s "$root"/models/prior-v1.bin)
tail -c +21 "$root"/models/prior-v1.bin | head -c $((size - 20 - 32)) > corpus/model/released-payload
# The frame-rate rules, a joint map and a CSV of vectors.
mkdir -p corpus/frame_rates corpus/joint_map corpus/gmm_csv
cp "$root"/models/frame-rates.txt corpus/frame_rates/
printf '{"left_shoulder": "upper_arm.L", "right_shoulder": "upper_arm.R", "left_elbow": "forearm.L", "right_elbow": "forearm.R", "left_wrist": "forearm.L/End Site", "right_wrist": "forearm.R/End Site", "left_hip": "thigh.L", "right_hip": "thigh.R", "left_knee": "shin.L", "right_knee": "shin.R", "left_ankle": "foot.L", "right_ankle": "foot.R"}\n' > corpus/joint_map/reactidle.json
printf '0.1,0.2,0.3\n-1,2.5e-3,4\n\n7,8,9\n' > corpus/gmm_csv/three.csv
