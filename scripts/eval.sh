#!/usr/bin/env bash
# Held-out evaluation (leave subject 002 out): exports synthetic 2D–3D pairs, checks and trains the
# learned baselines (scripts/mlp_baseline.py, numpy, in .venv-eval), then tunes on the training subjects (each held out in turn), evaluates
# on 002 and prints the markdown report, also written to docs/eval.md.
#   bash scripts/eval.sh           full run (a few minutes on 2 cores)
#   bash scripts/eval.sh --quick   smoke test: few clips, small prior, small short MLP training;
#                                  the report goes to target/eval-quick/eval.md, docs/ is untouched
# MOCAP (default ../shared/data) is the shared mocap folder; EVAL, a prebuilt eval binary to use
# instead of building one.
set -euo pipefail
cd "$(dirname "$0")/.."

MOCAP=${MOCAP:-../shared/data}
# The files that make the prior's default bone lengths, as `make train-prior` uses them (the
# Makefile's LENGTHS_FROM; `make eval` passes it).
LENGTHS_FROM=${LENGTHS_FROM:-$(make -s print-lengths-from)}
read -ra GLOBS <<< "$LENGTHS_FROM"
LENGTHS=()
for glob in "${GLOBS[@]}"; do LENGTHS+=(--lengths-from "$glob"); done
QUICK=()
OUT_DIR=target/eval
REPORT=docs/eval.md
MLP_ARGS=()
if [[ "${1:-}" == "--quick" ]]; then
    QUICK=(--quick)
    OUT_DIR=target/eval-quick
    REPORT=$OUT_DIR/eval.md
    MLP_ARGS=(--epochs 2 --width 128)
fi
if [[ ! -d "$MOCAP" ]]; then
    echo "eval.sh: no mocap folder at $MOCAP (set MOCAP=...)" >&2
    exit 2
fi

if [[ -z "${EVAL:-}" ]]; then
    cargo build --release -p pointlight-eval --bin eval
    EVAL=target/release/eval
fi
mkdir -p "$OUT_DIR"

# The learned baseline: skipped (with a note in the report) when numpy cannot be installed.
VENV=.venv-eval
MLP_DIR_ARGS=()
if [[ ! -x "$VENV/bin/python" ]]; then
    python3 -m venv "$VENV" && "$VENV/bin/pip" install -q -r scripts/requirements-eval.txt || rm -rf "$VENV"
fi
if [[ -x "$VENV/bin/python" ]]; then
    # One BLAS thread: faster than several on a shared 2-core machine, and the same sums every run.
    export OPENBLAS_NUM_THREADS=1
    "$VENV/bin/python" -m unittest discover -s scripts -p test_mlp_baseline.py
    "$EVAL" export --mocap "$MOCAP" "${QUICK[@]}" --out "$OUT_DIR"
    "$VENV/bin/python" scripts/mlp_baseline.py "$OUT_DIR" "${MLP_ARGS[@]}"
    MLP_DIR_ARGS=(--mlp-dir "$OUT_DIR")
else
    echo "eval.sh: no Python environment with numpy: the learned baseline is skipped" >&2
fi

mkdir -p "$(dirname "$REPORT")"
"$EVAL" run --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" "${MLP_DIR_ARGS[@]}" --output "$REPORT"
"$EVAL" missing --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-missing.md"
"$EVAL" detector --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-detector.md"
"$EVAL" lengths --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-lengths.md"
"$EVAL" signs --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-signs.md"
"$EVAL" unlike --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-unlike.md"
"$EVAL" motion --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-motion.md"
"$EVAL" studios --mocap "$MOCAP" "${QUICK[@]}" "${LENGTHS[@]}" --output "$(dirname "$REPORT")/eval-studios.md"
echo "eval.sh: report written to $REPORT" >&2
