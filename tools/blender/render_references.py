# Cycles references for kiln's `--view lightmap`: E/pi seen through a fixed camera.
#
#   blender -b --python-exit-code 1 --python render_references.py -- \
#       --refs ../../assets/references/references.json --name LampTable-table \
#       [--samples N] [--seed S] [--out FILE.pfm] [--materials lambert|principled]
#
# For one entry of references.json (scene .glb, camera eye/target/fov in glTF coordinates,
# image size, samples, and optionally objects to add: [{"scene": .glb, "at": [x, y, z]}],
# as kiln render --add FILE@X,Y,Z places them) this imports the scene's .glb with Blender's glTF importer, makes it
# what kiln bakes, and renders with Cycles on the CPU:
#   - every material becomes a Lambert Diffuse BSDF (roughness 0) with the glTF base colour
#     (factor or texture), plus its emission; camera rays see it white (the Diffuse passes
#     divide by the colour: black texels would read 0), bounces see its colour; with
#     --materials principled the importer's Principled BSDF is kept (to measure what the
#     choice changes);
#   - the world is black (the factory world is grey); lights get a zero radius (the importer
#     leaves Blender's 0.25 m default) and suns a zero angle;
#   - no sample clamping (Cycles 3.x clamps indirect samples at 10 by default), no
#     denoising, no adaptive sampling, 32 diffuse bounces;
#   - the camera: glTF (x, y, z) is Blender (x, -z, y); the field of view is vertical
#     (sensor fit VERTICAL), as kiln's --fov-y; a box pixel filter one pixel wide.
# The Diffuse Direct + Diffuse Indirect passes exclude the surface's colour: E/pi for a
# Lambert surface, in Blender's radiometric units (kiln reads the exported photometric lights,
# so its E/pi is 683 times these). Writes
#   OUT.pfm       E/pi, RGB float32, little-endian, rows bottom to top
#   OUT.direct.pfm  the same of the direct light alone (Diffuse Direct)
#   OUT.mask.pgm  0 background, 255 surface, 128 emitter (Emit pass > 0), 64 partly covered
#   OUT.json      settings, render time, Blender version
import argparse
import json
import math
import os
import sys
import time

import bpy
import numpy
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_parts import cycles, render_passes  # noqa: E402

numpy.bool = bool  # Blender 3.4's glTF importer uses np.bool, which numpy 1.24 removed

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--refs", required=True, help="references.json")
ap.add_argument("--name", required=True, help="which reference in it")
ap.add_argument("--samples", type=int, help="default: the file's")
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--out", help="output path without extension (default: beside references.json)")
ap.add_argument("--materials", default="lambert", choices=["lambert", "principled"])
ap.add_argument("--threads", type=int, default=0)
ap.add_argument("--hide", action="append", default=[], help="diagnosis: leave this object out (repeatable)")
ap.add_argument("--emission-scale", type=float, default=1.0, help="diagnosis: multiply every emission strength")
ap.add_argument("--black-back", action="append", default=[], help="diagnosis: this material's back faces reflect nothing (repeatable)")
args = ap.parse_args(argv)

refs_path = os.path.abspath(args.refs)
refs = json.load(open(refs_path))
ref = next(r for r in refs["references"] if r["name"] == args.name)
root = os.path.dirname(refs_path)
glb = os.path.normpath(os.path.join(root, ref["scene"]))
samples = args.samples or ref["samples"]
out = args.out or os.path.join(root, ref["name"])
width, height = ref["size"]

bpy.ops.wm.read_factory_settings(use_empty=True)
t0 = time.time()
bpy.ops.import_scene.gltf(filepath=glb)
scene = bpy.context.scene
# Objects the entry adds (as kiln render --add does): another .glb, its roots moved by `at`.
for extra in ref.get("add", []):
    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=os.path.normpath(os.path.join(root, extra["scene"])))
    x, y, z = extra["at"]
    for o in set(bpy.data.objects) - before:
        if o.parent is None:
            o.location = o.location + Vector((x, -z, y))

