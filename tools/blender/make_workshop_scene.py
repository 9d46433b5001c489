# Builds Workshop.glb, a second scene kiln's bake was not tuned on, with what the other three
# lack and Blender users' files are full of, exported with Blender's glTF exporter in its default
# (physical) light units and no lightmap UVs:
#
# - linked duplicates: three stools share one mesh (one glTF mesh, three nodes), so each node
#   needs its own lightmap space for the same vertices;
# - a mirrored object (negative scale, so its triangles wind the other way) and a stretched
#   one (non-uniform scale on a smooth sphere);
# - a parent with a rotation and a child placed in its frame;
# - a grille cut out by an alpha-clipped texture (alphaMode MASK) casting a patterned shadow;
# - a textured emitter: a panel whose emission is an image (stripes) times a strength
#   (emissiveTexture, KHR_materials_emissive_strength);
# - one mesh with two materials (two primitives);
# - a spot light aimed off the room's axes and a point light, no sun: an interior at night.
#
#   blender -b --python-exit-code 1 --python make_workshop_scene.py -- --out DIR
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, export, material, smooth, start  # noqa: E402

out = start()


def image(name, size, pixel):
    """A generated image packed into the file: `pixel(x, y)` gives RGBA in 0..1."""
    img = bpy.data.images.new(name, width=size, height=size, alpha=True)
    px = []
    for y in range(size):
        for x in range(size):
            px.extend(pixel(x, y))
    img.pixels = px
    img.pack()
    return img


def textured(m, img, socket):
    nodes, links = m.node_tree.nodes, m.node_tree.links
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = img
    tex.interpolation = "Closest"
    links.new(tex.outputs["Color"], nodes["Principled BSDF"].inputs[socket])
    return tex


# Blender axes: Z up. Inside: x in -3..3, y in -2.5..2.5, z in 0..3; walls 0.2 m thick, closed.
wall = material("Plaster", (0.72, 0.7, 0.66))
floor_m = material("Concrete", (0.45, 0.45, 0.47))
wood = material("Wood", (0.55, 0.38, 0.2))
metal = material("Steel", (0.5, 0.52, 0.55))
red = material("Red", (0.7, 0.12, 0.1))
blue = material("Blue", (0.12, 0.25, 0.65))
box("Floor", (0, 0, -0.1), (6.4, 5.4, 0.2), floor_m)
box("Ceiling", (0, 0, 3.1), (6.4, 5.4, 0.2), wall)
box("WallWest", (-3.1, 0, 1.5), (0.2, 5.4, 3.0), wall)
box("WallEast", (3.1, 0, 1.5), (0.2, 5.4, 3.0), wall)
box("WallNorth", (0, 2.6, 1.5), (6.0, 0.2, 3.0), wall)
box("WallSouth", (0, -2.6, 1.5), (6.0, 0.2, 3.0), wall)

# Linked duplicates: one stool mesh (a smooth cylinder seat on a cylinder leg, joined), three
# objects.
bpy.ops.mesh.primitive_cylinder_add(radius=0.25, depth=0.06, location=(0, 0, 0.47), vertices=32)
stool = smooth(bpy.context.active_object, wood)
bpy.ops.mesh.primitive_cylinder_add(radius=0.04, depth=0.44, location=(0, 0, 0.22), vertices=16)
leg = smooth(bpy.context.active_object, wood)
bpy.ops.object.select_all(action="DESELECT")
stool.select_set(True)
leg.select_set(True)
bpy.context.view_layer.objects.active = stool
bpy.ops.object.join()
stool.name = "Stool.0"
stool.location = (-1.8, -1.2, 0.0)
for i, (x, y, yaw) in enumerate([(-1.0, -1.6, 20.0), (-2.2, -0.3, 65.0)]):
    o = stool.copy()  # shares stool.data: a linked duplicate
    o.name = f"Stool.{i + 1}"
    o.location = (x, y, 0.0)
    o.rotation_euler = (0, 0, math.radians(yaw))
    bpy.context.scene.collection.objects.link(o)

