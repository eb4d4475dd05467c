# The acne scene: a two-triangle 8x8 floor under a unit sphere, two directional lights, direct
# light only, everything scaled by SCALE and moved SHIFT along x. Usage: scene.py SCALE SHIFT NAME
import sys
s = float(sys.argv[1]); shift = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
name = sys.argv[3]
def P(x,y,z): return (x*s+shift, y*s, z*s)
v = [P(-4,0,-4), P(4,0,-4), P(4,0,4), P(-4,0,4)]
with open(f"{name}.obj","w") as f:
    for p in v: f.write("v %r %r %r\n" % p)
    f.write("f 1 3 2\nf 1 4 3\n")
c = P(0,1,0); cam = P(0,2.5,6); la = P(0,0.5,0)
open(f"{name}.toml","w").write(f"""
[camera]
position = [{cam[0]!r}, {cam[1]!r}, {cam[2]!r}]
look_at = [{la[0]!r}, {la[1]!r}, {la[2]!r}]
fov = 40.0
[render]
width = 320
height = 240
max_depth = 0
ambient = 0.0
background = [0.0, 0.0, 0.0]
[[lights]]
kind = "directional"
direction = [0.5, -1.0, -0.3]
intensity = 0.7
[[lights]]
kind = "directional"
direction = [-0.6, -0.8, 0.2]
intensity = 0.3
[materials.m]
kd = 0.8
[[objects]]
kind = "mesh"
path = "{name}.obj"
material = "m"
[[objects]]
kind = "sphere"
center = [{c[0]!r}, {c[1]!r}, {c[2]!r}]
radius = {s!r}
material = "m"
""")