world = bpy.data.worlds.new("Black")
world.use_nodes = True
bg = world.node_tree.nodes["Background"]
bg.inputs["Color"].default_value = (0, 0, 0, 1)
bg.inputs["Strength"].default_value = 0.0
scene.world = world

for name in args.hide:
    bpy.data.objects.remove(bpy.data.objects[name])

for light in bpy.data.lights:
    light.shadow_soft_size = 0.0
    if light.type == "SUN":
        light.angle = 0.0


def lambert(mat):
    """Replace the importer's Principled BSDF by Diffuse (roughness 0) + Emission."""
    nt = mat.node_tree
    pbr = next((n for n in nt.nodes if n.type == "BSDF_PRINCIPLED"), None)
    out_node = next(n for n in nt.nodes if n.type == "OUTPUT_MATERIAL")
    if pbr is None:
        return
    dif = nt.nodes.new("ShaderNodeBsdfDiffuse")
    dif.inputs["Roughness"].default_value = 0.0
    base = pbr.inputs["Base Color"]
    if base.is_linked:
        nt.links.new(base.links[0].from_socket, dif.inputs["Color"])
    else:
        dif.inputs["Color"].default_value = base.default_value
    # Seen from the camera the surface is white: the Diffuse passes divide the light by the
    # surface colour, which leaves black where the albedo is 0 (a texture's black letters);
    # white there gives E/pi itself. Bounces still see the real colour.
    white = nt.nodes.new("ShaderNodeBsdfDiffuse")
    white.inputs["Roughness"].default_value = 0.0
    white.inputs["Color"].default_value = (1, 1, 1, 1)
    path = nt.nodes.new("ShaderNodeLightPath")
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
    nt.links.new(dif.outputs["BSDF"], mix.inputs[1])
    nt.links.new(white.outputs["BSDF"], mix.inputs[2])
    # A normal map (the importer's Normal Map node, tangent space, MikkTSpace tangents)
    # shades both as it shades the Principled BSDF.
    normal = pbr.inputs["Normal"]
    if normal.is_linked:
        for d in (dif, white):
            nt.links.new(normal.links[0].from_socket, d.inputs["Normal"])
    shader = mix.outputs["Shader"]
    if mat.name in args.black_back:
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        black = nt.nodes.new("ShaderNodeBsdfDiffuse")
        black.inputs["Color"].default_value = (0, 0, 0, 1)
        back = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(geo.outputs["Backfacing"], back.inputs["Fac"])
        nt.links.new(shader, back.inputs[1])
        nt.links.new(black.outputs["BSDF"], back.inputs[2])
        shader = back.outputs["Shader"]
    # Alpha-clipped materials (glTF MASK) let light and camera rays through where they are
    # cut, alpha-blended ones (BLEND) in proportion to 1 - alpha, as the Principled BSDF does.
    alpha = pbr.inputs["Alpha"]
    if mat.blend_method in ("CLIP", "BLEND") and (alpha.is_linked or alpha.default_value < 1.0):
        cut = nt.nodes.new("ShaderNodeMixShader")
        if alpha.is_linked and mat.blend_method == "CLIP":
            kept = nt.nodes.new("ShaderNodeMath")
            kept.operation = "GREATER_THAN"
            nt.links.new(alpha.links[0].from_socket, kept.inputs[0])
            kept.inputs[1].default_value = mat.alpha_threshold
            nt.links.new(kept.outputs["Value"], cut.inputs["Fac"])
        elif alpha.is_linked:
            nt.links.new(alpha.links[0].from_socket, cut.inputs["Fac"])
        elif mat.blend_method == "CLIP":
            cut.inputs["Fac"].default_value = float(alpha.default_value > mat.alpha_threshold)
        else:
            cut.inputs["Fac"].default_value = alpha.default_value
        clear = nt.nodes.new("ShaderNodeBsdfTransparent")
        nt.links.new(clear.outputs["BSDF"], cut.inputs[1])
        nt.links.new(shader, cut.inputs[2])
        shader = cut.outputs["Shader"]
    em_col, em_str = pbr.inputs["Emission"], pbr.inputs["Emission Strength"]
    emits = em_col.is_linked or (max(em_col.default_value[:3]) > 0 and em_str.default_value > 0)
    if emits:
        em = nt.nodes.new("ShaderNodeEmission")
        if em_col.is_linked:
            nt.links.new(em_col.links[0].from_socket, em.inputs["Color"])
        else:
            em.inputs["Color"].default_value = em_col.default_value
        em.inputs["Strength"].default_value = em_str.default_value * args.emission_scale
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(shader, add.inputs[0])
        nt.links.new(em.outputs["Emission"], add.inputs[1])
        shader = add.outputs["Shader"]
    nt.links.new(shader, out_node.inputs["Surface"])


