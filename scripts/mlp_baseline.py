#!/usr/bin/env python3
"""Learned lifting baselines (Martinez et al. 2017) for the pointlight evaluation.

The network maps normalised 2D joints to root-relative 3D joints (camera frame, metres):
linear in -> 1024, batch norm, ReLU, dropout 0.5; two residual blocks, each two of (linear
1024 -> 1024, batch norm, ReLU, dropout 0.5); linear 1024 -> 36. Adam, lr 1e-3 decayed
exponentially, batch 256, no max-norm constraint (batch norm keeps the weights in range), float32.
Two variants share that trunk: `single` sees one frame; `temporal` sees 9 consecutive frames of
the same clip (the edges padded by repeating the first or last frame) and predicts the centre one.

Augmentation: the exported training pairs are noise-free views of every training pose through
several random cameras; each epoch adds N(0, σ²) pixels to every coordinate, σ drawn from the
evaluation's levels (0, 2, 5 px): per frame for `single`, per clip for `temporal` (a clip is
clicked with one σ). A slice of the training clips (every tenth, both cameras) is held out for
validation; training stops when its MPJPE has not improved by 0.5 % for `--patience` epochs, and
the best epoch's weights are kept. Deterministic for a seed.

Input: the pairs files written by `eval export --out DIR` (train.csv and test-*.csv).
Output: DIR/pred-test-*.csv (single) and DIR/pred-temporal-test-*.csv, one row of 36 numbers per
test row, scored by `eval run --mlp-dir DIR`, and DIR/mlp-training.md (epochs, validation curve,
training time), which `eval run` quotes.

2D normalisation (per frame, so that image position and pixels-per-metre do not matter):
subtract the mid-hip click, flip v so that y is up, divide by the RMS distance of the joints
from the mid-hip.
"""
import argparse
import glob
import os
import sys
import time

import numpy as np

JOINTS = 12
LEFT_HIP, RIGHT_HIP = 6, 7
NAMES = ["left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
         "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"]
NOISE_PX = (0.0, 2.0, 5.0)
WINDOW = 9
BN_EPS = 1e-5
BN_MOMENTUM = 0.1


def load_pairs(path):
    """(clip labels, frame numbers, 2D [N, 24] pixels, 3D [N, 36] metres) of a pairs CSV; fails with the file and line."""
    labels, frames, values = [], [], []
    expected = 2 + 2 * JOINTS + 3 * JOINTS
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        if len(header) != expected:
            sys.exit(f"{path}:1: expected {expected} columns, got {len(header)}")
        for line_no, line in enumerate(f, start=2):
            cells = line.rstrip("\n").split(",")
            if len(cells) != expected:
                sys.exit(f"{path}:{line_no}: expected {expected} values, got {len(cells)}")
            try:
                frames.append(int(cells[1]))
                values.append([float(v) for v in cells[2:]])
            except ValueError as e:
                sys.exit(f"{path}:{line_no}: {e}")
            labels.append(cells[0])
    v = np.asarray(values, dtype=np.float64).reshape(-1, expected - 2)
    return labels, np.asarray(frames), v[:, : 2 * JOINTS], v[:, 2 * JOINTS :]


def segments(labels, frames):
    """Segment index of each row: a new segment (one clip through one camera) starts wherever the
    label changes or the frame number does not follow the previous row's."""
    seg = np.zeros(len(labels), dtype=np.int64)
    for i in range(1, len(labels)):
        new = labels[i] != labels[i - 1] or frames[i] != frames[i - 1] + 1
        seg[i] = seg[i - 1] + new
    return seg


def windows(seg, width):
    """[N, width] row indices of each row's window: its neighbours in its own segment, the segment's
    first or last row repeated past its ends."""
    n = len(seg)
    starts = np.searchsorted(seg, seg, side="left")
    ends = np.searchsorted(seg, seg, side="right") - 1
    offsets = np.arange(width) - width // 2
    idx = np.arange(n)[:, None] + offsets[None, :]
    return np.clip(idx, starts[:, None], ends[:, None])


def normalise_2d(uv):
    """Per-frame normalisation of [N, 24] pixel clicks (see the module docstring)."""
    p = uv.reshape(-1, JOINTS, 2).copy()
    p[:, :, 1] *= -1.0
    root = 0.5 * (p[:, LEFT_HIP] + p[:, RIGHT_HIP])
    p -= root[:, None, :]
    rms = np.sqrt((p ** 2).sum(axis=2).mean(axis=1))
    return (p / rms[:, None, None]).reshape(-1, 2 * JOINTS)


