#!/usr/bin/env bash
# Every benchmark of the workspace, in one run, so that the medians and ratios it prints are comparable.
# Usage: scripts/bench.sh [--quick]   (--quick skips the slowest reference implementations)
set -euo pipefail
cd "$(dirname "$0")/.."
echo "## Mocap extraction"
cargo bench -p pointlight-mocap --bench extract -- --noplot
echo
echo "## Training on the whole mocap folder"
# Wall time and peak memory of extraction alone and of the whole fit (extraction, features, EM,
# model file), median of 3 runs each; the fit is what `make train-prior` runs.
MOCAP=${MOCAP:-../shared/data}
if [[ -d "$MOCAP" ]]; then
    cargo build --release -q -p pointlight-cli --bin train-prior
    work=$(mktemp -d)
    trap 'rm -rf "$work"' EXIT
    for run in 1 2 3; do
        rm -rf "$work/poses"
        /usr/bin/time -v -o "$work/extract-$run.time" target/release/train-prior extract "$MOCAP" -o "$work/poses" \
            --frame-rates models/frame-rates.txt -q
        /usr/bin/time -v -o "$work/fit-$run.time" target/release/train-prior fit "$MOCAP" \
            --frame-rates models/frame-rates.txt --output "$work/model.bin" --quiet
    done
    python3 - "$work" "$(find "$MOCAP" -name '*.bvh' -o -name '*.amc' | wc -l)" <<'PY'
import glob, re, statistics, sys
work, files = sys.argv[1], sys.argv[2]
def parse(path):
    text = open(path).read()
    h, m, s = (["0"] + re.search(r"Elapsed \(wall clock\) time.*: (\S+)", text).group(1).split(":"))[-3:]
    wall = float(h) * 3600 + float(m) * 60 + float(s)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1))
    return wall, rss
print(f"\n| train-prior ({files} motion files) | median wall | peak RSS |\n| --- | ---: | ---: |")
for name in ["extract", "fit"]:
    runs = [parse(p) for p in sorted(glob.glob(f"{work}/{name}-*.time"))]
    wall = statistics.median(r[0] for r in runs)
    print(f"| {name} | {wall:.2f} s | {max(r[1] for r in runs) / 1024:.0f} MiB |")
PY
else
    echo "$MOCAP is absent: no training rows"
fi
echo
echo "## EM engine"
# bench-gmm.sh calls its skip flag --skip-slow.
if [[ "${1:-}" == "--quick" ]]; then bash scripts/bench-gmm.sh --skip-slow; else bash scripts/bench-gmm.sh; fi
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
