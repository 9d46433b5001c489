# Builds Gallery.glb, a scene kiln's bake was not tuned on, and exports it with Blender's own
# glTF exporter in its default (physical) light units, no lightmap UVs, as users' files arrive:
# a closed 5 x 4 x 2.8 m room whose south wall has a window with the sun coming through it onto
# the floor, a spot light over a sphere on a cylinder pedestal, a point light, an emissive orb
# on the floor, a torus and an open, curved folding screen (a half cylinder without caps, seen
# from both sides: Blender exports every material double-sided). Everything curved is smooth
# shaded.
#
#   blender -b --python-exit-code 1 --python make_gallery_scene.py -- --out DIR
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, export, material, smooth, start  # noqa: E402

out = start()


# Blender axes: Z up. Inside: x in -2.5..2.5, y in -2..2, z in 0..2.8; walls 0.2 m thick.
wall = material("Wall", (0.75, 0.74, 0.72))
floor_m = material("Oak", (0.5, 0.36, 0.22))
orange = material("Orange", (0.8, 0.35, 0.08))
teal = material("Teal", (0.08, 0.45, 0.45))
screen_m = material("Screen", (0.85, 0.85, 0.8))
plinth = material("Plinth", (0.6, 0.6, 0.62))
glow = material("OrbGlow", (1.0, 1.0, 1.0), emission=(1.0, 0.55, 0.25), strength=40.0)
box("Floor", (0, 0, -0.1), (5.4, 4.4, 0.2), floor_m)
box("Ceiling", (0, 0, 2.9), (5.4, 4.4, 0.2), wall)
box("WallWest", (-2.6, 0, 1.4), (0.2, 4.4, 2.8), wall)
box("WallEast", (2.6, 0, 1.4), (0.2, 4.4, 2.8), wall)
box("WallNorth", (0, 2.1, 1.4), (5.0, 0.2, 2.8), wall)
# South wall with a window x in -0.9..0.5, z in 1.0..2.1.
box("WallSouthW", (-1.7, -2.1, 1.4), (1.6, 0.2, 2.8), wall)
box("WallSouthE", (1.5, -2.1, 1.4), (2.0, 0.2, 2.8), wall)
box("WallSouthLow", (-0.2, -2.1, 0.5), (1.4, 0.2, 1.0), wall)
box("WallSouthHigh", (-0.2, -2.1, 2.45), (1.4, 0.2, 0.7), wall)

bpy.ops.mesh.primitive_cylinder_add(radius=0.3, depth=0.6, location=(1.3, 1.1, 0.3), vertices=32)
smooth(bpy.context.active_object, plinth).name = "Pedestal"
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.35, location=(1.3, 1.1, 0.95), segments=32, ring_count=16)
smooth(bpy.context.active_object, orange).name = "Ball"
bpy.ops.mesh.primitive_torus_add(location=(-1.4, -0.6, 0.18), major_radius=0.45, minor_radius=0.18)
smooth(bpy.context.active_object, teal).name = "Torus"
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.15, location=(-0.3, 1.3, 0.15), segments=24, ring_count=12)
smooth(bpy.context.active_object, glow).name = "Orb"
# The screen: half a cylinder (radius 0.6, 1.6 m high), open, its inside (back faces) facing the
# room; its caps and the half towards the room removed.
bpy.ops.mesh.primitive_cylinder_add(radius=0.6, depth=1.6, location=(-1.7, 1.2, 0.8), vertices=48, end_fill_type="NOTHING")
scr = bpy.context.active_object
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="DESELECT")
bpy.ops.object.mode_set(mode="OBJECT")
for v in scr.data.vertices:
    # Keep the half towards the corner (its inside, the back faces, towards the room).
    v.select = (v.co.x - v.co.y) > 1e-4
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.delete(type="VERT")
bpy.ops.object.mode_set(mode="OBJECT")
smooth(scr, screen_m).name = "Screen"

sun = bpy.data.lights.new("Sun", "SUN"); sun.energy = 3.0; sun.angle = 0.0
so = bpy.data.objects.new("Sun", sun); bpy.context.scene.collection.objects.link(so)
so.rotation_euler = (math.radians(50), 0, math.radians(-10))  # through the south window, down to the floor
spot = bpy.data.lights.new("Spot", "SPOT"); spot.energy = 500.0; spot.spot_size = math.radians(60)
spot.spot_blend = 0.25; spot.shadow_soft_size = 0.0
sp = bpy.data.objects.new("Spot", spot); bpy.context.scene.collection.objects.link(sp)
sp.location = (1.1, 0.6, 2.7)
sp.rotation_euler = (math.radians(15), math.radians(-8), 0)  # down, a little towards the ball
pt = bpy.data.lights.new("Bulb", "POINT"); pt.energy = 120.0; pt.shadow_soft_size = 0.0
po = bpy.data.objects.new("Bulb", pt); bpy.context.scene.collection.objects.link(po); po.location = (-1.0, 0.2, 2.4)

export(out, "Gallery.glb")
