"""Renders a 12-joint figure as shaded capsules on a floor in Blender, one PNG per frame: a
figure a pose detector sees (skin, a red shirt, blue trousers, white shoes, on a light beige
floor under a grey sky), with human proportions about the joints.

Run as: blender -b --factory-startup -noaudio --python-exit-code 1 --python render_figure.py -- SCENE.json OUT_DIR
SCENE.json: {"width", "height", "percent"?: render size in percent of width x height, "up"?: the
world's up (default [0, 0, 1]), "camera": {"kind": "orthographic"|"pinhole", "location": [x,y,z],
"look_at": [x,y,z] (its up the world's +z) or "rotation": [w,x,y,z] (a quaternion; the identity
looks along -z, up +y), "ortho_scale"?: metres across, "focal_px"?: pixels at the full width},
"frames": [[[x,y,z] x 12], ...]} in metres. Joint order: shoulders, elbows, wrists, hips, knees, ankles, left first. The floor
lies ANKLE_HEIGHT below the lowest ankle of the clip.
"""
import json
import sys

import bpy
from mathutils import Vector

argv = sys.argv[sys.argv.index("--") + 1:]
scene_path, out_dir = argv[0], argv[1]
spec = json.load(open(scene_path))

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.light = "STUDIO"
scene.display.shading.color_type = "MATERIAL"
scene.display.shading.show_shadows = True
scene.display.shading.show_cavity = False
scene.render.resolution_x = int(spec["width"])
scene.render.resolution_y = int(spec["height"])
scene.render.resolution_percentage = int(spec.get("percent", 100))
scene.render.image_settings.compression = 15
scene.render.image_settings.file_format = "PNG"
scene.render.film_transparent = False
# Colours as given (Filmic would darken them).
scene.view_settings.view_transform = "Standard"
world = bpy.data.worlds.new("world")
scene.world = world
world.color = (0.55, 0.62, 0.70)


def material(name, rgb):
    m = bpy.data.materials.new(name)
    m.diffuse_color = (*rgb, 1.0)
    return m


SKIN = material("skin", (0.80, 0.58, 0.45))
SHIRT = material("shirt", (0.85, 0.20, 0.15))
TROUSERS = material("trousers", (0.15, 0.25, 0.55))
SHOES = material("shoes", (0.95, 0.95, 0.92))
HAIR = material("hair", (0.20, 0.12, 0.08))
FLOOR = material("floor", (0.70, 0.66, 0.58))


def add(obj, mat):
    obj.data.materials.append(mat)
    for poly in obj.data.polygons:
        poly.use_smooth = True
    return obj


def cylinder(radius, mat):
    bpy.ops.mesh.primitive_cylinder_add(vertices=24, radius=radius, depth=1.0)
    return add(bpy.context.object, mat)


def sphere(radius, mat):
    bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=radius)
    return add(bpy.context.object, mat)


LS, RS, LE, RE, LW, RW, LH, RH, LK, RK, LA, RA = range(12)
# (from, to, radius, material)
LIMBS = [
    (LS, LE, 0.050, SHIRT), (RS, RE, 0.050, SHIRT), (LE, LW, 0.040, SKIN), (RE, RW, 0.040, SKIN),
    (LH, LK, 0.075, TROUSERS), (RH, RK, 0.075, TROUSERS), (LK, LA, 0.055, TROUSERS), (RK, RA, 0.055, TROUSERS),
    (LS, RS, 0.060, SHIRT), (LH, RH, 0.080, TROUSERS),
]
JOINT_BALLS = [(LS, 0.060, SHIRT), (RS, 0.060, SHIRT), (LE, 0.048, SHIRT), (RE, 0.048, SHIRT),
               (LW, 0.045, SKIN), (RW, 0.045, SKIN), (LH, 0.085, TROUSERS), (RH, 0.085, TROUSERS),
               (LK, 0.065, TROUSERS), (RK, 0.065, TROUSERS), (LA, 0.055, SHOES), (RA, 0.055, SHOES)]
limbs = [cylinder(r, m) for (_, _, r, m) in LIMBS]
balls = [sphere(r, m) for (_, r, m) in JOINT_BALLS]
trunk = cylinder(0.13, SHIRT)
# The pelvis: a person's waistband sits ~10 cm above the hip joints, the shirt above it.
pelvis = cylinder(0.14, TROUSERS)
neck = cylinder(0.05, SKIN)
head = sphere(0.11, SKIN)
# A face and hair, so that front and back differ as on a person (a detector's left and right
# follow from which way the face looks).
EYE = material("eye", (0.05, 0.05, 0.08))
hair = sphere(0.108, HAIR)
eyes = [sphere(0.018, EYE), sphere(0.018, EYE)]
nose = sphere(0.022, SKIN)
hands = [sphere(0.05, SKIN), sphere(0.05, SKIN)]
feet = [cylinder(0.045, SHOES), cylinder(0.045, SHOES)]  # heel to toe, along the floor

