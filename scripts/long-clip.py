#!/usr/bin/env python3
"""A long synthetic clip for the long-clip benchmarks: the shipped example's clicks
(examples/walk.pose2d.json, 86 frames) played forwards and backwards until FRAMES frames.

Usage: scripts/long-clip.py FRAMES OUT.pose2d.json
"""
import json
import pathlib
import sys

frames, out = int(sys.argv[1]), sys.argv[2]
example = json.load(open(pathlib.Path(__file__).parent.parent / "examples/walk.pose2d.json"))
source = example["frames"]
period = 2 * (len(source) - 1)
with open(out, "w") as f:
    head = {k: v for k, v in example.items() if k != "frames"}
    f.write(json.dumps(head)[:-1] + ', "frames": [\n')
    for i in range(frames):
        k = i % period
        points = source[k if k < len(source) else period - k]["points"]
        f.write(("" if i == 0 else ",\n") + json.dumps({"frame": i, "points": points}))
    f.write("\n]}\n")
