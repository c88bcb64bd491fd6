"""Writes a 1280x720 video of N frames for `make bench`'s detection rows: the detect fixture's
rendered frames (tests/fixtures/detect), scaled up and played back and forth.
Usage: python3 detect-bench-video.py N OUT.mp4 (the Python that has mediapipe, for OpenCV)."""
import glob
import sys

import cv2

count, out = int(sys.argv[1]), sys.argv[2]
frames = [cv2.resize(cv2.imread(p), (1280, 720)) for p in sorted(glob.glob("tests/fixtures/detect/frames/*.jpg"))]
cycle = frames + frames[-2:0:-1]
writer = cv2.VideoWriter(out, cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (1280, 720))
for n in range(count):
    writer.write(cycle[n % len(cycle)])
writer.release()