UP = Vector(spec.get("up", [0.0, 0.0, 1.0])).normalized()
# The ankle joint's height above the sole, and the pelvis's top above the hip joints (metres).
ANKLE_HEIGHT = 0.08
PELVIS_TOP = 0.10
bpy.ops.mesh.primitive_plane_add(size=200.0)
floor = add(bpy.context.object, FLOOR)
lowest = min(min(UP.dot(Vector(f[LA])), UP.dot(Vector(f[RA]))) for f in spec["frames"])
first_hip = (Vector(spec["frames"][0][LH]) + Vector(spec["frames"][0][RH])) / 2
floor.location = first_hip - (UP.dot(first_hip) - lowest + ANKLE_HEIGHT) * UP
floor.rotation_mode = "QUATERNION"
floor.rotation_quaternion = Vector((0, 0, 1)).rotation_difference(UP)


def place_between(obj, a, b, scale_xy=1.0):
    a, b = Vector(a), Vector(b)
    d = b - a
    obj.location = (a + b) / 2
    obj.rotation_mode = "QUATERNION"
    obj.rotation_quaternion = Vector((0, 0, 1)).rotation_difference(d.normalized()) if d.length > 1e-9 else (1, 0, 0, 0)
    obj.scale = (scale_xy, scale_xy, max(d.length, 1e-4))


cam_spec = spec["camera"]
cam_data = bpy.data.cameras.new("camera")
cam = bpy.data.objects.new("camera", cam_data)
scene.collection.objects.link(cam)
scene.camera = cam
cam.location = Vector(cam_spec["location"])
cam.rotation_mode = "QUATERNION"
if "rotation" in cam_spec:
    cam.rotation_quaternion = cam_spec["rotation"]
else:
    cam.rotation_quaternion = (Vector(cam_spec["look_at"]) - cam.location).to_track_quat("-Z", "Y")
cam_data.sensor_fit = "HORIZONTAL"
cam_data.clip_end = 1000.0
if cam_spec["kind"] == "orthographic":
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = cam_spec["ortho_scale"]
else:
    cam_data.type = "PERSP"
    cam_data.sensor_width = 36.0
    cam_data.lens = cam_spec["focal_px"] * 36.0 / spec["width"]

for n, joints in enumerate(spec["frames"]):
    J = [Vector(p) for p in joints]
    for obj, (a, b, _, _) in zip(limbs, LIMBS):
        place_between(obj, J[a], J[b])
    for obj, (j, _, _) in zip(balls, JOINT_BALLS):
        obj.location = J[j]
    mid_hip = (J[LH] + J[RH]) / 2
    mid_sh = (J[LS] + J[RS]) / 2
    up = (mid_sh - mid_hip).normalized()
    place_between(pelvis, mid_hip - 0.03 * up, mid_hip + PELVIS_TOP * up)
    place_between(trunk, mid_hip + PELVIS_TOP * up, mid_sh - 0.04 * up)
    place_between(neck, mid_sh, mid_sh + 0.12 * up)
    head.location = mid_sh + 0.24 * up
    across = J[LS] - J[RS]
    forward = across.cross(up)
    if forward.length > 1e-6:
        forward.normalize()
        side = up.cross(forward).normalized()
        hair.location = head.location - 0.045 * forward + 0.02 * up
        for eye, sign in zip(eyes, (1.0, -1.0)):
            eye.location = head.location + 0.095 * forward + 0.035 * sign * side + 0.025 * up
        nose.location = head.location + 0.11 * forward - 0.005 * up
    for hand, (e, w) in zip(hands, ((LE, LW), (RE, RW))):
        hand.location = J[w] + 0.07 * (J[w] - J[e]).normalized()
    # A foot points forward from the ankle, along the floor, the way the knee faces.
    for foot, (k, a) in zip(feet, ((LK, LA), (RK, RA))):
        facing = (J[LH] - J[RH]).cross(UP)
        facing -= UP.dot(facing) * UP
        if facing.length < 1e-6:
            facing = UP.orthogonal()
        facing.normalize()
        sole = J[a] - (ANKLE_HEIGHT - 0.045) * UP
        place_between(foot, sole - 0.05 * facing, sole + 0.15 * facing)
    scene.render.filepath = f"{out_dir}/{n:05d}.png"
    bpy.ops.render.render(write_still=True)
