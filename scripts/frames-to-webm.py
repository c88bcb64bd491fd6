"""Encodes a folder of PNG frames (name order) as a VP8 WebM that browsers play, for the shipped
example's video (`eval make-example --video`).
Usage: python3 frames-to-webm.py FRAMES_DIR FPS OUT.webm (the Python that has mediapipe, for OpenCV)."""
import glob
import sys

import cv2

frames, fps, out = sorted(glob.glob(f"{sys.argv[1]}/*.png")), float(sys.argv[2]), sys.argv[3]
first = cv2.imread(frames[0])
writer = cv2.VideoWriter(out, cv2.VideoWriter_fourcc(*"VP80"), fps, (first.shape[1], first.shape[0]))
if not writer.isOpened():
    sys.exit(f"OpenCV cannot write VP8 WebM to {out}")
for path in frames:
    writer.write(cv2.imread(path))
writer.release()
