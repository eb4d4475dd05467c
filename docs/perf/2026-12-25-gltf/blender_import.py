"""Run as `blender -b --python blender_import.py -- FILE.gltf OUT.png|- [SAMPLES]`: imports a
glTF with Blender's own importer, prints each material's Principled BSDF inputs (what the
importer made of the glTF material) and each light's strength, then renders the file's camera
with Cycles. The importer turns lux into W/m² at 683 lm/W; for the render each light's strength
is put back to the file's value, which shows a white Lambertian surface under E lux at E/pi,
as whitted and glTF viewers do (docs/gltf.md, "Lights")."""
import sys
import bpy

import numpy

# Debian 12's Blender 3.4 importer uses `numpy.bool`, which Debian's NumPy 1.24 no longer has.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

argv = sys.argv[sys.argv.index("--") + 1:]
path, out = argv[0], argv[1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
print("material\tbase_colour\tmetallic\troughness\ttransmission\tior")
for m in bpy.data.materials:
    if not m.use_nodes:
        continue
    p = next((n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if p is None:
        continue
    i = p.inputs
    bc = tuple(round(x, 4) for x in i["Base Color"].default_value[:3])
    print(f"{m.name}\t{bc}\t{i['Metallic'].default_value:.4f}\t{i['Roughness'].default_value:.4f}\t"
          f"{i['Transmission'].default_value:.4f}\t{i['IOR'].default_value:.4f}")
for l in bpy.data.lights:
    print(f"light\t{l.name}\t{l.type}\timported energy {l.energy:.4f}")
    l.energy *= 683.0
if out == "-":
    sys.exit(0)
scene = bpy.context.scene
cams = [o for o in scene.objects if o.type == "CAMERA"]
if cams:
    scene.camera = cams[0]
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = int(argv[2]) if len(argv) > 2 else 32
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = 400, 300
scene.render.filepath = out
scene.view_settings.view_transform = "Standard"
world = bpy.data.worlds.new("black")
world.color = (0, 0, 0)
scene.world = world
bpy.ops.render.render(write_still=True)
