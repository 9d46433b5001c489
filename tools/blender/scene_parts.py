# The parts the scene scripts build with (make_gallery_scene.py, make_workshop_scene.py):
# Principled materials with Blender's defaults turned towards a matte surface, boxes of a
# given size with their scale applied, smooth shading, and the exporter's call in its default
# (physical) light units. Imported by scripts run as `blender -b --python SCRIPT`, which put
# their own folder on the path first.
import argparse
import os
import sys

import bpy


def start():
    """The `--out DIR` after Blender's `--` (made if missing), with Blender reset to an empty
    scene: how every scene script begins. Returns DIR."""
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    out = ap.parse_args(argv).out
    os.makedirs(out, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return out


def material(name, rgb, emission=None, strength=1.0):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.9
    bsdf.inputs["Specular"].default_value = 0.2
    if emission:
        bsdf.inputs["Emission"].default_value = (*emission, 1.0)
        bsdf.inputs["Emission Strength"].default_value = strength
    return m


def box(name, centre, size, mat):
    bpy.ops.mesh.primitive_cube_add(location=centre)
    o = bpy.context.active_object
    o.name = name
    o.scale = (size[0] / 2, size[1] / 2, size[2] / 2)
    bpy.ops.object.transform_apply(scale=True)
    o.data.materials.append(mat)
    return o


def smooth(o, mat):
    o.data.materials.append(mat)
    for p in o.data.polygons:
        p.use_smooth = True
    return o


def export(out_dir, name):
    path = os.path.join(out_dir, name)
    bpy.ops.export_scene.gltf(filepath=path, export_format="GLB", export_lights=True, export_apply=True)
    print("WROTE", path)
