# Builds MirrorRoom.glb, the held-out scene of issue 27's reflection probe check, and renders
# its Cycles reference: a closed 4 x 4 x 3 m room with walls of six colours, lit by a point
# light, with a small mirror sphere (white metal, roughness 0) the camera looks at.
#
#   blender -b --python-exit-code 1 --python make_mirror_scene.py -- --out DIR [--refs DIR]
#       [--samples N] [--seed S]
#
# The sphere is marked dynamic in its extras (a custom property), so kiln bakes the room
# without it and its reflection probe (placed at the sphere's centre by the test) sees the
# room alone; in Cycles it is visible to camera rays only (no shadow, no bounce, no
# reflection of itself), so the room's light is the same in both.
#
# The reference (written to --refs, default beside the .glb): the sphere's Glossy Direct +
# Glossy Indirect passes, which exclude the glossy colour (white here anyway): the radiance
# the mirror reflects towards the camera, in Blender's radiometric units (kiln's are 683
# times these, as for the diffuse references). For the render the walls are Lambert
# (Diffuse BSDF of their base colour, no specular: kiln captures diffuse light only) and the
# sphere a sharp Glossy BSDF; glossy filtering and sample clamping are off. Writes
#   MirrorRoom-sphere.pfm       RGB float32, rows bottom to top
#   MirrorRoom-sphere.mask.pgm  255 where the pixel is wholly on the sphere, else 0
#   MirrorRoom-sphere.json      camera (glTF coordinates), sphere, settings, render time
import argparse
import json
import math
import os
import sys

import bpy
import numpy
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, cycles, material, render_passes, smooth  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--out", required=True)
ap.add_argument("--refs")
ap.add_argument("--samples", type=int, default=512)
ap.add_argument("--seed", type=int, default=1)
args = ap.parse_args(argv)
os.makedirs(args.out, exist_ok=True)
refs = args.refs or args.out
os.makedirs(refs, exist_ok=True)
bpy.ops.wm.read_factory_settings(use_empty=True)

# Blender axes, Z up: the room's inside is x, y in -2..2, z in 0..3.
colours = {
    "Floor": ((0, 0, -0.1), (4.4, 4.4, 0.2), (0.5, 0.45, 0.4)),
    "Ceiling": ((0, 0, 3.1), (4.4, 4.4, 0.2), (0.8, 0.8, 0.8)),
    "WallWest": ((-2.1, 0, 1.5), (0.2, 4.4, 3.0), (0.75, 0.12, 0.08)),
    "WallEast": ((2.1, 0, 1.5), (0.2, 4.4, 3.0), (0.1, 0.6, 0.15)),
    "WallNorth": ((0, 2.1, 1.5), (4.0, 0.2, 3.0), (0.1, 0.2, 0.7)),
    "WallSouth": ((0, -2.1, 1.5), (4.0, 0.2, 3.0), (0.8, 0.7, 0.2)),
}
walls = []
for name, (centre, size, rgb) in colours.items():
    walls.append(box(name, centre, size, material(name, rgb)))

bulb = bpy.data.lights.new("Bulb", "POINT")
bulb.energy = 200.0
bulb.shadow_soft_size = 0.0
bo = bpy.data.objects.new("Bulb", bulb)
bpy.context.scene.collection.objects.link(bo)
bo.location = (0.8, 0.6, 2.5)

centre, radius = (0.0, 0.0, 1.2), 0.3
bpy.ops.mesh.primitive_uv_sphere_add(radius=radius, location=centre, segments=96, ring_count=48)
metal = bpy.data.materials.new("Mirror")
metal.use_nodes = True
pbr = metal.node_tree.nodes["Principled BSDF"]
pbr.inputs["Base Color"].default_value = (1, 1, 1, 1)
pbr.inputs["Metallic"].default_value = 1.0
pbr.inputs["Roughness"].default_value = 0.0
ball = smooth(bpy.context.active_object, metal)
ball.name = "MirrorSphere"
ball["dynamic"] = True

