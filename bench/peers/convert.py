#!/usr/bin/env python3
"""Turns a whitted scene (TOML) into an equivalent POV-Ray 3.7 scene and a Mitsuba 3 scene.

Usage: convert.py SCENE.toml OUT_DIR
Writes OUT_DIR/scene.pov (with OUT_DIR/mesh<k>.inc, each OBJ as a POV-Ray mesh2) and
OUT_DIR/scene.xml (Mitsuba 3, OBJ files by reference), for one sample a pixel; and, for the
pictures' check against Mitsuba, OUT_DIR/check.toml (the whitted scene as Mitsuba's direct
integrator sees it: no ambient light, no highlights, no reflection, inverse-square lights) with
OUT_DIR/check.xml, its Mitsuba scene.

The subset it converts is what the side-by-side runs use: a pinhole camera; point lights
(constant, as whitted's default, or inverse-square); spheres, planes and OBJ meshes with
`translate`/`scale`; materials with ka, kd, ks, ns, kr and a checker on kd. Anything else exits
with status 2 and says what. Matching the pictures:
- POV-Ray is left-handed: every z is negated (the one reflection that keeps the image unmirrored),
  its camera angle is horizontal, and `assumed_gamma 1` keeps its arithmetic linear, as whitted's.
  Its finish is whitted's model term by term: ambient (as a share of the pigment), diffuse,
  phong-free `specular` with `roughness = 1/ns`, `reflection` (kr), no fresnel.
- Mitsuba 3 has no ambient and no Blinn term: its `direct` integrator shows the diffuse term and
  the shadows (a Lambertian reflectance rho returns rho/pi of the irradiance, so its light's
  intensity is whitted's times pi). Its picture is compared with whitted's at depth 0 with no
  ambient light (run.sh).
"""
import math
import os
import sys
import tomllib


def fail(msg):
    print(f"convert.py: {msg}", file=sys.stderr)
    sys.exit(2)


def rgb(v, default=(0.0, 0.0, 0.0)):
    if v is None:
        return tuple(default)
    if isinstance(v, (int, float)):
        return (float(v),) * 3
    if len(v) != 3:
        fail(f"colour {v!r} is not a number or three numbers")
    return tuple(float(x) for x in v)


DEFAULT_MATERIAL = {"ka": 0.7, "kd": 0.7}
KNOWN_MATERIAL_KEYS = {"ka", "kd", "ks", "ns", "kr", "checker"}


def material(scene, name):
    if name is None:
        m = DEFAULT_MATERIAL
    else:
        m = scene.get("materials", {}).get(name)
        if m is None:
            fail(f"material {name!r} is not defined")
    extra = set(m) - KNOWN_MATERIAL_KEYS
    if extra:
        fail(f"material {name!r}: {sorted(extra)} not supported by the converter")
    kd = rgb(m.get("kd"), (0.0, 0.0, 0.0))
    out = {
        "ka": rgb(m.get("ka"), kd),
        "kd": kd,
        "ks": rgb(m.get("ks")),
        "ns": float(m.get("ns", 1.0)),
        "kr": rgb(m.get("kr")),
        "checker": None,
    }
    if "checker" in m:
        c = m["checker"]
        out["checker"] = (rgb(c.get("kd")), float(c.get("size", 1.0)))
    return out


