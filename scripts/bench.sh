#!/usr/bin/env bash
# Every benchmark of the workspace, in one run, so that the medians and ratios it prints are comparable.
# Usage: scripts/bench.sh [--quick]   (--quick skips the slowest reference implementations)
set -euo pipefail
cd "$(dirname "$0")/.."
echo "## Mocap extraction"
cargo bench -p pointlight-mocap --bench extract -- --noplot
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