def root_relative(xyz):
    p = xyz.reshape(-1, JOINTS, 3)
    root = 0.5 * (p[:, LEFT_HIP] + p[:, RIGHT_HIP])
    return (p - root[:, None, :]).reshape(-1, 3 * JOINTS)


def mpjpe_mm(pred, truth):
    """Mean joint distance after moving both mid-hips to the origin, millimetres."""
    d = root_relative(pred).reshape(-1, JOINTS, 3) - root_relative(truth).reshape(-1, JOINTS, 3)
    return 1000.0 * float(np.sqrt((d ** 2).sum(axis=2)).mean())


class Mlp:
    """The network, its batch-norm statistics and Adam state; forward and backward passes."""

    UNITS = 5  # the input unit, then two blocks of two

    def __init__(self, n_in, n_out, width, rng, dtype=np.float32):
        self.dtype = dtype

        def he(a, b):
            return rng.normal(0.0, np.sqrt(2.0 / a), (a, b)).astype(dtype)

        # Per unit: W (no bias: batch norm's shift replaces it), gamma, beta; then the output layer.
        self.params = []
        for u in range(self.UNITS):
            self.params += [he(n_in if u == 0 else width, width), np.ones(width, dtype), np.zeros(width, dtype)]
        self.params += [he(width, n_out) * dtype(0.1), np.zeros(n_out, dtype)]
        self.running = [[np.zeros(width, dtype), np.ones(width, dtype)] for _ in range(self.UNITS)]
        self.m = [np.zeros_like(p) for p in self.params]
        self.v = [np.zeros_like(p) for p in self.params]
        self.t = 0

    def state(self):
        return [p.copy() for p in self.params], [[m.copy(), v.copy()] for m, v in self.running]

    def load(self, state):
        self.params = [p.copy() for p in state[0]]
        self.running = [[m.copy(), v.copy()] for m, v in state[1]]

    def forward(self, x, train, dropout, rng):
        """Output and the cache for `backward`. `train`: batch statistics (and their running
        averages updated) and dropout with probability `dropout`; otherwise running statistics."""
        P = self.params
        cache = []

        def unit(h, u):
            W, gamma, beta = P[3 * u : 3 * u + 3]
            z = h @ W
            if train:
                mu, var = z.mean(axis=0), z.var(axis=0)
                run = self.running[u]
                run[0] += BN_MOMENTUM * (mu - run[0])
                run[1] += BN_MOMENTUM * (var - run[1])
            else:
                mu, var = self.running[u]
            inv_std = (1.0 / np.sqrt(var + BN_EPS)).astype(self.dtype)
            xhat = (z - mu) * inv_std
            y = xhat * gamma + beta
            a = np.maximum(y, 0.0)
            mask = None
            if train and dropout > 0.0:
                mask = (rng.random(a.shape, dtype=np.float32) >= dropout).astype(self.dtype) / self.dtype(1.0 - dropout)
                a = a * mask
            cache.append((h, xhat, inv_std, y, mask))
            return a

        h = unit(x, 0)
        for block in range(2):
            r = unit(h, 1 + 2 * block)
            r = unit(r, 2 + 2 * block)
            h = h + r
        cache.append(h)
        return h @ P[-2] + P[-1], cache

    def backward(self, grad_out, cache):
        """Gradients of every parameter (training-mode forward), and of the input."""
        P = self.params
        grads = [None] * len(P)
        h_last = cache[-1]
        grads[-2] = h_last.T @ grad_out
        grads[-1] = grad_out.sum(axis=0)
        g_h = grad_out @ P[-2].T

        def unit_back(g_a, u):
            h, xhat, inv_std, y, mask = cache[u]
            if mask is not None:
                g_a = g_a * mask
            g_y = g_a * (y > 0.0)
            grads[3 * u + 1] = (g_y * xhat).sum(axis=0)
            grads[3 * u + 2] = g_y.sum(axis=0)
            g_xhat = g_y * P[3 * u + 1]
            n = g_xhat.shape[0]
            g_z = (inv_std / n) * (n * g_xhat - g_xhat.sum(axis=0) - xhat * (g_xhat * xhat).sum(axis=0))
            grads[3 * u] = h.T @ g_z
            return g_z @ P[3 * u].T

        for block in (1, 0):
            g_r = unit_back(g_h, 2 + 2 * block)
            g_r = unit_back(g_r, 1 + 2 * block)
            g_h = g_h + g_r
        g_x = unit_back(g_h, 0)
        return grads, g_x

    def adam(self, grads, lr, b1=0.9, b2=0.999, eps=1e-8):
        self.t += 1
        step = lr * np.sqrt(1 - b2 ** self.t) / (1 - b1 ** self.t)
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            m *= b1
            m += (1 - b1) * g
            v *= b2
            v += (1 - b2) * (g * g)
            p -= self.dtype(step) * m / (np.sqrt(v) + self.dtype(eps))

    def predict(self, x, batch=4096):
        return np.concatenate([self.forward(x[i : i + batch], False, 0.0, None)[0] for i in range(0, len(x), batch)])


