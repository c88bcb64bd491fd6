#!/usr/bin/env python3
"""Checks of the learned baseline's maths (run by `make eval` before training):
python -m unittest discover -s scripts -p 'test_mlp_baseline.py'"""
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mlp_baseline as mb  # noqa: E402


class Gradients(unittest.TestCase):
    def test_backward_matches_central_differences(self):
        rng = np.random.default_rng(7)
        net = mb.Mlp(6, 4, 8, rng, dtype=np.float64)
        for p in net.params:  # away from the initial gamma = 1, beta = 0 so every term matters
            p += rng.normal(0.0, 0.3, p.shape)
        x = rng.normal(size=(5, 6))
        r = rng.normal(size=(5, 4))

        def loss():
            # The same dropout masks on every call.
            out, cache = net.forward(x, True, 0.5, np.random.default_rng(3))
            return float((out * r).sum()), cache

        _, cache = loss()
        grads, g_x = net.backward(r, cache)
        h = 1e-6

        def check(array, grad, name):
            # Each entry of `array` (a parameter or the input, changed in place) against its gradient.
            for i in np.ndindex(array.shape):
                old = array[i]
                array[i] = old + h
                up = loss()[0]
                array[i] = old - h
                down = loss()[0]
                array[i] = old
                self.assertAlmostEqual(grad[i], (up - down) / (2 * h), delta=1e-6 * (1 + abs(grad[i])),
                                       msg=f"{name} at {i}")

        for k, p in enumerate(net.params):
            check(p, grads[k], f"parameter {k}")
        check(x, g_x, "input")

    def test_inference_uses_the_running_statistics_of_training(self):
        rng = np.random.default_rng(1)
        net = mb.Mlp(6, 4, 8, rng, dtype=np.float64)
        x = rng.normal(size=(32, 6))
        for _ in range(300):  # running averages converge to this batch's statistics
            train_out, _ = net.forward(x, True, 0.0, None)
        np.testing.assert_allclose(net.predict(x), train_out, rtol=1e-6, atol=1e-6)


class Data(unittest.TestCase):
    def test_segments_split_on_label_and_frame_breaks(self):
        labels = ["a", "a", "a", "a", "a", "b", "b"]
        frames = np.array([0, 1, 2, 0, 1, 0, 1])
        np.testing.assert_array_equal(mb.segments(labels, frames), [0, 0, 0, 1, 1, 2, 2])

    def test_windows_repeat_the_edge_frames_of_their_own_segment(self):
        seg = np.array([0, 0, 0, 0, 0, 1, 2, 2])
        got = mb.windows(seg, 5)
        for i in range(len(seg)):
            rows = np.flatnonzero(seg == seg[i])
            expected = [min(max(i + k, rows[0]), rows[-1]) for k in range(-2, 3)]
            np.testing.assert_array_equal(got[i], expected, err_msg=f"row {i}")

    def test_normalisation_ignores_image_position_and_scale(self):
        rng = np.random.default_rng(2)
        uv = rng.uniform(0, 1000, size=(3, 24))
        shifted = (uv.reshape(3, 12, 2) * 2.5 + np.array([100.0, -40.0])).reshape(3, 24)
        np.testing.assert_allclose(mb.normalise_2d(uv), mb.normalise_2d(shifted), atol=1e-12)
        n = mb.normalise_2d(uv).reshape(3, 12, 2)
        np.testing.assert_allclose(0.5 * (n[:, 6] + n[:, 7]), 0.0, atol=1e-12)
        np.testing.assert_allclose((n ** 2).sum(axis=2).mean(axis=1), 1.0)
        self.assertAlmostEqual(n[0, 0, 1], -(uv[0, 1] - 0.5 * (uv[0, 13] + uv[0, 15])) / np.sqrt(
            ((uv[0].reshape(12, 2) - 0.5 * (uv[0, 12:14] + uv[0, 14:16])) ** 2).sum(axis=1).mean()))

    def test_training_is_deterministic_for_a_seed(self):
        rng = np.random.default_rng(4)
        n = 60
        labels = [f"c{i // 20}" for i in range(n)]
        seg = mb.segments(labels, np.arange(n) % 20)
        uv = rng.uniform(300, 700, size=(n, 24))
        y = rng.normal(size=(n, 36))
        val = np.array([lab == "c2" for lab in labels])

        class Args:
            seed, width, epochs, batch, lr, decay, dropout, patience, min_gain = 5, 16, 2, 16, 1e-3, 0.9, 0.5, 3, 0.0

        for frames in (1, mb.WINDOW):
            a = mb.train("t", frames, (labels, seg, uv, y, val), Args)
            b = mb.train("t", frames, (labels, seg, uv, y, val), Args)
            self.assertEqual(a[3]["curve"], b[3]["curve"])
            for p, q in zip(a[0].params, b[0].params):
                np.testing.assert_array_equal(p, q)


if __name__ == "__main__":
    unittest.main()
