#!/usr/bin/env python3
"""Peak memory of every reader of outside input against its input's size (`make bench`).

Each reader reads a valid input of about SIZE MiB (the small formats: padded with whitespace,
or at their own bound) built from the committed fixtures, through `read_input` (an example of
pointlight-cli), under /usr/bin/time -v; and again its smallest form, the fixed part. The goal
of issue 31: peak ≤ 4 × input + 64 MiB.

Usage: scripts/reader-memory.py READ_INPUT_BINARY SCRATCH_DIR [SIZE_MIB]
"""
import json
import os
import re
import subprocess
import sys

binary, scratch = sys.argv[1], sys.argv[2]
target = int(float(sys.argv[3] if len(sys.argv) > 3 else 64) * 2**20)
fixtures = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures")
models = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "models")
JOINTS = ["left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
          "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"]


def fixture(*parts):
    return os.path.join(fixtures, *parts)


def repeat_until(unit_count, size_of_unit):
    return max(1, unit_count if unit_count else target // max(1, size_of_unit))


def write(name, text):
    path = os.path.join(scratch, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def bvh(big):
    lines = open(fixture("bvh", "mb_cm_yup.bvh")).read().splitlines()
    at = lines.index("MOTION")
    head, motion = lines[:at + 1], lines[at + 3:]
    n = len(motion) * (repeat_until(0, sum(len(m) + 1 for m in motion)) if big else 1)
    body = [motion[i % len(motion)] for i in range(n)]
    return [write(f"bvh-{big}.bvh", "\n".join(head + [f"Frames: {n}", lines[at + 2]] + body) + "\n")]


def asf_amc(big):
    lines = open(fixture("asf-amc", "cmu-walk_01.amc")).read().splitlines()
    head = [l for l in lines[:3] if not l[:1].isdigit()]
    frames, current = [], None
    for line in lines[len(head):]:
        if line.strip().isdigit():
            current = []
            frames.append(current)
        else:
            current.append(line)
    size = sum(len(l) + 1 for f in frames for l in f)
    copies = repeat_until(0, size) if big else 1
    out = list(head)
    for i in range(len(frames) * copies):
        out.append(str(i + 1))
        out.extend(frames[i % len(frames)])
    return [write(f"amc-{big}.amc", "\n".join(out) + "\n"), fixture("asf-amc", "cmu-walk.asf")]


def frames_json(name, source, big):
    doc = json.load(open(source))
    one = len(json.dumps(doc["frames"][0]))
    n = repeat_until(0, one) if big else len(doc["frames"])
    doc["frames"] = [dict(doc["frames"][i % len(doc["frames"])], frame=i) for i in range(n)]
    return [write(name, json.dumps(doc))]


def openpose(big):
    folder = os.path.join(scratch, f"openpose-{big}")
    os.makedirs(folder, exist_ok=True)
    src = fixture("import", "openpose-body25")
    files = sorted(os.listdir(src))
    text = [open(os.path.join(src, f)).read() for f in files]
    n = repeat_until(0, len(text[0])) // 4 if big else len(files)
    for i in range(n):
        with open(os.path.join(folder, f"video_{i:012d}_keypoints.json"), "w") as f:
            f.write(text[i % len(text)])
    return [folder]


def coco(big):
    entries = json.load(open(fixture("import", "coco-results.json")))
    one = len(json.dumps(entries[0]))
    n = repeat_until(0, one) if big else len(entries)
    return [write(f"coco-{big}.json", json.dumps([dict(entries[i % len(entries)], image_id=i // 2) for i in range(n)]))]


def mediapipe(big):
    rows = open(fixture("import", "mediapipe-long.csv")).read().splitlines()
    header, body = rows[0], [r.split(",", 1) for r in rows[1:]]
    per_frame = 33
    frames = len(body) // per_frame
    size = sum(len(r) + 1 for r in rows[1:]) // max(1, frames)
    n = repeat_until(0, size) if big else frames
    out = [header]
    for i in range(n):
        for row in body[(i % frames) * per_frame:(i % frames + 1) * per_frame]:
            out.append(f"{i},{row[1]}")
    return [write(f"mediapipe-{big}.csv", "\n".join(out) + "\n")]


def padded(name, text, big):
    """A small format at the input's size: the same document after that much whitespace."""
    return [write(name, (" " * (target - len(text)) if big else "") + text)]


def frame_rates(big):
    rules = [f"take-{i}/*.bvh 120 # rule {i}" for i in range(1_000 if big else 1)]
    return [write(f"frame-rates-{big}.txt", "\n".join(rules) + "\n")]


def gmm_csv(big):
    row = ",".join(f"{0.1 * j:.6f}" for j in range(10))
    n = repeat_until(0, len(row) + 1) if big else 100
    return [write(f"vectors-{big}.csv", "\n".join(row for _ in range(n)) + "\n")]


def session(big):
    video = write("video.mp4", "not decoded")
    frame = {"frame": 0, "joints": [[10.5 + j, 20.25 + j] for j in range(12)]}
    one = len(json.dumps(frame))
    n = min(repeat_until(0, one), 1_000_000) if big else 1
    sidecar = {"version": 1, "source": os.path.realpath(video), "every": 1, "fps": 30.0,
               "image_size": [640.0, 480.0], "frame_count": 1_000_000, "joints": JOINTS,
               "frames": [dict(frame, frame=i) for i in range(n)]}
    output = os.path.join(scratch, f"session-{big}.pose2d.json")
    write(os.path.basename(output) + ".session.json", json.dumps(sidecar))
    return [output, video]


joint_map = json.dumps({j: f"bone_{j}" for j in JOINTS})
lengths = json.dumps({"version": 1, "lengths": {s: 0.3 for s in ["shoulders", "left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm", "hips", "left_thigh", "left_shin", "right_thigh", "right_shin", "torso"]}})
READERS = [
    ("bvh", "BVH", bvh),
    ("asf-amc", "ASF/AMC", asf_amc),
    ("pose2d", "pose2d", lambda big: frames_json(f"p-{big}.pose2d.json", fixture("pose2d", "cmu-002-01-walk.pose2d.json"), big)),
    ("pose3d", "pose3d", lambda big: frames_json(f"p-{big}.pose3d.json", fixture("pose3d", "cmu-002-01-walk.pose3d.json"), big)),
    ("openpose", "OpenPose folder", openpose),
    ("coco", "COCO results", coco),
    ("mediapipe", "MediaPipe long CSV", mediapipe),
    ("model", "model (released)", lambda big: [os.path.join(models, "prior-v1.bin")]),
    ("frame-rates", "frame-rate rules (at the 1,000-rule bound)", frame_rates),
    ("joint-map", "joint map (padded)", lambda big: padded(f"map-{big}.json", joint_map, big)),
    ("bone-lengths", "bone lengths (padded)", lambda big: padded(f"lengths-{big}.json", lengths, big)),
    ("gmm-csv", "CSV of vectors", gmm_csv),
    ("session", "annotate session sidecar", session),
]


def input_bytes(reader, paths):
    first = paths[0]
    if os.path.isdir(first):
        return sum(os.path.getsize(os.path.join(first, f)) for f in os.listdir(first))
    if reader == "session":
        first += ".session.json"
    return os.path.getsize(first) + sum(os.path.getsize(p) for p in paths[1:] if p.endswith(".asf"))


def peak(reader, paths):
    timing = os.path.join(scratch, "time.txt")
    run = subprocess.run(["/usr/bin/time", "-v", "-o", timing, binary, reader, *paths], capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"read_input {reader} {' '.join(paths)} failed: {run.stderr.strip()}")
    text = open(timing).read()
    wall = re.search(r"Elapsed \(wall clock\) time.*: (\S+)", text).group(1)
    return int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1)) * 1024, wall


MIB = 2**20
print("| reader | input | peak RSS | smallest input's peak | (peak − smallest) / input | goal: ≤ 4 × input + 64 MiB |")
print("| --- | ---: | ---: | ---: | ---: | --- |")
failed = []
for reader, title, make in READERS:
    small, big = make(False), make(True)
    small_peak, _ = peak(reader, small)
    size = input_bytes(reader, big)
    big_peak, wall = peak(reader, big)
    ratio = (big_peak - small_peak) / size
    met = big_peak <= 4 * size + 64 * MIB
    if not met:
        failed.append(reader)
    print(f"| {title} | {size / MIB:.1f} MiB | {big_peak / MIB:.0f} MiB | {small_peak / MIB:.0f} MiB | {ratio:.2f} | {'met' if met else 'NOT MET'} ({wall}) |")
if failed:
    print(f"\nOver the goal: {', '.join(failed)}")