class Inputs:
    """Standardised network inputs of a set of rows: one frame, or a window of frames per row."""

    def __init__(self, seg, width, mean=None, std=None):
        self.win = windows(seg, width) if width > 1 else None
        self.mean, self.std = mean, std

    def fit(self, uv):
        x = normalise_2d(uv)
        self.mean, self.std = x.mean(0), x.std(0) + 1e-8
        return self

    def frames(self, uv):
        """[N, 24] standardised single frames (the windows are gathered per batch by `rows`)."""
        return ((normalise_2d(uv) - self.mean) / self.std).astype(np.float32)

    def rows(self, frames, idx):
        if self.win is None:
            return frames[idx]
        return frames[self.win[idx]].reshape(len(idx), -1)


def noisy(uv, sigma, rng):
    """The clicks with N(0, σ²) pixels added to every coordinate, σ given per row."""
    return uv + sigma[:, None] * rng.standard_normal(uv.shape)


def train(name, width_frames, data, args):
    """Trains one variant; returns the network, its input transform and a summary."""
    _, seg, uv, y, val_mask = data
    rng = np.random.default_rng(args.seed)
    tr, va = np.flatnonzero(~val_mask), np.flatnonzero(val_mask)
    inputs_tr = Inputs(seg[tr], width_frames).fit(uv[tr])
    inputs_va = Inputs(seg[va], width_frames, inputs_tr.mean, inputs_tr.std)
    y_mean, y_std = y[tr].mean(0), y[tr].std(0) + 1e-8
    ys = ((y[tr] - y_mean) / y_std).astype(np.float32)
    # Validation clicks: fixed noise, the levels cycling over segments.
    val_rng = np.random.default_rng(args.seed + 1)
    val_sigma = np.asarray(NOISE_PX)[seg[va] % len(NOISE_PX)]
    val_frames = inputs_va.frames(noisy(uv[va], val_sigma, val_rng))
    val_x = inputs_va.rows(val_frames, np.arange(len(va)))

    net = Mlp(val_x.shape[1], ys.shape[1], args.width, rng)
    steps = int(np.ceil(len(tr) / args.batch))
    curve, best, best_state, since_best = [], np.inf, None, 0
    start = time.time()
    seg_tr = seg[tr] - seg[tr].min()
    for epoch in range(args.epochs):
        levels = np.asarray(NOISE_PX)
        if width_frames > 1:
            sigma = rng.choice(levels, size=seg_tr.max() + 1)[seg_tr]
        else:
            sigma = rng.choice(levels, size=len(tr))
        frames = inputs_tr.frames(noisy(uv[tr], sigma, rng))
        order = rng.permutation(len(tr))
        total = 0.0
        for s in range(steps):
            idx = order[s * args.batch : (s + 1) * args.batch]
            if len(idx) < 2:  # batch statistics need two rows
                continue
            lr = args.lr * args.decay ** ((epoch * steps + s) / steps)
            out, cache = net.forward(inputs_tr.rows(frames, idx), True, args.dropout, rng)
            diff = out - ys[idx]
            total += float((diff ** 2).sum())
            grads, _ = net.backward(diff * np.float32(2.0 / diff.size), cache)
            net.adam(grads, lr)
        pred = net.predict(val_x).astype(np.float64) * y_std + y_mean
        val = mpjpe_mm(pred, y[va])
        curve.append(val)
        print(f"mlp {name}: epoch {epoch + 1}, train loss {total / ys.size:.4f}, validation MPJPE {val:.1f} mm, "
              f"{time.time() - start:.0f} s", file=sys.stderr)
        if val < best * (1.0 - args.min_gain):
            best, best_state, since_best = val, net.state(), 0
        else:
            since_best += 1
            if since_best >= args.patience:
                break
    seconds = time.time() - start
    net.load(best_state)
    summary = {"name": name, "epochs": len(curve), "best_epoch": int(np.argmin(curve)) + 1, "curve": curve,
               "seconds": seconds, "train_rows": len(tr), "val_rows": len(va)}
    return net, inputs_tr, (y_mean, y_std), summary


