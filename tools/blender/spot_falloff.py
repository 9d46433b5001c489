# Measures Cycles' spot light cone, for kiln's Blender spot falloff (kiln-bake's light.rs
# test reads the result): a spot of 1000 W and zero radius 1 m above an 8 m Lambert floor,
# pointing down, a black world, direct light only; the floor's Diffuse Direct pass (E/pi)
# along a line from the spot's foot, seen top-down through an orthographic camera (1 cm
# pixels), divided by what a 1000 W point light gives there, (1000 / 4 pi) cos^3 / pi.
#
#   blender -b --python spot_falloff.py -- SIZE_DEG BLEND
#
# prints a line "KILN-SPOT {json}"; assets/references/spot-falloff.json holds the lines for
# (60, 0.25) and (90, 0.6) under "measurements".
import bpy, math, os, sys, tempfile, numpy, json
argv = sys.argv[sys.argv.index("--") + 1:]
size_deg, blend = float(argv[0]), float(argv[1])
bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
bpy.ops.mesh.primitive_plane_add(size=8, location=(0, 0, 0))
m = bpy.data.materials.new("w"); m.use_nodes = True
nt = m.node_tree; nt.nodes.clear()
d = nt.nodes.new("ShaderNodeBsdfDiffuse"); d.inputs["Roughness"].default_value = 0
o = nt.nodes.new("ShaderNodeOutputMaterial"); nt.links.new(d.outputs[0], o.inputs[0])
bpy.context.active_object.data.materials.append(m)
w = bpy.data.worlds.new("b"); w.use_nodes = True; w.node_tree.nodes["Background"].inputs["Strength"].default_value = 0; sc.world = w
L = bpy.data.lights.new("S", "SPOT"); L.energy = 1000; L.spot_size = math.radians(size_deg); L.spot_blend = blend; L.shadow_soft_size = 0
lo = bpy.data.objects.new("S", L); sc.collection.objects.link(lo); lo.location = (0, 0, 1)
cd = bpy.data.cameras.new("c"); cd.type = "ORTHO"; cd.ortho_scale = 4.0
co = bpy.data.objects.new("c", cd); sc.collection.objects.link(co); co.location = (0, 0, 5); sc.camera = co
sc.render.engine = "CYCLES"; sc.cycles.samples = 4; sc.cycles.use_denoising = False; sc.cycles.max_bounces = 0
sc.render.resolution_x = 400; sc.render.resolution_y = 4; sc.render.resolution_percentage = 100
sc.cycles.pixel_filter_type = "BOX"; sc.cycles.filter_width = 0.01
vl = sc.view_layers[0]; vl.use_pass_diffuse_direct = True
sc.use_nodes = True; t = sc.node_tree; t.nodes.clear()
rl = t.nodes.new("CompositorNodeRLayers"); fo = t.nodes.new("CompositorNodeOutputFile")
tmp = tempfile.mkdtemp(); fo.base_path = tmp; fo.format.file_format = "OPEN_EXR"; fo.format.color_depth = "32"
fo.file_slots.clear(); fo.file_slots.new("DiffDir"); t.links.new(rl.outputs["DiffDir"], fo.inputs[0])
t.nodes.new("CompositorNodeComposite")
bpy.ops.render.render(write_still=False)
img = bpy.data.images.load(os.path.join(tmp, "DiffDir0001.exr")); img.colorspace_settings.name = "Non-Color"
px = numpy.array(img.pixels[:]).reshape(4, 400, 4)[1, :, 0]
# pixel i centre x = -2 + (i + 0.5) * 0.01; keep x >= 0
out = []
for i in range(200, 400, 2):
    x = -2 + (i + 0.5) * 0.01
    th = math.atan(x)
    point = 1000 / (4 * math.pi) * math.cos(th) ** 3 / math.pi  # E/pi of a point light
    out.append((round(math.degrees(th), 3), float(px[i]) / point))
print("KILN-SPOT", json.dumps({"size_deg": size_deg, "blend": blend, "ratio_by_angle": out}))
