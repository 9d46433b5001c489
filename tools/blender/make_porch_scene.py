# Builds Porch.glb, the scene of docs/blender.md: what a Blender user's first file for kiln
# looks like, exported with the three exporter boxes that guide names ticked:
#
# - Include > Punctual Lights (export_lights): a sun and a lamp, without which kiln's bake has
#   nothing to bake;
# - Include > Custom Properties (export_extras): the lamp's Light data carries
#   `light_mode = "baked"` and the ball's object `dynamic = True`, which kiln reads from the
#   glTF extras (docs/FORMAT.md, "Extras kiln reads");
# - Data > Mesh > Apply Modifiers (export_apply): the table top is bevelled and the ball
#   subdivided by modifiers, which reach the file only when applied.
#
# Two walls meet in a corner on a floor, a bevelled table stands in the sun with a lamp above
# it, an emissive strip glows on the wall, and a ball rests on the floor. Blender axes: Z up.
#
#   blender -b --python-exit-code 1 --python make_porch_scene.py -- --out DIR
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, material, smooth, start  # noqa: E402

out = start()

stone = material("Stone", (0.5, 0.48, 0.45))
plaster = material("Plaster", (0.75, 0.72, 0.66))
wood = material("Wood", (0.55, 0.36, 0.2))
glow = material("Glow", (0.05, 0.05, 0.05), emission=(1.0, 0.55, 0.25), strength=4.0)
red = material("Red", (0.7, 0.15, 0.1))

box("Floor", (0, 0, -0.05), (5.0, 5.0, 0.1), stone)
box("WallBack", (0, 2.4, 1.25), (5.0, 0.2, 2.5), plaster)
box("WallLeft", (-2.4, 0.1, 1.25), (0.2, 4.6, 2.5), plaster)
box("Strip", (-2.28, 0.6, 1.6), (0.04, 1.4, 0.12), glow)

# The table: a top with a Bevel modifier (its rounded edges exist only once applied) on four
# legs.
top = box("TableTop", (0.2, 0.6, 0.78), (1.4, 0.8, 0.06), wood)
bevel = top.modifiers.new("Bevel", "BEVEL")
bevel.width = 0.02
bevel.segments = 2
for i, (x, y) in enumerate([(-0.4, 0.3), (0.8, 0.3), (-0.4, 0.9), (0.8, 0.9)]):
    box(f"TableLeg.{i}", (x, y, 0.375), (0.06, 0.06, 0.75), wood)

# The ball: a low-poly sphere a Subdivision Surface modifier rounds; marked dynamic (a custom
# property on the object), so kiln lights it at run time from the world map, not a lightmap.
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.3, location=(1.3, -0.9, 0.3), segments=12, ring_count=6)
ball = smooth(bpy.context.active_object, red)
ball.name = "Ball"
ball.modifiers.new("Subdivision", "SUBSURF").levels = 2
ball["dynamic"] = True  # Blender 3 keeps it as the integer 1, which kiln reads as true

sun = bpy.data.lights.new("Sun", "SUN")
sun.energy = 3.0  # W/m^2
sun.angle = 0.0
so = bpy.data.objects.new("Sun", sun)
bpy.context.scene.collection.objects.link(so)
# From the front right, low enough that the table and the ball throw long shadows.
so.rotation_euler = (math.radians(50), 0, math.radians(35))

lamp = bpy.data.lights.new("Lamp", "POINT")
lamp.energy = 60.0  # W
lamp.shadow_soft_size = 0.0
lamp["light_mode"] = "baked"  # a custom property on the Light data: the light's glTF extras
lo = bpy.data.objects.new("Lamp", lamp)
bpy.context.scene.collection.objects.link(lo)
lo.location = (-1.2, 1.6, 2.0)

path = os.path.join(out, "Porch.glb")
# The boxes docs/blender.md names: Punctual Lights, Custom Properties, Apply Modifiers.
bpy.ops.export_scene.gltf(filepath=path, export_format="GLB", export_lights=True, export_extras=True, export_apply=True)
print("WROTE", path)
