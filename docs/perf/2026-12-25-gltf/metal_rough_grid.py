#!/usr/bin/env python3
"""Writes metal_rough_grid.gltf: 5 x 5 UV spheres, metalness rising left to right and
roughness top to bottom (gold base colour), on a grey floor, with a camera and a sun: the
material table's test scene, for whitted and for Blender's glTF importer alike."""
import base64, json, math, struct, sys

def sphere(n=24):
    pos, nrm, idx = [], [], []
    for i in range(n + 1):
        th = math.pi * i / n
        for j in range(2 * n + 1):
            ph = 2 * math.pi * j / (2 * n)
            p = (math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph))
            pos.append(tuple(0.4 * c for c in p)); nrm.append(p)
    w = 2 * n + 1
    for i in range(n):
        for j in range(2 * n):
            a, b = i * w + j, (i + 1) * w + j
            idx += [a, a + 1, b, b, a + 1, b + 1]
    return pos, nrm, idx

pos, nrm, idx = sphere()
floor = [(-3.5, -0.45, -3.5), (3.5, -0.45, -3.5), (3.5, -0.45, 3.5), (-3.5, -0.45, 3.5)]
fidx = [0, 2, 1, 0, 3, 2]
def f32(vs): return b"".join(struct.pack("<3f", *v) for v in vs)
def u32(vs): return struct.pack("<%dI" % len(vs), *vs)
chunks = [f32(pos), f32(nrm), u32(idx), f32(floor), f32([(0, 1, 0)] * 4), u32(fidx)]
views, off = [], 0
for c in chunks:
    views.append({"buffer": 0, "byteOffset": off, "byteLength": len(c)}); off += len(c)
buf = b"".join(chunks)
lo = lambda vs: [min(v[i] for v in vs) for i in range(3)]
hi = lambda vs: [max(v[i] for v in vs) for i in range(3)]
acc = [
    {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo(pos), "max": hi(pos)},
    {"bufferView": 1, "componentType": 5126, "count": len(nrm), "type": "VEC3"},
    {"bufferView": 2, "componentType": 5125, "count": len(idx), "type": "SCALAR"},
    {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3", "min": lo(floor), "max": hi(floor)},
    {"bufferView": 4, "componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 5, "componentType": 5125, "count": 6, "type": "SCALAR"},
]
materials, meshes, nodes = [], [], []
for r in range(5):
    for m in range(5):
        materials.append({"name": f"m{m}_r{r}", "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 0.766, 0.336, 1.0], "metallicFactor": m / 4, "roughnessFactor": r / 4}})
        meshes.append({"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": len(materials) - 1}]})
        nodes.append({"mesh": len(meshes) - 1, "translation": [(m - 2) * 1.0, 0.0, (r - 2) * 1.0]})
materials.append({"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0.0, "roughnessFactor": 1.0}})
meshes.append({"primitives": [{"attributes": {"POSITION": 3, "NORMAL": 4}, "indices": 5, "material": len(materials) - 1}]})
nodes.append({"name": "floor", "mesh": len(meshes) - 1})
# Camera above and in front, looking down at the grid; a sun from the upper left.
def look(eye, at):
    f = [a - e for a, e in zip(at, eye)]; l = math.sqrt(sum(x * x for x in f)); f = [x / l for x in f]
    pitch = math.asin(f[1]); return [math.sin(pitch / 2), 0, 0, math.cos(pitch / 2)]
nodes.append({"name": "camera", "camera": 0, "translation": [0, 4.2, 5.2], "rotation": look([0, 4.2, 5.2], [0, 0, 0])})
nodes.append({"name": "sun", "rotation": [-0.4082483, -0.4082483, 0.0, 0.8164966], "extensions": {"KHR_lights_punctual": {"light": 0}}})
doc = {"asset": {"version": "2.0", "generator": "whitted docs/perf metal_rough_grid.py"},
       "extensionsUsed": ["KHR_lights_punctual"],
       "extensions": {"KHR_lights_punctual": {"lights": [{"type": "directional", "name": "sun", "intensity": 3.0}]}},
       "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes,
       "cameras": [{"type": "perspective", "perspective": {"yfov": 0.75, "aspectRatio": 4 / 3, "znear": 0.1}}],
       "materials": materials, "meshes": meshes, "accessors": acc, "bufferViews": views,
       "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}]}
json.dump(doc, open(sys.argv[1] if len(sys.argv) > 1 else "metal_rough_grid.gltf", "w"))
