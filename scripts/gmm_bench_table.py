"""Formats bench-gmm.sh's results (JSON outputs and /usr/bin/time -v reports) as a markdown table."""
import json
import os
import re
import sys


def load(out, name):
    path = os.path.join(out, name + ".json")
    if not os.path.exists(path):
        return None, None
    result = json.load(open(path))
    text = open(os.path.join(out, name + ".time")).read()
    field = lambda label: float(re.search(re.escape(label) + r":\s*([\d.]+)", text).group(1))
    timing = {
        "cpu": field("User time (seconds)") + field("System time (seconds)"),
        "rss_mb": field("Maximum resident set size (kbytes)") / 1024,
    }
    return result, timing


def main():
    out = sys.argv[1]
    ours, ours_t = load(out, "ours-100k")
    skl, skl_t = load(out, "sklearn-100k")
    lin, lin_t = load(out, "linfa-100k")
    big, big_t = load(out, "ours-4m")
    data_mb = big["samples"] * big["dim"] * 8 / 2**20
    rel = lambda r: 100 * (skl['mean_log_likelihood'] - r['mean_log_likelihood']) / abs(skl['mean_log_likelihood'])
    goals = [
        ("100k: per EM iteration, faster than scikit-learn", "≥ 10×", skl["seconds_per_iteration"] / ours["seconds_per_iteration"], lambda v: v >= 10, "{:.0f}×"),
        ("100k: end to end, faster than scikit-learn", "≥ 20×", skl["seconds"] / ours["seconds"], lambda v: v >= 20, "{:.0f}×"),
        ("100k: end to end, faster than linfa-clustering", "≥ 50×", lin["seconds"] / ours["seconds"] if lin else None, lambda v: v >= 50, "{:.0f}×"),
        ("100k: final mean log-likelihood worse than scikit-learn's by", "≤ 0.1 %", rel(ours), lambda v: v <= 0.1, "{:.3f} %"),
        ("4M: EM iteration, wall", "≤ 2 s", big["seconds_per_iteration"], lambda v: v <= 2, "{:.2f} s"),
        ("4M: peak RSS above the data", "< 200 MB", big_t["rss_mb"] - data_mb, lambda v: v < 200, "{:.0f} MB"),
    ]
    print("| goal | target | measured | met |")
    print("| --- | --- | --- | --- |")
    for name, target, value, ok, fmt in goals:
        if value is None:
            print(f"| {name} | {target} | not run (--skip-slow) | |")
        else:
            print(f"| {name} | {target} | {fmt.format(value)} | {'yes' if ok(value) else 'NO'} |")
    print()
    print("| 100,000 × 12, K = 50 | ours | scikit-learn | linfa-clustering |")
    print("| --- | --- | --- | --- |")
    dash = "not run (--skip-slow)"
    print(f"| fit, wall s (init included) | {ours['seconds']:.2f} | {skl['seconds']:.2f} | {lin['seconds']:.1f} |" if lin else
          f"| fit, wall s (init included) | {ours['seconds']:.2f} | {skl['seconds']:.2f} | {dash} |")
    print(f"| of which init, wall s | {ours['init_seconds']:.2f} | | |")
    print(f"| speed-up end to end (wall) | 1 | {skl['seconds'] / ours['seconds']:.1f}× slower | "
          + (f"{lin['seconds'] / ours['seconds']:.0f}× slower |" if lin else f"{dash} |"))
    print(f"| EM iteration, wall ms | {1e3 * ours['seconds_per_iteration']:.1f} | {1e3 * skl['seconds_per_iteration']:.1f} | |")
    print(f"| speed-up per iteration (wall) | 1 | {skl['seconds_per_iteration'] / ours['seconds_per_iteration']:.1f}× slower | |")
    print(f"| EM iteration, CPU ms (sklearn: all threads) | | {1e3 * skl['cpu_seconds_per_iteration']:.1f} | |")
    print(f"| process CPU s (read + fit) | {ours_t['cpu']:.1f} | {skl_t['cpu']:.1f} | " + (f"{lin_t['cpu']:.1f} |" if lin else "|"))
    print(f"| iterations (converged) | {ours['iterations']} ({ours['converged']}) | {skl['iterations']} ({skl['converged']}) | |")
    ll = lambda r: f"{r['mean_log_likelihood']:.5f}"
    print(f"| final mean log-likelihood | {ll(ours)} | {ll(skl)} | " + (f"{ll(lin)} |" if lin else "|"))
    print(f"| ours worse than scikit-learn by (negative: better) | {rel(ours):.3f}% | | |")
    seeds = [load(out, f"ours-100k-seed{s}")[0] for s in (1, 2)]
    print("| ours, seeds 1 and 2: mean log-likelihood (worse by) | "
          + ", ".join(f"{ll(r)} ({rel(r):.2f}%)" for r in seeds) + " | | |")
    three, _ = load(out, "ours-100k-ninit3")
    print(f"| ours, n_init 3: fit wall s, mean log-likelihood (worse by) | {three['seconds']:.2f}, {ll(three)} ({rel(three):.3f}%) | | |")
    print()
    print(f"| 4,000,000 × 12, K = 50, {big['threads']} threads | value |")
    print("| --- | --- |")
    print(f"| EM iteration, wall s | {big['seconds_per_iteration']:.2f} |")
    print(f"| CSV read, wall s | {big['read_seconds']:.1f} |")
    print(f"| peak RSS | {big_t['rss_mb']:.0f} MB (data {data_mb:.0f} MB, limit data + 200 = {data_mb + 200:.0f} MB) |")
    print()
    print(open(os.path.join(out, "micro.md")).read().rstrip())
    print()
    print("BLAS used by numpy:", skl.get("blas"))


if __name__ == "__main__":
    main()
