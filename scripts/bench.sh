#!/usr/bin/env bash
# Every benchmark of the workspace, in one run, so that the medians and ratios it prints are comparable.
# Usage: scripts/bench.sh [--quick]   (--quick skips the slowest reference implementations and runs
# the long clips once)
set -euo pipefail
cd "$(dirname "$0")/.."
quick=${1:-}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
# A table of the median wall time and the peak RSS of each run in DIR/NAME-*.time (/usr/bin/time -v).
# Usage: time_table TITLE DIR NAME... (a NAME may carry its goal after a colon: "analyze:< 5 s")
time_table() {
    python3 - "$@" <<'PY'
import glob, re, statistics, sys
title, work, names = sys.argv[1], sys.argv[2], sys.argv[3:]
def parse(path):
    text = open(path).read()
    h, m, s = (["0"] + re.search(r"Elapsed \(wall clock\) time.*: (\S+)", text).group(1).split(":"))[-3:]
    wall = float(h) * 3600 + float(m) * 60 + float(s)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1))
    return wall, rss
goals = any(":" in n for n in names)
print(f"\n| {title} | median wall | peak RSS |" + (" goal |" if goals else "") + "\n| --- | ---: | ---: |" + (" --- |" if goals else ""))
for entry in names:
    name, _, goal = entry.partition(":")
    runs = [parse(p) for p in sorted(glob.glob(f"{work}/{name}-*.time"))]
    wall = statistics.median(r[0] for r in runs)
    row = f"| {name} | {wall:.2f} s | {max(r[1] for r in runs) / 1024:.0f} MiB |"
    print(row + (f" {goal} |" if goals else ""))
PY
}
echo "## Mocap extraction"
cargo bench -p pointlight-mocap --bench extract -- --noplot
echo
echo "## Training on the whole mocap folder"
# Wall time and peak memory of extraction alone and of the whole fit (extraction, features, EM,
# model file), median of 3 runs each; the fit is what `make train-prior` runs.
MOCAP=${MOCAP:-../shared/data}
if [[ -d "$MOCAP" ]]; then
    cargo build --release -q -p pointlight-cli --bin train-prior
    work="$scratch/train"
    mkdir "$work"
    for run in 1 2 3; do
        rm -rf "$work/poses"
        /usr/bin/time -v -o "$work/extract-$run.time" target/release/train-prior extract "$MOCAP" -o "$work/poses" \
            --frame-rates models/frame-rates.txt -q
        /usr/bin/time -v -o "$work/fit-$run.time" target/release/train-prior fit "$MOCAP" \
            --frame-rates models/frame-rates.txt --output "$work/model.bin" --quiet
    done
    time_table "train-prior ($(find "$MOCAP" -name '*.bvh' -o -name '*.amc' | wc -l) motion files)" "$work" extract fit
else
    echo "$MOCAP is absent: no training rows"
fi
echo
echo "## EM engine"
# bench-gmm.sh calls its skip flag --skip-slow.
if [[ "$quick" == "--quick" ]]; then bash scripts/bench-gmm.sh --skip-slow; else bash scripts/bench-gmm.sh; fi
echo
echo "## Reconstruction"
marker=$(mktemp)
cargo bench -p pointlight-lift --bench lift -- --noplot
# Criterion's console lines give a confidence interval of the mean: the medians, as a table, of
# the benchmarks this run measured (estimates newer than the marker).
python3 - "$marker" <<'PY'
import glob, json, os, sys
since = os.path.getmtime(sys.argv[1])
print("\n| benchmark | median |\n| --- | ---: |")
for path in sorted(glob.glob("target/criterion/*/*/new/estimates.json")):
    if os.path.getmtime(path) < since:
        continue
    title = json.load(open(os.path.join(os.path.dirname(path), "benchmark.json")))["title"]
    ns = json.load(open(path))["median"]["point_estimate"]
    value = f"{ns / 1e6:.2f} ms" if ns >= 1e6 else f"{ns / 1e3:.1f} µs"
    print(f"| {title} | {value} |")
PY
rm -f "$marker"
echo
echo "## Long clips"
# reconstruct and analyze on 100,000 frames (55 min at 30 fps: scripts/long-clip.py plays the
# shipped example's clicks back and forth), each timed by /usr/bin/time -v: 3 runs, 1 with --quick.
if [[ -x /usr/bin/time ]]; then
    cargo build --release -q -p pointlight-cli --bin reconstruct
    long="$scratch/long"
    mkdir "$long"
    python3 scripts/long-clip.py 100000 "$long/long.pose2d.json"
    runs=3
    [[ "$quick" == "--quick" ]] && runs=1
    for run in $(seq "$runs"); do
        /usr/bin/time -v -o "$long/reconstruct-$run.time" target/release/reconstruct "$long/long.pose2d.json" \
            -o "$long/long.pose3d.json"
        rm -rf "$long/report"
        /usr/bin/time -v -o "$long/analyze-$run.time" target/release/reconstruct analyze "$long/long.pose3d.json" \
            -o "$long/report" 2>/dev/null
    done
    time_table "100,000 frames" "$long" "reconstruct:< 1 GB" "analyze:< 5 s, < 600 MB"
else
    echo "/usr/bin/time is missing (apt-get install time): no long-clip rows"
fi
echo
echo "## Detection"
# `reconstruct detect` on a 300-frame 1280x720 video (scripts/detect-bench-video.py), 3 runs; the
# rate counts the whole run (Python's start and the model's load included). Goal: 10 frames/s.
python=${POINTLIGHT_PYTHON:-python3}
if [[ -x /usr/bin/time ]] && "$python" -c "import cv2, mediapipe" 2>/dev/null; then
    cargo build --release -q -p pointlight-cli --bin reconstruct
    detect="$scratch/detect"
    mkdir "$detect"
    "$python" scripts/detect-bench-video.py 300 "$detect/clip.mp4"
    for run in 1 2 3; do
        /usr/bin/time -v -o "$detect/detect-$run.time" target/release/reconstruct detect "$detect/clip.mp4" \
            -o "$detect/clicks.pose2d.json" --python "$python" --quiet
    done
    time_table "detect, 300 frames at 1280x720" "$detect" "detect:< 30 s (10 frames/s)"
    python3 - "$detect" <<'PY'
import glob, re, statistics, sys
walls = []
for path in glob.glob(f"{sys.argv[1]}/detect-*.time"):
    h, m, s = (["0"] + re.search(r"Elapsed \(wall clock\) time.*: (\S+)", open(path).read()).group(1).split(":"))[-3:]
    walls.append(float(h) * 3600 + float(m) * 60 + float(s))
print(f"\ndetection: {300 / statistics.median(walls):.1f} frames/s (median of {len(walls)} runs; goal 10)")
PY
else
    echo "no /usr/bin/time, or $python cannot import mediapipe (python3 -m pip install mediapipe==0.10.21): no detection rows"
fi
echo
echo "## Reader memory"
# Peak RSS of each reader of outside input on about 64 MiB of valid input (16 with --quick), against
# the goal peak ≤ 4 × input + 64 MiB (scripts/reader-memory.py).
if [[ -x /usr/bin/time ]]; then
    cargo build --release -q -p pointlight-cli --example read_input
    mkdir "$scratch/readers"
    size=64
    [[ "$quick" == "--quick" ]] && size=16
    python3 scripts/reader-memory.py target/release/examples/read_input "$scratch/readers" "$size"
else
    echo "/usr/bin/time is missing (apt-get install time): no reader-memory rows"
fi
