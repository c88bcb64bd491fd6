#!/usr/bin/env bash
# Held-out evidence for the pose prior: train without one subject (002, the project's test
# subject), score that subject, for K in {10, 25, 50, 100} with and without mirroring.
# Writes the table to $TABLE (default models/heldout-k.json) and prints it.
# `make train-prior` then copies it into the model card with --evidence.
set -euo pipefail
cd "$(dirname "$0")/.."
MOCAP=${MOCAP:-../shared/data}
TABLE=${TABLE:-models/heldout-k.json}
SUBJECT=${SUBJECT:-002}
KS=${KS:-10 25 50 100}
# Covariance regularisation values to sweep ("default": the default of train-prior fit).
REGS=${REGS:-3e-3 1e-2}
if [ ! -d "$MOCAP" ]; then
    echo "heldout-k: mocap folder $MOCAP not found (set MOCAP)" >&2
    exit 2
fi
if [ -z "${TRAIN_PRIOR:-}" ]; then
    cargo build --release -p pointlight-cli --bin train-prior
    TRAIN_PRIOR=target/release/train-prior
fi
read -ra GLOBS <<< "${LENGTHS_FROM:-$(make -s print-lengths-from)}"
LENGTHS=()
for glob in "${GLOBS[@]}"; do LENGTHS+=(--lengths-from "$glob"); done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for reg in ${REGS:-default}; do
    reg_flag=()
    [ "$reg" = default ] || reg_flag=(--reg-covar "$reg")
    for mirror in "" "--no-mirror"; do
        for k in $KS; do
            echo "K=$k ${mirror:-(mirrored)} reg_covar=$reg ..." >&2
            "$TRAIN_PRIOR" fit "$MOCAP" --frame-rates models/frame-rates.txt "${LENGTHS[@]}" --output "$tmp/model.bin" --components "$k" $mirror "${reg_flag[@]}" \
                --exclude-subject "$SUBJECT" --record-heldout "$tmp/table.json" --quiet
        done
    done
done
# Replace the table only once every run succeeded.
cp "$tmp/table.json" "$TABLE.tmp"
mv "$TABLE.tmp" "$TABLE"
if command -v jq >/dev/null; then
    jq -r '"| K | mirror | reg_covar | held-out upper | lower | coupling | total | train total | s |",
           "|---|---|---|---|---|---|---|---|---|",
           (.rows[] | "| \(.components) | \(.mirror) | \(.reg_covar) | \(.held_out.upper*1000|round/1000) | \(.held_out.lower*1000|round/1000) | \(.held_out.coupling*1000|round/1000) | \(.held_out.total*1000|round/1000) | \(.train.total*1000|round/1000) | \(.seconds) |")' "$TABLE"
else
    cat "$TABLE"
fi
