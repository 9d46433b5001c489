# Builds NormalWall.glb, a held-out scene for normal maps under baked and dynamic light
# (issue 27), exported with Blender's own glTF exporter in its default (physical) light units
# and WITHOUT the TANGENT attribute (export_tangents off), so kiln makes MikkTSpace tangents as
# Blender does: a 4 x 2.4 m wall and a 0.45 m sphere, both normal-mapped with a generated
# map of round bumps, on a plain floor, under one spot light that rakes across the wall from
# its side (the light meets the wall at about 15 degrees above its plane, where bumps show
# most), and nothing else (a black world). The maps' slopes stay where Cycles and glTF agree
# (below).
#
#   blender -b --python-exit-code 1 --python make_normalmap_scene.py -- --out DIR
import math
import os
import sys

import bpy
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import box, export, material, smooth, start  # noqa: E402

out = start()

SIZE = 128
BUMPS = 4  # bumps across the image
# Height-field slopes: the wall's normals tilt up to 27 degrees, the ball's up to 17. Cycles
# bends a mapped normal back towards the surface's wherever the view's mirror direction about
# it would go below the surface (ensure_valid_reflection), which flattens the bumps' peaks
# (to half their light under a raking spot, tried at 42 degrees) where glTF's normal map has
# no such rule; the slopes keep 2 x tilt + the view's angle off the normal under 90 degrees on
# the wall, and on the ball everywhere but near its rim (which the comparison leaves out).
WALL_SLOPE = 0.5
BALL_SLOPE = 0.3


def bump_map(name, slope):
    """A tangent-space normal map (glTF's: +X right, +Y up the image) of a height field
    h = slope sin(2 pi k u) sin(2 pi k v) / (2 pi k): round bumps and dents."""
    img = bpy.data.images.new(name, width=SIZE, height=SIZE, alpha=False)
    img.colorspace_settings.name = "Non-Color"
    px = []
    # Blender's pixel rows start at the bottom of the image, where v = 0 (Blender's UV
    # origin), so +Y of the normal is +v here as the tangent frame's bitangent is.
    for y in range(SIZE):
        for x in range(SIZE):
            u, v = (x + 0.5) / SIZE, (y + 0.5) / SIZE
            a, b = 2 * math.pi * BUMPS * u, 2 * math.pi * BUMPS * v
            dx, dy = slope * math.cos(a) * math.sin(b), slope * math.sin(a) * math.cos(b)
            n = (-dx, -dy, 1.0)
            ln = math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
            px.extend([n[0] / ln * 0.5 + 0.5, n[1] / ln * 0.5 + 0.5, n[2] / ln * 0.5 + 0.5, 1.0])
    img.pixels = px
    img.file_format = "PNG"
    img.pack()
    return img


def normal_mapped(m, img):
    nodes, links = m.node_tree.nodes, m.node_tree.links
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = img
    nm = nodes.new("ShaderNodeNormalMap")
    nm.space = "TANGENT"
    links.new(tex.outputs["Color"], nm.inputs["Color"])
    links.new(nm.outputs["Normal"], nodes["Principled BSDF"].inputs["Normal"])
    return m


# Blender axes: Z up. The wall stands along x at y = 1, facing -y (towards the camera).
wall_m = normal_mapped(material("BumpyWall", (0.7, 0.7, 0.7)), bump_map("Bumps", WALL_SLOPE))
ball_m = normal_mapped(material("BumpyBall", (0.6, 0.6, 0.65)), bump_map("Dimples", BALL_SLOPE))
floor_m = material("Floor", (0.5, 0.5, 0.5))
box("Floor", (0, -0.5, -0.05), (5.0, 3.4, 0.1), floor_m)
bpy.ops.mesh.primitive_plane_add(size=1.0, location=(0, 1.0, 1.2), rotation=(math.radians(90), 0, 0))
wall = bpy.context.active_object
wall.name = "Wall"
wall.scale = (4.0, 2.4, 1.0)
bpy.ops.object.transform_apply(scale=True, rotation=True)
# A plane faces +z, turned +90 about x it faces -y: towards the room.
wall.data.materials.append(wall_m)
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.45, location=(0.5, 0.1, 0.45), segments=48, ring_count=24)
smooth(bpy.context.active_object, ball_m).name = "Ball"

spot = bpy.data.lights.new("Rake", "SPOT")
spot.energy = 400.0
spot.spot_size = math.radians(100)
spot.spot_blend = 0.3
spot.shadow_soft_size = 0.0
sp = bpy.data.objects.new("Rake", spot)
bpy.context.scene.collection.objects.link(sp)
# At the wall's left end, 0.45 m in front of it, pointing right along the wall and a little
# towards it: light on the wall arrives at grazing angles.
sp.location = (-2.6, 0.55, 1.5)
# A light points along its -Z.
sp.rotation_euler = Vector((3.0, 0.35, -0.55)).to_track_quat("-Z", "Y").to_euler()

bpy.ops.export_scene.gltf(
    filepath=os.path.join(out, "NormalWall.glb"), export_format="GLB", export_lights=True, export_apply=True, export_tangents=False
)
print("WROTE", os.path.join(out, "NormalWall.glb"))
