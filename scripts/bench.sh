#!/usr/bin/env bash
# Every benchmark of the workspace, in one run, so that the medians and ratios it prints are comparable.
# Usage: scripts/bench.sh [--quick]   (--quick skips the slowest reference implementations)
set -euo pipefail
cd "$(dirname "$0")/.."
echo "## Mocap extraction"
cargo bench -p pointlight-mocap --bench extract -- --noplot
echo
echo "## EM engine"
bash scripts/bench-gmm.sh "$@"
echo
echo "## Reconstruction"
cargo bench -p pointlight-lift --bench lift -- --noplot
