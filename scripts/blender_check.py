"""Imports a BVH with Blender's own importer and compares its joints with a pose3d file.

Usage: blender -b --python-exit-code 1 --python scripts/blender_check.py -- OUT.bvh POSES.pose3d.json [cm|m] [TOLERANCE_M]

For a handful of frames spread over the clip, every pose bone named after one of the 12
canonical joints has its head taken in world space (Blender's importer turns the Y-up file
Z-up: x, y, z -> x, -z, y), converted back to Y-up metres and compared with the pose3d
point. Over every frame it also measures, in Blender's own z-up world, the lowest ankle's
height, the angle between the mean trunk direction (mid-hip to mid-shoulder) and +z, and the
angle between the mean facing direction ((left hip - right hip) x trunk) seen from above and -y,
Blender's front, each frame's lower ankle height, and seen from above the angle from the mean
facing to the mid-hip's travel (last frame less first). Prints `blender_check: max_error_m=...
frames=... bones=... worst=... lowest_ankle_m=... trunk_tilt_deg=... facing_error_deg=...
travel_facing_deg=... lowest_ankles_m=h0,h1,...` and exits 1 when the largest distance exceeds
the tolerance (1 mm by default).
"""
import builtins
import json
import math
import sys

import bpy
from io_anim_bvh import import_bvh


def _open_without_universal_newlines(file, mode="r", *args, **kwargs):
    # Blender 3.4's importer opens the file with mode 'rU', which Python 3.11 (Debian's
    # Blender runs on the system Python) rejects; 'r' already reads universal newlines.
    return builtins.open(file, mode.replace("U", ""), *args, **kwargs)


import_bvh.open = _open_without_universal_newlines

argv = sys.argv[sys.argv.index("--") + 1:]
bvh_path, pose_path = argv[0], argv[1]
metres_per_unit = {"cm": 0.01, "m": 1.0}[argv[2] if len(argv) > 2 else "cm"]
tolerance = float(argv[3]) if len(argv) > 3 else 1e-3

with open(pose_path) as f:
    document = json.load(f)
names = document["joints"]
frames = document["frames"]

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(
    filepath=bvh_path,
    axis_forward="-Z",
    axis_up="Y",
    global_scale=1.0,
    frame_start=1,
    use_fps_scale=False,
    rotate_mode="NATIVE",
)
armature = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
missing = [n for n in names if n not in armature.pose.bones]
if missing:
    print("blender_check: the armature lacks bones " + ", ".join(missing))
    sys.exit(1)

count = len(frames)
sample = sorted({0, count // 4, count // 2, (3 * count) // 4, count - 1})
worst = (0.0, None, None)
for index in sample:
    bpy.context.scene.frame_set(1 + index)
    points = frames[index]["points"]
    for slot, name in enumerate(names):
        head = armature.matrix_world @ armature.pose.bones[name].head
        y_up = (head.x * metres_per_unit, head.z * metres_per_unit, -head.y * metres_per_unit)
        expected = points[slot]
        distance = sum((a - b) ** 2 for a, b in zip(y_up, expected)) ** 0.5
        if distance > worst[0]:
            worst = (distance, index, name)

def world(name):
    head = armature.matrix_world @ armature.pose.bones[name].head
    return head * metres_per_unit


def mean_unit(vectors):
    total = sum((v.normalized() for v in vectors), vectors[0] * 0.0)
    return total.normalized()


lowest = math.inf
trunks, facings, lows, hips = [], [], [], []
for index in range(count):
    bpy.context.scene.frame_set(1 + index)
    low = min(world("left_ankle").z, world("right_ankle").z)
    lows.append(low)
    lowest = min(lowest, low)
    mid_hip = (world("left_hip") + world("right_hip")) / 2
    hips.append(mid_hip.copy())
    trunk = (world("left_shoulder") + world("right_shoulder")) / 2 - mid_hip
    trunks.append(trunk)
    facings.append((world("left_hip") - world("right_hip")).cross(trunk.normalized()))
tilt = math.degrees(mean_unit(trunks).angle((0.0, 0.0, 1.0)))
facing = mean_unit(facings)
facing_error = math.degrees(math.atan2(abs(facing.x), -facing.y))
travel = hips[-1] - hips[0]
travel_facing = math.degrees(
    math.atan2(facing.x * travel.y - facing.y * travel.x, facing.x * travel.x + facing.y * travel.y)
)

print(
    "blender_check: max_error_m=%.6g frames=%s bones=%d worst=%s@%s lowest_ankle_m=%.6g trunk_tilt_deg=%.6g facing_error_deg=%.6g travel_facing_deg=%.6g lowest_ankles_m=%s"
    % (
        worst[0], sample, len(names), worst[2], worst[1], lowest, tilt, facing_error, travel_facing,
        ",".join("%.5f" % h for h in lows),
    )
)
if worst[0] > tolerance:
    sys.exit(1)
