#!/usr/bin/env bash
# Seeds fuzz/corpus/<target>/ from the committed fixtures (and from the shared
# mocap folder when it is there, trimmed so the fuzzer stays fast).
set -euo pipefail
cd "$(dirname "$0")"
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