glb = os.path.join(args.out, "MirrorRoom.glb")
bpy.ops.export_scene.gltf(filepath=glb, export_format="GLB", export_lights=True, export_apply=True, export_extras=True)
print("WROTE", glb)


def only(mat, shader):
    """Replace `mat`'s surface by `shader` (a new node of its tree)."""
    nt = mat.node_tree
    out_node = next(n for n in nt.nodes if n.type == "OUTPUT_MATERIAL")
    nt.links.new(shader.outputs["BSDF"], out_node.inputs["Surface"])


for w in walls:
    m = w.data.materials[0]
    dif = m.node_tree.nodes.new("ShaderNodeBsdfDiffuse")
    dif.inputs["Color"].default_value = m.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value
    dif.inputs["Roughness"].default_value = 0.0
    only(m, dif)
gloss = metal.node_tree.nodes.new("ShaderNodeBsdfGlossy")
gloss.distribution = "SHARP"
gloss.inputs["Color"].default_value = (1, 1, 1, 1)
only(metal, gloss)
ball.visible_diffuse = False
ball.visible_glossy = False
ball.visible_shadow = False
ball.visible_transmission = False
ball.visible_volume_scatter = False

scene = bpy.context.scene
world = bpy.data.worlds.new("Black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
scene.world = world

# The camera, in glTF coordinates (x, y, z) = Blender (x, z, -y).
eye, target, fov_y, size = [0.0, 1.5, 1.6], [0.0, 1.2, 0.0], 30.0, 64
cam_data = bpy.data.cameras.new("RefCam")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(fov_y)
cam_data.clip_start = 0.01
cam = bpy.data.objects.new("RefCam", cam_data)
scene.collection.objects.link(cam)
b_eye, b_target = Vector((eye[0], -eye[2], eye[1])), Vector((target[0], -target[2], target[1]))
cam.location = b_eye
cam.rotation_euler = (b_target - b_eye).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam

cycles(scene, args.samples, args.seed, size, size)
scene.cycles.blur_glossy = 0.0
vl = scene.view_layers[0]
vl.use_pass_glossy_direct = True
vl.use_pass_glossy_indirect = True
vl.use_pass_object_index = True
ball.pass_index = 1
passes, render_s = render_passes(scene, ["GlossDir", "GlossInd", "IndexOB"], size, size)
gloss_px = passes["GlossDir"][:, :, :3] + passes["GlossInd"][:, :, :3]
index = passes["IndexOB"][:, :, 0]
out = os.path.join(refs, "MirrorRoom-sphere")
with open(out + ".pfm", "wb") as f:
    f.write(f"PF\n{size} {size}\n-1.0\n".encode())
    f.write(gloss_px.astype("<f4").tobytes())
# The object index pass holds the nearest object's index at the pixel's centre; a pixel is
# compared where it and its 8 neighbours are on the sphere (no silhouette pixels).
on = index > 0.5
inner = on.copy()
for dy in (-1, 0, 1):
    for dx in (-1, 0, 1):
        inner &= numpy.roll(numpy.roll(on, dy, axis=0), dx, axis=1)
mask = numpy.where(inner, 255, 0).astype(numpy.uint8)
with open(out + ".mask.pgm", "wb") as f:
    f.write(f"P5\n{size} {size}\n255\n".encode())
    f.write(mask[::-1].tobytes())  # PGM rows start at the top
info = {
    "name": "MirrorRoom-sphere",
    "scene": "../models/BlenderScenes/MirrorRoom.glb",
    "eye": eye,
    "target": target,
    "fov_y": fov_y,
    "size": [size, size],
    "sphere_centre": [centre[0], centre[2], -centre[1]],
    "sphere_radius": radius,
    "samples": args.samples,
    "seed": args.seed,
    "passes": "GlossDir + GlossInd",
    "render_s": round(render_s, 1),
    "blender": bpy.app.version_string,
}
with open(out + ".json", "w") as f:
    json.dump(info, f, indent=1)
print("KILN-REF", json.dumps(info))
