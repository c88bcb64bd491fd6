"""scikit-learn's GaussianMixture(covariance_type="full") on a CSV of vectors, for bench-gmm.sh.

usage: gmm_reference.py IN.csv K TOL_ABS MAX_ITER SEED
Prints one JSON line: end-to-end fit (k-means init, as scikit-learn's default) wall and CPU
seconds, iterations, convergence, the fitted model's mean log-likelihood, and the seconds per EM
iteration measured as the difference of two fits started from that model (10 and 2 iterations,
tol 0, no k-means), so the init and scikit-learn's final E-step cancel out.
"""
import json
import sys
import time

import numpy as np
from sklearn.mixture import GaussianMixture
from threadpoolctl import threadpool_info


def timed(model, x):
    wall, cpu = time.perf_counter(), time.process_time()
    model.fit(x)
    return time.perf_counter() - wall, time.process_time() - cpu


def main():
    path, k, tol, max_iter, seed = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
    x = np.loadtxt(path, delimiter=",", ndmin=2)
    gm = GaussianMixture(n_components=k, covariance_type="full", tol=tol, max_iter=max_iter, reg_covar=1e-6, random_state=seed)
    wall, cpu = timed(gm, x)
    result = {
        "seconds": wall,
        "cpu_seconds": cpu,
        "iterations": int(gm.n_iter_),
        "converged": bool(gm.converged_),
        "mean_log_likelihood": float(gm.score(x)),
        "blas": [{"api": p.get("internal_api"), "arch": p.get("architecture"), "threads": p.get("num_threads")} for p in threadpool_info()],
    }
    per = []
    for iters in (10, 2):
        warm = GaussianMixture(
            n_components=k, covariance_type="full", tol=0.0, max_iter=iters, reg_covar=1e-6, random_state=seed,
            init_params="random_from_data", weights_init=gm.weights_, means_init=gm.means_, precisions_init=gm.precisions_,
        )
        per.append(timed(warm, x))
    result["seconds_per_iteration"] = (per[0][0] - per[1][0]) / 8
    result["cpu_seconds_per_iteration"] = (per[0][1] - per[1][1]) / 8
    print(json.dumps(result))


if __name__ == "__main__":
    main()