# A workbench (two materials on one mesh: a wooden top, steel legs) under a parent rotated
# 30 degrees, with a red box placed on it in the parent's frame.
bpy.ops.object.empty_add(location=(1.4, 1.0, 0))
bench_root = bpy.context.active_object
bench_root.name = "BenchRoot"
bench_root.rotation_euler = (0, 0, math.radians(30))
top = box("Bench", (0, 0, 0.9), (1.6, 0.7, 0.08), wood)
top.data.materials.append(metal)
bpy.ops.mesh.primitive_cube_add(location=(0, 0, 0.43))
legs = bpy.context.active_object
legs.scale = (0.7, 0.28, 0.43)
bpy.ops.object.transform_apply(scale=True)
legs.data.materials.append(metal)
bpy.ops.object.select_all(action="DESELECT")
top.select_set(True)
legs.select_set(True)
bpy.context.view_layer.objects.active = top
bpy.ops.object.join()
top.parent = bench_root
crate = box("Crate", (0.3, 0.05, 1.09), (0.3, 0.3, 0.3), red)
crate.parent = bench_root

# A mirrored object: a wedge (a cube with one top edge pulled down) scaled by -1 in x.
bpy.ops.mesh.primitive_cube_add(location=(0, 0, 0))
wedge = bpy.context.active_object
wedge.name = "WedgeMirrored"
for v in wedge.data.vertices:
    if v.co.z > 0 and v.co.x > 0:
        v.co.z = -0.6
wedge.data.materials.append(blue)
wedge.location = (2.2, -1.5, 0.4)
wedge.scale = (-0.4, 0.4, 0.4)

# A stretched sphere: smooth, scaled 1 x 1 x 2 by its object (not applied).
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.25, location=(0.4, -0.6, 0.5), segments=32, ring_count=16)
egg = smooth(bpy.context.active_object, metal)
egg.name = "Egg"
egg.scale = (1.0, 1.0, 2.0)

# A grille: a plane cut out by an alpha-clipped checker (alphaMode MASK), standing between the
# spot light and the west wall.
grille_m = material("Grille", (0.3, 0.3, 0.32))
grille_m.blend_method = "CLIP"
grille_m.alpha_threshold = 0.5
checker = image("GrilleAlpha", 16, lambda x, y: (0.3, 0.3, 0.32, 1.0 if (x // 2 + y // 2) % 2 == 0 else 0.0))
tex = textured(grille_m, checker, "Base Color")
grille_m.node_tree.links.new(tex.outputs["Alpha"], grille_m.node_tree.nodes["Principled BSDF"].inputs["Alpha"])
bpy.ops.mesh.primitive_plane_add(size=1.2, location=(-2.2, 1.2, 1.0), rotation=(math.radians(90), 0, math.radians(90)))
grille = bpy.context.active_object
grille.name = "Grille"
grille.data.materials.append(grille_m)

# A textured emitter: a panel on the north wall glowing in warm and cool stripes.
panel_m = material("Panel", (0.05, 0.05, 0.05))
stripes = image("PanelStripes", 32, lambda x, y: (1.0, 0.6, 0.3, 1.0) if (x // 4) % 2 == 0 else (0.3, 0.6, 1.0, 1.0))
textured(panel_m, stripes, "Emission")
panel_m.node_tree.nodes["Principled BSDF"].inputs["Emission Strength"].default_value = 12.0
bpy.ops.mesh.primitive_plane_add(size=1.0, location=(0.2, 2.49, 1.6), rotation=(math.radians(90), 0, math.radians(180)))
panel = bpy.context.active_object
panel.name = "Panel"
panel.scale = (1.4, 0.5, 1.0)
panel.data.materials.append(panel_m)

spot = bpy.data.lights.new("Spot", "SPOT")
spot.energy = 800.0
spot.spot_size = math.radians(50)
spot.spot_blend = 0.3
spot.shadow_soft_size = 0.0
sp = bpy.data.objects.new("Spot", spot)
bpy.context.scene.collection.objects.link(sp)
sp.location = (0.5, 0.6, 2.8)
# Down and towards the west wall through the grille, off every axis.
sp.rotation_euler = (math.radians(55), 0, math.radians(70))
pt = bpy.data.lights.new("Lamp", "POINT")
pt.energy = 150.0
pt.shadow_soft_size = 0.0
po = bpy.data.objects.new("Lamp", pt)
bpy.context.scene.collection.objects.link(po)
po.location = (1.6, -0.8, 2.3)

export(out, "Workshop.glb")
