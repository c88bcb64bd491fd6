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
# The annotate page's POST bodies (first byte: bit 0 set for /api/media, bit 1 set for the video's
# session) and session sidecars (first byte even: the image folder; `@SOURCE@` is its path).
mkdir -p corpus/annotate_post corpus/annotate_session
joints='[[10, 20], {"copied": [30.5, 40]}, "hidden", "pending", [1, 2], [3, 4], [5, 6], [7, 8], [9, 10], [11, 12], [13, 14], [15, 16]]'
clicked='[[10, 20], [30, 40], [50, 60], [70, 80], [90, 100], [110, 120], [130, 140], [150, 160], [170, 180], [190, 200], [210, 220], [230, 240]]'
printf '\001{"image_size": [640, 480], "frame_count": 100}' > corpus/annotate_post/media
printf '\003{"image_size": [1920, 1080], "frame_count": 250}' > corpus/annotate_post/media-video
printf '\000{"frame": 2, "joints": %s}' "$joints" > corpus/annotate_post/frame
printf '\002{"frame": 99, "joints": %s}' "$clicked" > corpus/annotate_post/frame-video
printf '\000{"version": 1, "source": "@SOURCE@", "every": 2, "fps": 10.0, "image_size": [640, 480], "frame_count": 4, "joints": ["left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"], "frames": [{"frame": 0, "joints": %s}, {"frame": 2, "joints": %s}]}\n' "$clicked" "$joints" > corpus/annotate_session/images