def write_atomic(path, write):
    tmp = path + ".tmp"
    write(tmp)
    os.replace(tmp, path)  # atomic, like every pointlight output


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", help="folder written by `eval export --out`")
    ap.add_argument("--epochs", type=int, default=20, help="at most this many epochs")
    ap.add_argument("--patience", type=int, default=4)
    ap.add_argument("--min-gain", type=float, default=0.005, help="relative validation gain that counts")
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--dropout", type=float, default=0.5)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--decay", type=float, default=0.9, help="learning-rate factor per epoch")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--variants", default="single,temporal")
    args = ap.parse_args()

    load_start = time.time()
    labels, frames, uv, xyz = load_pairs(os.path.join(args.data, "train.csv"))
    seg = segments(labels, frames)
    # Every tenth clip (by label, so both cameras' views of it) is held out for validation.
    clip_names = sorted(set(labels))
    val_clips = set(clip_names[::10])
    val_mask = np.fromiter((lab in val_clips for lab in labels), dtype=bool, count=len(labels))
    data = (labels, seg, uv, root_relative(xyz), val_mask)
    print(f"mlp: {len(labels)} training pairs read in {time.time() - load_start:.0f} s", file=sys.stderr)

    tests = sorted(glob.glob(os.path.join(args.data, "test-*.csv")))
    test_data = [(path, load_pairs(path)) for path in tests]
    header = ",".join(f"{c}_{n}" for n in NAMES for c in "xyz")
    summaries = []
    for name in args.variants.split(","):
        width_frames = {"single": 1, "temporal": WINDOW}[name]
        net, inputs, (y_mean, y_std), summary = train(name, width_frames, data, args)
        summaries.append(summary)
        prefix = "pred-" if name == "single" else f"pred-{name}-"
        for path, (t_labels, t_frames, t_uv, _) in test_data:
            t_inputs = Inputs(segments(t_labels, t_frames), width_frames, inputs.mean, inputs.std)
            x = t_inputs.rows(t_inputs.frames(t_uv), np.arange(len(t_uv)))
            pred = net.predict(x).astype(np.float64) * y_std + y_mean
            out_path = os.path.join(args.data, prefix + os.path.basename(path))
            write_atomic(out_path, lambda tmp: np.savetxt(tmp, pred, delimiter=",", header=header, comments="",
                                                          fmt="%.6f"))
            print(f"mlp: wrote {out_path}", file=sys.stderr)

    lines = [f"Learned baselines (`scripts/mlp_baseline.py`): width {args.width}, dropout {args.dropout}, "
             f"batch {args.batch}, Adam lr {args.lr} × {args.decay}/epoch, at most {args.epochs} epochs, stopped "
             f"after {args.patience} without a {100 * args.min_gain:g} % gain in validation MPJPE (best epoch kept); "
             f"{summaries[0]['train_rows']} training and {summaries[0]['val_rows']} validation pairs "
             f"(every tenth training clip), seed {args.seed}.\n"]
    for s in summaries:
        curve = ", ".join(f"{v:.1f}" for v in s["curve"])
        lines.append(f"- {s['name']}: {s['epochs']} epochs (best {s['best_epoch']}), trained in {s['seconds'] / 60:.1f} "
                     f"min; validation MPJPE by epoch (mm): {curve}.")
    report = "\n".join(lines) + "\n"
    def write_report(tmp):
        with open(tmp, "w") as f:
            f.write(report)

    write_atomic(os.path.join(args.data, "mlp-training.md"), write_report)
    print(report, file=sys.stderr)


if __name__ == "__main__":
    main()
