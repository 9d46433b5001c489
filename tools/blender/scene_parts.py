# The parts the scene scripts build with (make_gallery_scene.py, make_workshop_scene.py):
# Principled materials with Blender's defaults turned towards a matte surface, boxes of a
# given size with their scale applied, smooth shading, the exporter's call in its default
# (physical) light units, and the Cycles settings and pass read-back the references share
# (render_references.py, make_mirror_scene.py). Imported by scripts run as `blender -b --python SCRIPT`, which put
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


def cycles(scene, samples, seed, width, height):
    """Cycles on the CPU as every reference renders: no adaptive sampling, no denoising, no
    sample clamping (Cycles 3.x clamps indirect samples at 10 by default), 32 bounces, a box
    pixel filter one pixel wide, a transparent film, the Standard view transform."""
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = samples
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.seed = seed
    cy.max_bounces = 32
    cy.diffuse_bounces = 32
    cy.glossy_bounces = 32
    cy.transmission_bounces = 0
    # Through alpha-clipped cut-outs and alpha-blended surfaces.
    cy.transparent_max_bounces = 16
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.pixel_filter_type = "BOX"
    cy.filter_width = 1.0
    cy.caustics_reflective = True
    cy.caustics_refractive = True
    scene.render.film_transparent = True
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"


def render_passes(scene, names, width, height):
    """Renders `scene` with the compositor writing each pass in `names` (render layer output
    names: "DiffDir", "GlossInd", "Alpha", ...) as its own float EXR, which bpy reads back.
    Returns ({name: float32 array (height, width, 4), rows bottom first}, render seconds)."""
    import tempfile
    import time

    import numpy

    scene.use_nodes = True
    nt = scene.node_tree
    nt.nodes.clear()
    rl = nt.nodes.new("CompositorNodeRLayers")
    fo = nt.nodes.new("CompositorNodeOutputFile")
    tmp = tempfile.mkdtemp(prefix="kiln-cycles-")
    fo.base_path = tmp
    fo.format.file_format = "OPEN_EXR"
    fo.format.color_depth = "32"
    fo.format.exr_codec = "ZIP"
    fo.file_slots.clear()
    for name in names:
        fo.file_slots.new(name)
        nt.links.new(rl.outputs[name], fo.inputs[name])
    nt.nodes.new("CompositorNodeComposite")
    scene.frame_set(1)
    t = time.time()
    bpy.ops.render.render(write_still=False)
    seconds = time.time() - t
    out = {}
    for name in names:
        path = os.path.join(tmp, f"{name}0001.exr")
        img = bpy.data.images.load(path)
        img.colorspace_settings.name = "Non-Color"
        out[name] = numpy.array(img.pixels[:], dtype=numpy.float32).reshape(height, width, 4)
        bpy.data.images.remove(img)
        os.remove(path)
    os.rmdir(tmp)
    return out, seconds
