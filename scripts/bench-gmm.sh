#!/usr/bin/env bash
# EM benchmark: ours (train-prior gmm) against scikit-learn and linfa-clustering on the same
# deterministic synthetic data (100,000 × 12, 50 components), our scale run (4,000,000 × 12) with
# peak memory, faer's matmul rate and the batch scorer. Prints a markdown table.
#
# usage: scripts/bench-gmm.sh [--skip-slow]   (--skip-slow: no linfa, whose fit takes minutes)
# The machine may be shared: wall and CPU seconds are both reported (CPU from /usr/bin/time).
set -euo pipefail
cd "$(dirname "$0")/.."
skip_slow=0
[[ "${1:-}" == "--skip-slow" ]] && skip_slow=1
K=50 SEED=0 TOL=1e-4 LARGE_ITERS=5
data=bench-data out=bench-data/results
mkdir -p "$out"

cargo build --release -q -p pointlight-cli --bin train-prior
cargo build --release -q -p pointlight-gmm --examples
bin=target/release
[[ -f $data/gmm-100k.csv ]] || $bin/examples/synthetic 100000 1 $data/gmm-100k.csv
[[ -f $data/gmm-4m.csv ]] || $bin/examples/synthetic 4000000 2 $data/gmm-4m.csv
if [[ ! -x .venv/bin/python ]] || ! .venv/bin/python -c "import sklearn, threadpoolctl" 2>/dev/null; then
    python3 -m venv .venv && .venv/bin/pip install -q scikit-learn numpy threadpoolctl
fi

# timed NAME CMD...: runs CMD under /usr/bin/time -v, stdout to $out/NAME.json, time report to $out/NAME.time
timed() {
    local name=$1; shift
    /usr/bin/time -v -o "$out/$name.time" "$@" > "$out/$name.json"
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
timed ours-100k $bin/train-prior gmm --input $data/gmm-100k.csv --components $K --seed $SEED --tol $TOL --json
# EM finds a local optimum that depends on the seed: other seeds, and three restarts, for the likelihood rows.
for s in 1 2; do
    timed ours-100k-seed$s $bin/train-prior gmm --input $data/gmm-100k.csv --components $K --seed $s --tol $TOL --json
done
timed ours-100k-ninit3 $bin/train-prior gmm --input $data/gmm-100k.csv --components $K --seed $SEED --tol $TOL --n-init 3 --json
# scikit-learn's tol is absolute on the mean log-likelihood: ours is relative, so convert with our result.
TOL_ABS=$(.venv/bin/python -c "import json; print($TOL * abs(json.load(open('$out/ours-100k.json'))['mean_log_likelihood']))")
timed sklearn-100k env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv/bin/python scripts/gmm_reference.py $data/gmm-100k.csv $K "$TOL_ABS" 200 $SEED
if [[ $skip_slow == 0 ]]; then
    timed linfa-100k $bin/examples/linfa_reference $data/gmm-100k.csv $K "$TOL_ABS" 200
else
    rm -f $out/linfa-100k.json $out/linfa-100k.time
fi
timed ours-4m $bin/train-prior gmm --input $data/gmm-4m.csv --components $K --seed $SEED --tol 0 --max-iter $LARGE_ITERS --kmeans-iter 0 --json
cargo bench -q -p pointlight-gmm --bench gmm -- 100000 2>/dev/null | grep '^|' > "$out/micro.md"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
.venv/bin/python scripts/gmm_bench_table.py "$out"