if args.materials == "lambert":
    for mat in bpy.data.materials:
        if mat.use_nodes:
            lambert(mat)


def blender(v):
    x, y, z = v
    return Vector((x, -z, y))


cam_data = bpy.data.cameras.new("RefCam")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = math.radians(ref["fov_y"])
cam_data.clip_start = 0.01
cam = bpy.data.objects.new("RefCam", cam_data)
scene.collection.objects.link(cam)
eye, target = blender(ref["eye"]), blender(ref["target"])
cam.location = eye
cam.rotation_euler = (target - eye).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam

cycles(scene, samples, args.seed, width, height)
if args.threads:
    scene.render.threads_mode = "FIXED"
    scene.render.threads = args.threads

vl = scene.view_layers[0]
vl.use_pass_diffuse_direct = True
vl.use_pass_diffuse_indirect = True
vl.use_pass_emit = True

setup_s = time.time() - t0
passes, render_s = render_passes(scene, ["DiffDir", "DiffInd", "Emit", "Alpha"], width, height)


def read(name):
    return passes[name]


direct = read("DiffDir")[:, :, :3]
diff = direct + read("DiffInd")[:, :, :3]
emit = read("Emit")[:, :, :3].max(axis=2)
alpha = read("Alpha")[:, :, 0]

# Rows as Blender holds them: bottom first, which is PFM's order.
with open(out + ".pfm", "wb") as f:
    f.write(f"PF\n{width} {height}\n-1.0\n".encode())
    f.write(diff.astype("<f4").tobytes())
# The direct light alone (Diffuse Direct), for kiln's unbaked frames, whose light is direct.
with open(out + ".direct.pfm", "wb") as f:
    f.write(f"PF\n{width} {height}\n-1.0\n".encode())
    f.write(direct.astype("<f4").tobytes())
mask = numpy.full((height, width), 64, dtype=numpy.uint8)
mask[alpha > 0.999] = 255
mask[alpha < 0.001] = 0
mask[emit > 0.0] = 128
with open(out + ".mask.pgm", "wb") as f:
    f.write(f"P5\n{width} {height}\n255\n".encode())
    f.write(mask[::-1].tobytes())  # PGM rows start at the top

info = {
    "name": ref["name"],
    "scene": ref["scene"],
    "eye": ref["eye"],
    "target": ref["target"],
    "fov_y": ref["fov_y"],
    "size": [width, height],
    "samples": samples,
    "seed": args.seed,
    "materials": args.materials,
    "hidden": args.hide,
    "emission_scale": args.emission_scale,
    "black_back": args.black_back,
    "render_s": round(render_s, 1),
    "setup_s": round(setup_s, 1),
    "threads": scene.render.threads,
    "blender": bpy.app.version_string,
    "mean_e_over_pi": float(diff[alpha > 0.999].mean()) if (alpha > 0.999).any() else 0.0,
}
with open(out + ".json", "w") as f:
    json.dump(info, f, indent=1)
print("KILN-REF", json.dumps(info))
