# Builds TwoRooms.glb and WhiteSphere.glb, the held-out scenes of issue 28's checks of light
# probes, exported with Blender's own glTF exporter in its default (physical) light units:
#
# - TwoRooms: two closed 3 x 3 x 2.5 m rooms side by side that share one 0.2 m wall, the west
#   room lit by a point light (its west wall red, for colour bleeding), the east room with no
#   light at all: nothing reaches it, so Cycles renders it black and whatever kiln shows there
#   leaked through the wall.
# - WhiteSphere: a smooth white sphere of radius 0.2 m about its origin, marked dynamic in its
#   extras (a custom property), for `kiln render --add WhiteSphere.glb@X,Y,Z`: the object that
#   reads the probes. render_references.py adds it to the scene where an entry's "add" says.
#
#   blender -b --python-exit-code 1 --python make_tworooms_scene.py -- --out DIR
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, material, smooth, start  # noqa: E402

out = start()

# Blender axes: Z up. West room x in -3..-0.1, east room x in 0.1..3, y in -1.5..1.5,
# z in 0..2.5; the shared wall x in -0.1..0.1.
wall = material("Plaster", (0.75, 0.75, 0.75))
red = material("RedWall", (0.75, 0.12, 0.08))
floor_m = material("Floor", (0.5, 0.45, 0.4))
box("Floor", (0, 0, -0.1), (6.4, 3.4, 0.2), floor_m)
box("Ceiling", (0, 0, 2.6), (6.4, 3.4, 0.2), wall)
box("WallWest", (-3.1, 0, 1.25), (0.2, 3.4, 2.5), red)
box("WallEast", (3.1, 0, 1.25), (0.2, 3.4, 2.5), wall)
box("WallNorth", (0, 1.6, 1.25), (6.0, 0.2, 2.5), wall)
box("WallSouth", (0, -1.6, 1.25), (6.0, 0.2, 2.5), wall)
box("Shared", (0, 0, 1.25), (0.2, 3.0, 2.5), wall)
# A low block in the lit room, so that its floor has a shadow and light changes across it.
box("Block", (-2.0, -0.6, 0.3), (0.6, 0.6, 0.6), wall)

bulb = bpy.data.lights.new("Bulb", "POINT")
bulb.energy = 150.0
bulb.shadow_soft_size = 0.0
bo = bpy.data.objects.new("Bulb", bulb)
bpy.context.scene.collection.objects.link(bo)
bo.location = (-1.2, 0.5, 2.1)

bpy.ops.export_scene.gltf(filepath=os.path.join(out, "TwoRooms.glb"), export_format="GLB", export_lights=True, export_apply=True)
print("WROTE", os.path.join(out, "TwoRooms.glb"))

# The sphere, alone in a file of its own.
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.2, location=(0, 0, 0), segments=32, ring_count=16)
ball = smooth(bpy.context.active_object, material("White", (0.8, 0.8, 0.8)))
ball.name = "WhiteSphere"
ball["dynamic"] = True
bpy.ops.export_scene.gltf(filepath=os.path.join(out, "WhiteSphere.glb"), export_format="GLB", export_extras=True, export_apply=True)
print("WROTE", os.path.join(out, "WhiteSphere.glb"))
