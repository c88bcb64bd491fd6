#!/usr/bin/env python3
"""Learned lifting baseline (Martinez et al. 2017 style) for the pointlight evaluation.

A small MLP maps normalised 2D joints to root-relative 3D joints (camera frame, metres):
linear 24 -> W, two residual blocks of two (linear W -> W, ReLU, dropout) layers, linear W -> 36.
Differences from the paper, for a numpy-only CPU run of a minute: no batch norm (inputs and
outputs are standardised instead), width W = 512 by default, few epochs. Deterministic for a seed.

Input: the pairs files written by `eval export --out DIR` (train.csv and test-*.csv).
Output: DIR/pred-test-*.csv, one row of 36 numbers per test row, scored by `eval run --mlp-dir DIR`.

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


def load_pairs(path):
    """(2D [N, 24] pixels, 3D [N, 36] metres) from a pairs CSV; fails with the file and line."""
    rows_2d, rows_3d = [], []
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        expected = 2 + 2 * JOINTS + 3 * JOINTS
        if len(header) != expected:
            sys.exit(f"{path}:1: expected {expected} columns, got {len(header)}")
        for line_no, line in enumerate(f, start=2):
            cells = line.rstrip("\n").split(",")
            if len(cells) != expected:
                sys.exit(f"{path}:{line_no}: expected {expected} values, got {len(cells)}")
            try:
                values = [float(v) for v in cells[2:]]
            except ValueError as e:
                sys.exit(f"{path}:{line_no}: {e}")
            rows_2d.append(values[: 2 * JOINTS])
            rows_3d.append(values[2 * JOINTS :])
    return np.asarray(rows_2d), np.asarray(rows_3d)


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


class Mlp:
    """The network, its Adam state, forward and backward passes in float32."""

    def __init__(self, n_in, n_out, width, rng):
        def linear(a, b):
            return [rng.normal(0.0, np.sqrt(2.0 / a), (a, b)).astype(np.float32), np.zeros(b, np.float32)]

        self.params = linear(n_in, width)
        for _ in range(2):  # two residual blocks of two layers; each block starts as the identity
            self.params += linear(width, width)
            self.params += [np.zeros((width, width), np.float32), np.zeros(width, np.float32)]
        self.params += linear(width, n_out)
        self.params[10] *= 0.1  # small initial outputs: the standardised targets have mean 0
        self.m = [np.zeros_like(p) for p in self.params]
        self.v = [np.zeros_like(p) for p in self.params]
        self.t = 0

    def forward(self, x, dropout, rng):
        """Returns the output and the cache for backward; `dropout` is the drop probability."""
        P = self.params
        cache = []

        def layer(h, i):
            z = h @ P[2 * i] + P[2 * i + 1]
            a = np.maximum(z, 0.0)
            mask = None
            if dropout > 0.0:
                mask = (rng.random(a.shape) >= dropout).astype(np.float32) / (1.0 - dropout)
                a = a * mask
            cache.append((h, z, mask))
            return a

        h = layer(x, 0)
        for block in range(2):
            r = layer(h, 1 + 2 * block)
            r = layer(r, 2 + 2 * block)
            h = h + r
        out = h @ P[10] + P[11]
        cache.append((h, None, None))
        return out, cache

    def backward(self, grad_out, cache):
        P = self.params
        grads = [None] * len(P)
        h_last = cache[5][0]
        grads[10] = h_last.T @ grad_out
        grads[11] = grad_out.sum(axis=0)
        g_h = grad_out @ P[10].T

        def layer_back(g_a, i):
            h, z, mask = cache[i]
            if mask is not None:
                g_a = g_a * mask
            g_z = g_a * (z > 0.0)
            grads[2 * i] = h.T @ g_z
            grads[2 * i + 1] = g_z.sum(axis=0)
            return g_z @ P[2 * i].T

        for block in (1, 0):
            g_r = layer_back(g_h, 2 + 2 * block)
            g_r = layer_back(g_r, 1 + 2 * block)
            g_h = g_h + g_r
        layer_back(g_h, 0)
        return grads

    def adam(self, grads, lr, b1=0.9, b2=0.999, eps=1e-8):
        self.t += 1
        for p, g, m, v in zip(self.params, grads, self.m, self.v):
            m *= b1
            m += (1 - b1) * g
            v *= b2
            v += (1 - b2) * g * g
            p -= lr * (m / (1 - b1 ** self.t)) / (np.sqrt(v / (1 - b2 ** self.t)) + eps)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", help="folder written by `eval export --out`")
    ap.add_argument("--epochs", type=int, default=20)
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--dropout", type=float, default=0.2)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()

    start = time.time()
    uv, xyz = load_pairs(os.path.join(args.data, "train.csv"))
    x = normalise_2d(uv)
    y = root_relative(xyz)
    x_mean, x_std = x.mean(0), x.std(0) + 1e-8
    y_mean, y_std = y.mean(0), y.std(0) + 1e-8
    xs = ((x - x_mean) / x_std).astype(np.float32)
    ys = ((y - y_mean) / y_std).astype(np.float32)

    rng = np.random.default_rng(args.seed)
    net = Mlp(xs.shape[1], ys.shape[1], args.width, rng)
    steps_per_epoch = int(np.ceil(len(xs) / args.batch))
    for epoch in range(args.epochs):
        order = rng.permutation(len(xs))
        lr = args.lr * (0.96 ** epoch)
        total = 0.0
        for s in range(steps_per_epoch):
            idx = order[s * args.batch : (s + 1) * args.batch]
            out, cache = net.forward(xs[idx], args.dropout, rng)
            diff = out - ys[idx]
            total += float((diff ** 2).sum())
            net.adam(net.backward(2.0 * diff / len(idx), cache), lr)
        print(f"mlp: epoch {epoch + 1}/{args.epochs}, train loss {total / ys.size:.4f} per standardised value", file=sys.stderr)

    for path in sorted(glob.glob(os.path.join(args.data, "test-*.csv"))):
        uv_test, _ = load_pairs(path)
        xt = ((normalise_2d(uv_test) - x_mean) / x_std).astype(np.float32)
        pred, _ = net.forward(xt, 0.0, rng)
        pred = pred.astype(np.float64) * y_std + y_mean
        names = ["left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
                 "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"]
        header = ",".join(f"{c}_{n}" for n in names for c in "xyz")
        out_path = os.path.join(args.data, "pred-" + os.path.basename(path))
        tmp = out_path + ".tmp"
        np.savetxt(tmp, pred, delimiter=",", header=header, comments="", fmt="%.6f")
        os.replace(tmp, out_path)  # atomic, like every pointlight output
        print(f"mlp: wrote {out_path}", file=sys.stderr)
    print(f"mlp: {len(xs)} training pairs, {args.epochs} epochs, {time.time() - start:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
