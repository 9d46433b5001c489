# Builds Crates.glb, a scene for what issue 27 (item 10) names as the bake's remaining
# real-scene errors, exported with Blender's own glTF exporter in its default (physical) light
# units, no lightmap UVs: a closed 4 x 4 x 2.6 m room lit by a bulb under the ceiling and by
# an emissive block that stands on the floor (light next to an emitter where it touches the
# floor), with a thin-walled open crate (2 cm walls, open at the top: light inside thin open
# boxes) and a low open tray beside it.
#
#   blender -b --python-exit-code 1 --python make_crates_scene.py -- --out DIR
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, export, material, start  # noqa: E402

out = start()

# Blender axes: Z up. Inside: x in -2..2, y in -2..2, z in 0..2.6; walls 0.2 m thick.
wall = material("Plaster", (0.72, 0.72, 0.70))
floor_m = material("Concrete", (0.45, 0.45, 0.47))
wood = material("Pine", (0.70, 0.52, 0.30))
blue = material("Blue", (0.15, 0.25, 0.60))
glow = material("BlockGlow", (1.0, 1.0, 1.0), emission=(1.0, 0.85, 0.6), strength=12.0)
box("Floor", (0, 0, -0.1), (4.4, 4.4, 0.2), floor_m)
box("Ceiling", (0, 0, 2.7), (4.4, 4.4, 0.2), wall)
box("WallWest", (-2.1, 0, 1.3), (0.2, 4.4, 2.6), wall)
box("WallEast", (2.1, 0, 1.3), (0.2, 4.4, 2.6), wall)
box("WallNorth", (0, 2.1, 1.3), (4.0, 0.2, 2.6), wall)
box("WallSouth", (0, -2.1, 1.3), (4.0, 0.2, 2.6), wall)

# The emissive block, standing on the floor by the north wall.
box("Block", (-0.8, 0.6, 0.2), (0.4, 0.4, 0.4), glow)


def open_box(name, centre, size, thickness, mat):
    """A box open at the top: a bottom and four walls `thickness` thick, outer `size`."""
    x, y, z = centre
    sx, sy, sz = size
    t = thickness
    box(name + "Bottom", (x, y, z + t / 2), (sx, sy, t), mat)
    box(name + "West", (x - sx / 2 + t / 2, y, z + sz / 2), (t, sy - 2 * t, sz), mat)
    box(name + "East", (x + sx / 2 - t / 2, y, z + sz / 2), (t, sy - 2 * t, sz), mat)
    box(name + "South", (x, y - sy / 2 + t / 2, z + sz / 2), (sx, t, sz), mat)
    box(name + "North", (x, y + sy / 2 - t / 2, z + sz / 2), (sx, t, sz), mat)


# The crate: 0.7 x 0.5 x 0.45 m, 2 cm walls, its bottom on the floor.
open_box("Crate", (0.6, -0.3, 0.0), (0.7, 0.5, 0.45), 0.02, wood)
# A low tray beside the block: 0.5 x 0.4 x 0.12 m, 1.5 cm walls.
open_box("Tray", (-0.2, 0.9, 0.0), (0.5, 0.4, 0.12), 0.015, blue)

pt = bpy.data.lights.new("Bulb", "POINT"); pt.energy = 150.0; pt.shadow_soft_size = 0.0
po = bpy.data.objects.new("Bulb", pt); bpy.context.scene.collection.objects.link(po); po.location = (0.9, -0.9, 2.3)

export(out, "Crates.glb")