def read_obj(path):
    """Vertices and triangles (fans of polygons) of an OBJ's `v` and `f` lines."""
    verts, tris = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                _, x, y, z = line.split()[:4]
                verts.append((float(x), float(y), float(z)))
            elif line.startswith("f "):
                idx = []
                for tok in line.split()[1:]:
                    i = int(tok.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                for k in range(1, len(idx) - 1):
                    tris.append((idx[0], idx[k], idx[k + 1]))
    return verts, tris


def placement(obj):
    extra = set(obj) - {"kind", "path", "material", "translate", "scale", "center", "radius", "normal", "point"}
    if extra:
        fail(f"object {obj.get('path', obj['kind'])!r}: {sorted(extra)} not supported by the converter")
    t = obj.get("translate", [0.0, 0.0, 0.0])
    s = obj.get("scale", 1.0)
    s = (float(s),) * 3 if isinstance(s, (int, float)) else tuple(float(x) for x in s)
    return tuple(float(x) for x in t), s


def pov_vec(v):
    # Left-handed: z negated.
    return f"<{v[0]:.9g}, {v[1]:.9g}, {-v[2]:.9g}>"


def pov_rgb(c):
    return f"rgb <{c[0]:.6g}, {c[1]:.6g}, {c[2]:.6g}>"


def pov_texture(m, ambient_light):
    lum = lambda c: sum(c) / 3.0
    # POV-Ray's ambient is (ambient * pigment * ambient_light): as a share of the pigment.
    kd = m["kd"]
    amb = tuple((a * i / d) if d > 0 else 0.0 for a, i, d in zip(m["ka"], ambient_light, kd))
    if m["checker"] is not None:
        other, size = m["checker"]
        # Negating z moves each cell across a cell boundary (floor(-z) = -floor(z) - 1): the
        # colours swap to keep the pattern where whitted puts it.
        pig = f"pigment {{ checker color {pov_rgb(other)} color {pov_rgb(kd)} scale {size:.6g} }}"
        amb = (lum(m["ka"]) * lum(ambient_light) / max(lum(kd), 1e-6),) * 3
    else:
        pig = f"pigment {{ color {pov_rgb(kd)} }}"
    fin = (
        f"finish {{ ambient {pov_rgb(amb)} diffuse 1 brilliance 1 "
        f"specular {lum(m['ks']):.6g} roughness {1.0 / max(m['ns'], 1e-3):.6g} "
        f"reflection {{ {pov_rgb(m['kr'])} }} }}"
    )
    return f"texture {{ {pig} {fin} }}"


def write_pov(scene, base, out):
    cam = scene["camera"]
    r = scene.get("render", {})
    w, h = int(r.get("width", 640)), int(r.get("height", 480))
    ambient = rgb(r.get("ambient"), (0.1, 0.1, 0.1))
    background = rgb(r.get("background"))
    vfov = math.radians(float(cam.get("fov", 45)))
    hfov = math.degrees(2 * math.atan(math.tan(vfov / 2) * w / h))
    lines = [
        "#version 3.7;",
        "global_settings { assumed_gamma 1.0 ambient_light rgb <1, 1, 1> max_trace_level 6 }",
        f"background {{ color {pov_rgb(background)} }}",
        f"camera {{ perspective location {pov_vec(cam['position'])} right x*{w / h:.9g} up y "
        f"angle {hfov:.9g} look_at {pov_vec(cam['look_at'])} }}",
    ]
    for light in scene.get("lights", []):
        if light.get("kind", "point") != "point":
            fail(f"light kind {light.get('kind')!r} not supported by the converter")
        i = rgb(light.get("intensity", 1.0))
        fade = " fade_distance 1 fade_power 2" if light.get("falloff") == "inverse_square" else ""
        lines.append(f"light_source {{ {pov_vec(light['position'])} color {pov_rgb(i)}{fade} }}")
    for k, obj in enumerate(scene.get("objects", [])):
        m = material(scene, obj.get("material"))
        tex = pov_texture(m, ambient)
        kind = obj["kind"]
        t, s = placement(obj)
        if kind == "sphere":
            c = obj["center"]
            lines.append(f"sphere {{ {pov_vec(c)}, {float(obj['radius']):.9g} {tex} }}")
        elif kind == "plane":
            n = [float(x) for x in obj["normal"]]
            p = [float(x) for x in obj.get("point", [0, 0, 0])]
            ln = math.sqrt(sum(x * x for x in n))
            n = [x / ln for x in n]
            d = sum(a * b for a, b in zip(n, p))
            lines.append(f"plane {{ {pov_vec(n)}, {d:.9g} {tex} }}")
        elif kind == "mesh":
            verts, tris = read_obj(os.path.join(base, obj["path"]))
            inc = f"mesh{k}.inc"
            with open(os.path.join(out, inc), "w") as f:
                f.write(f"#declare Mesh{k} = mesh2 {{\n vertex_vectors {{ {len(verts)}")
                for v in verts:
                    f.write(f",\n<{v[0] * s[0] + t[0]:.7g},{v[1] * s[1] + t[1]:.7g},{-(v[2] * s[2] + t[2]):.7g}>")
                f.write(f"\n }}\n face_indices {{ {len(tris)}")
                for a, b, c in tris:
                    f.write(f",\n<{a},{b},{c}>")
                f.write("\n }\n}\n")
            lines.append(f'#include "{inc}"')
            lines.append(f"object {{ Mesh{k} {tex} }}")
        else:
            fail(f"object kind {kind!r} not supported by the converter")
    with open(os.path.join(out, "scene.pov"), "w") as f:
        f.write("\n".join(lines) + "\n")


def write_mitsuba(scene, base, out, name):
    cam = scene["camera"]
    r = scene.get("render", {})
    w, h = int(r.get("width", 640)), int(r.get("height", 480))
    fmt = lambda v: ", ".join(f"{float(x):.9g}" for x in v)
    col = lambda c: f'<rgb name="reflectance" value="{fmt(c)}"/>'
    x = [
        '<scene version="3.0.0">',
        '  <integrator type="direct"><integer name="emitter_samples" value="1"/>'
        '<integer name="bsdf_samples" value="0"/></integrator>',
        '  <sensor type="perspective">',
        f'    <float name="fov" value="{float(cam.get("fov", 45)):.9g}"/><string name="fov_axis" value="y"/>',
        f'    <transform name="to_world"><lookat origin="{fmt(cam["position"])}" target="{fmt(cam["look_at"])}" up="0, 1, 0"/></transform>',
        '    <sampler type="independent"><integer name="sample_count" value="1"/></sampler>',
        f'    <film type="hdrfilm"><integer name="width" value="{w}"/><integer name="height" value="{h}"/>'
        # PFM, not OpenEXR: Mitsuba 3.9's EXR writer can hang with one render thread.
        '<rfilter type="box"/><string name="pixel_format" value="rgb"/><string name="file_format" value="pfm"/></film>',
        "  </sensor>",
    ]
    for light in scene.get("lights", []):
        i = rgb(light.get("intensity", 1.0))
        # Mitsuba's point lights fall off with the square of the distance, as whitted's do with
        # `falloff = "inverse_square"` (what the check scene asks for).
        x.append(f'  <emitter type="point"><point name="position" value="{fmt(light["position"])}"/>'
                 f'<rgb name="intensity" value="{fmt([c * math.pi for c in i])}"/></emitter>')
    for k, obj in enumerate(scene.get("objects", [])):
        m = material(scene, obj.get("material"))
        kind = obj["kind"]
        t, s = placement(obj)
        plain = f'<bsdf type="diffuse">{col(m["kd"])}</bsdf>'
        if m["checker"] is not None and kind != "plane":
            fail("the Mitsuba conversion takes a checker only on a plane")
        if kind == "sphere":
            x.append(f'  <shape type="sphere"><point name="center" value="{fmt(obj["center"])}"/>'
                     f'<float name="radius" value="{float(obj["radius"]):.9g}"/>{plain}</shape>')
        elif kind == "plane":
            if [float(v) for v in obj["normal"]] != [0.0, 1.0, 0.0]:
                fail("the Mitsuba conversion takes only planes facing +y")
            y = float(obj.get("point", [0, 0, 0])[1])
            # A rectangle spans [-1, 1]^2 of its own xy with uv over [0, 1]^2: scaled by `half`,
            # turned to face +y. Mitsuba's checkerboard has 2x2 cells a unit of uv, so a cell of
            # `size` in the world takes uv scaled by half / size.
            half = 1000.0
            bsdf = plain
            if m["checker"] is not None:
                other, size = m["checker"]
                # Turned to face +y, the rectangle's v runs along -z: as for POV-Ray, the colours
                # swap to keep whitted's pattern.
                bsdf = (f'<bsdf type="diffuse"><texture type="checkerboard" name="reflectance">'
                        f'<rgb name="color0" value="{fmt(other)}"/><rgb name="color1" value="{fmt(m["kd"])}"/>'
                        f'<transform name="to_uv"><scale value="{half / size:.9g}"/></transform></texture></bsdf>')
            x.append(f'  <shape type="rectangle"><transform name="to_world"><scale value="{half}"/>'
                     f'<rotate x="1" angle="-90"/><translate value="0, {y:.9g}, 0"/></transform>{bsdf}</shape>')
        elif kind == "mesh":
            x.append(f'  <shape type="obj"><string name="filename" value="{os.path.abspath(os.path.join(base, obj["path"]))}"/>'
                     f'<transform name="to_world"><scale value="{fmt(s)}"/><translate value="{fmt(t)}"/></transform>'
                     f'{plain}</shape>')
        else:
            fail(f"object kind {kind!r} not supported by the converter")
    x.append("</scene>")
    with open(os.path.join(out, name), "w") as f:
        f.write("\n".join(x) + "\n")


def check_variant(scene, base):
    """The scene as Mitsuba's `direct` integrator renders it, for the pictures' check."""
    v = {k: (dict(x) if isinstance(x, dict) else list(x) if isinstance(x, list) else x) for k, x in scene.items()}
    v["render"] = dict(scene.get("render", {}), ambient=0.0, max_depth=0)
    # Inverse-square lights as bright where the camera looks as the scene's are.
    target = scene["camera"]["look_at"]
    v["lights"] = []
    for light in scene.get("lights", []):
        d2 = sum((a - b) ** 2 for a, b in zip(light["position"], target))
        i = [c * d2 for c in rgb(light.get("intensity", 1.0))]
        v["lights"].append(dict(light, intensity=i, falloff="inverse_square"))
    v["materials"] = {n: dict(m, ks=0.0) for n, m in scene.get("materials", {}).items()}
    v["materials"]["check_default"] = {"kd": DEFAULT_MATERIAL["kd"], "ks": 0.0}
    v["objects"] = []
    for obj in scene.get("objects", []):
        o = dict(obj)
        o.setdefault("material", "check_default")
        if "path" in o:
            o["path"] = os.path.join(base, o["path"])
        v["objects"].append(o)
    return v


def toml_value(x):
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, float)):
        return repr(x)
    if isinstance(x, str):
        return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(x, list):
        return "[" + ", ".join(toml_value(e) for e in x) + "]"
    if isinstance(x, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(e)}" for k, e in x.items()) + " }"
    fail(f"cannot write {x!r} as TOML")


def write_toml(scene, path):
    """The subset of TOML a whitted scene uses: tables, arrays of tables, inline values."""
    out = []
    for key, value in scene.items():
        if isinstance(value, dict) and key == "materials":
            for name, m in value.items():
                out.append(f"[materials.{name}]")
                out += [f"{k} = {toml_value(e)}" for k, e in m.items()]
        elif isinstance(value, dict):
            out.append(f"[{key}]")
            out += [f"{k} = {toml_value(e)}" for k, e in value.items()]
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            for item in value:
                out.append(f"[[{key}]]")
                out += [f"{k} = {toml_value(e)}" for k, e in item.items()]
        else:
            fail(f"top-level key {key!r} not supported by the converter")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    if len(sys.argv) != 3:
        fail("usage: convert.py SCENE.toml OUT_DIR")
    path, out = sys.argv[1], sys.argv[2]
    try:
        with open(path, "rb") as f:
            scene = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        fail(f"{path}: {e}")
    os.makedirs(out, exist_ok=True)
    base = os.path.dirname(os.path.abspath(path))
    write_pov(scene, base, out)
    write_mitsuba(scene, base, out, "scene.xml")
    check = check_variant(scene, base)
    write_toml(check, os.path.join(out, "check.toml"))
    write_mitsuba(check, base, out, "check.xml")


if __name__ == "__main__":
    main()
