#!/usr/bin/env python3
"""Writes bench/data/light_scene.gltf (+ .bin) and light_scene.json: the lit scene of the
lighting benchmark (bench/light_bench.cpp, scripts/blender/bake_light_scene.py).

Plain Python 3, no Blender needed; the output is deterministic, so running it again reproduces
the committed files byte for byte:  python3 scripts/blender/make_light_scene.py bench/data
With a second argument `light_grazing` it writes bench/data/light_grazing.* instead: a coarse
smooth sphere on a floor under a grazing sun (build_grazing), the smooth-receiver case of the
per-texel comparison with Cycles.

The scene (glTF world: +Y up, metres):
  floor   6 x 6 m at y = 0, albedo 0.8 grey
  wall    6 x 2.5 m along the back edge (z = -2), facing +Z, albedo (0.7, 0.7, 0.75)
  box_a   1 m cube standing on the floor, turned 20 degrees, red (0.8, 0.25, 0.2)
  box_b   0.7 x 1.6 x 0.7 m, blue (0.3, 0.5, 0.8), next to the wall
  sphere  r = 0.6 m, 48 x 24 segments, smooth normals, albedo 0.75
The boxes have no bottom faces (they stand on the floor and would be black). The wall, the
boxes and the floor make corners, so indirect light matters.

Lights (KHR_lights_punctual, glTF units, kiln's one to one):
  sun    directional, 3 lux, travelling along normalize(-0.4, -1, -0.5)
  lamp   point, 8 cd at (-0.3, 2.0, 0.8), range unset
  environment: uniform radiance (0.25, 0.30, 0.40) cd/m^2 (in light_scene.json, "env_color")
Blender equivalents (tests/data/golden/README.md, issue 6): sun strength S = 3 (W/m^2 = lux),
point light power P = 4 pi I = 100.53 W with radius 0, world background colour = the radiance,
strength 1. Blender's DIFFUSE bake with the color pass off stores E / pi; kiln's irradiance is E.

Lightmap UVs: TEXCOORD_1, one atlas for all objects, every face of a box, the floor, the wall
and the sphere (a latitude-longitude rectangle) a chart of its own, at least 8 texels of a
1024 atlas apart, none overlapping. TEXCOORD_0 holds the same UVs (glTF wants sets from 0).
"""
import json
import math
import os
import struct
import sys

MARGIN = 8.0 / 1024.0  # UV gap between charts and to the border


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def normalize(a):
    n = math.sqrt(dot(a, a))
    return [x / n for x in a]


def rot_y(p, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]]


class Chart:
    """A rectangle of w x h metres in chart space; local (s, t) in [0,1]^2 maps into the atlas."""

    def __init__(self, w, h):
        self.w, self.h = w, h
        self.x = self.y = 0.0
        self.scale = 1.0

    def uv(self, s, t):
        return [self.x + s * self.w * self.scale, self.y + t * self.h * self.scale]


def pack(charts):
    """Shelf packing, tallest first, at the largest scale that fits the unit square."""
    order = sorted(charts, key=lambda c: (-c.h, -c.w))

    def fits(scale, place):
        x, y, shelf = MARGIN, MARGIN, 0.0
        for c in order:
            w, h = c.w * scale, c.h * scale
            if x + w + MARGIN > 1.0:
                x, y, shelf = MARGIN, y + shelf + MARGIN, 0.0
            if x + w + MARGIN > 1.0 or y + h + MARGIN > 1.0:
                return False
            if place:
                c.x, c.y, c.scale = x, y, scale
            x += w + MARGIN
            shelf = max(shelf, h)
        return True

    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if fits(mid, False) else (lo, mid)
    assert fits(lo, True)
    return lo


class Mesh:
    def __init__(self, name, albedo):
        self.name, self.albedo = name, albedo
        self.pos, self.nrm, self.uv, self.idx = [], [], [], []
        self.charts = []

    def quad(self, corners, chart):
        """corners: 4 points counter-clockwise seen from the front; chart (s,t) = (0,0),(1,0),(1,1),(0,1)."""
        n = normalize(cross(sub(corners[1], corners[0]), sub(corners[3], corners[0])))
        base = len(self.pos)
        for p, st in zip(corners, [(0, 0), (1, 0), (1, 1), (0, 1)]):
            self.pos.append(p)
            self.nrm.append(n)
            self.uv.append((chart, st))
        self.idx += [base, base + 1, base + 2, base, base + 2, base + 3]
        self.charts.append(chart)


def box(name, albedo, center, size, turn_deg):
    m = Mesh(name, albedo)
    hx, hy, hz = size[0] / 2, size[1] / 2, size[2] / 2

    def P(x, y, z):
        q = rot_y([x, y, z], turn_deg)
        return [center[i] + q[i] for i in range(3)]

    # Faces seen from outside, counter-clockwise; (width, height) of each chart in metres.
    faces = [
        ([P(-hx, -hy, hz), P(hx, -hy, hz), P(hx, hy, hz), P(-hx, hy, hz)], size[0], size[1]),     # +Z
        ([P(hx, -hy, -hz), P(-hx, -hy, -hz), P(-hx, hy, -hz), P(hx, hy, -hz)], size[0], size[1]),  # -Z
        ([P(hx, -hy, hz), P(hx, -hy, -hz), P(hx, hy, -hz), P(hx, hy, hz)], size[2], size[1]),      # +X
        ([P(-hx, -hy, -hz), P(-hx, -hy, hz), P(-hx, hy, hz), P(-hx, hy, -hz)], size[2], size[1]),  # -X
        ([P(-hx, hy, hz), P(hx, hy, hz), P(hx, hy, -hz), P(-hx, hy, -hz)], size[0], size[2]),      # +Y
    ]
    for corners, w, h in faces:
        m.quad(corners, Chart(w, h))
    return m


def sphere(name, albedo, center, r, seg, rings):
    m = Mesh(name, albedo)
    chart = Chart(2 * math.pi * r, math.pi * r)
    m.charts.append(chart)
    grid = {}
    for j in range(rings + 1):          # j = 0 at the south pole (t = 0)
        theta = math.pi * j / rings
        for i in range(seg + 1):        # i = seg duplicates i = 0: the seam
            if j in (0, rings):
                s = (i + 0.5) / seg     # one pole vertex per segment, at its middle
                if i == seg:
                    continue
            else:
                s = i / seg
            phi = 2 * math.pi * i / seg if j not in (0, rings) else 2 * math.pi * (i + 0.5) / seg
            d = [math.sin(theta) * math.cos(phi), -math.cos(theta), -math.sin(theta) * math.sin(phi)]
            grid[(i, j)] = len(m.pos)
            m.pos.append([center[k] + r * d[k] for k in range(3)])
            m.nrm.append(d)
            m.uv.append((chart, (s, j / rings)))
    for j in range(rings):
        for i in range(seg):
            if j == 0:
                tri = [grid[(i, 0)], grid[(i + 1, 1)], grid[(i, 1)]]
                m.idx += fix_winding(m, tri)
            elif j == rings - 1:
                tri = [grid[(i, j)], grid[(i + 1, j)], grid[(i, rings)]]
                m.idx += fix_winding(m, tri)
            else:
                a, b, c, d = grid[(i, j)], grid[(i + 1, j)], grid[(i + 1, j + 1)], grid[(i, j + 1)]
                m.idx += fix_winding(m, [a, b, c]) + fix_winding(m, [a, c, d])
    return m


def fix_winding(m, tri):
    """Orders a triangle counter-clockwise seen from where its vertex normals point."""
    p = [m.pos[k] for k in tri]
    n = cross(sub(p[1], p[0]), sub(p[2], p[0]))
    avg = [sum(m.nrm[k][c] for k in tri) for c in range(3)]
    return tri if dot(n, avg) > 0 else [tri[0], tri[2], tri[1]]


def quat_from_minus_z(d):
    """Unit quaternion (x, y, z, w) turning -Z (a glTF light's direction) into d."""
    a = [0.0, 0.0, -1.0]
    d = normalize(d)
    axis = cross(a, d)
    w = 1.0 + dot(a, d)
    q = [axis[0], axis[1], axis[2], w]
    n = math.sqrt(sum(x * x for x in q))
    return [x / n for x in q]


def build():
    meshes = []
    floor = Mesh("floor", [0.8, 0.8, 0.8])
    floor.quad([[-3, 0, 3], [3, 0, 3], [3, 0, -3], [-3, 0, -3]], Chart(6, 6))
    meshes.append(floor)
    wall = Mesh("wall", [0.7, 0.7, 0.75])
    wall.quad([[-3, 0, -2], [3, 0, -2], [3, 2.5, -2], [-3, 2.5, -2]], Chart(6, 2.5))
    meshes.append(wall)
    meshes.append(box("box_a", [0.8, 0.25, 0.2], [-0.9, 0.5, -0.6], [1, 1, 1], 20))
    meshes.append(box("box_b", [0.3, 0.5, 0.8], [1.0, 0.8, -1.45], [0.7, 1.6, 0.7], -10))
    meshes.append(sphere("sphere", [0.75, 0.75, 0.75], [0.5, 0.6, 0.7], 0.6, 48, 24))
    charts = [c for m in meshes for c in m.charts]
    scale = pack(charts)
    return meshes, scale


def build_grazing():
    """The grazing variant: a coarse smooth sphere (12 x 6 segments, so its shading normals tilt
    up to 30 degrees from its faces) on a floor, under a sun 13 degrees above the horizon: the
    shadow terminator and the long shadow of a smooth coarse receiver."""
    meshes = []
    floor = Mesh("floor", [0.8, 0.8, 0.8])
    floor.quad([[-2, 0, 2], [2, 0, 2], [2, 0, -2], [-2, 0, -2]], Chart(4, 4))
    meshes.append(floor)
    meshes.append(sphere("sphere", [0.75, 0.75, 0.75], [0.3, 0.6, 0.3], 0.6, 12, 6))
    charts = [c for m in meshes for c in m.charts]
    scale = pack(charts)
    return meshes, scale


# name: (build, lights as (name, glTF light, node placement), environment radiance)
VARIANTS = {
    "light_scene": (build, [
        ("sun", {"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 3.0},
         {"rotation": quat_from_minus_z([-0.4, -1.0, -0.5])}),
        ("lamp", {"type": "point", "color": [1.0, 1.0, 1.0], "intensity": 8.0}, {"translation": [-0.3, 2.0, 0.8]})],
        [0.25, 0.30, 0.40]),
    "light_grazing": (build_grazing, [
        ("sun", {"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 3.0},
         {"rotation": quat_from_minus_z([-1.0, -0.25, -0.3])})],
        [0.25, 0.30, 0.40]),
}


def write(out_dir, name="light_scene"):
    build_meshes, lights, env = VARIANTS[name]
    meshes, scale = build_meshes()
    buf = bytearray()
    views, accessors, gl_meshes, nodes, materials = [], [], [], [], []

    def add(data_bytes, target):
        while len(buf) % 4:
            buf.append(0)
        views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(data_bytes), "target": target})
        buf.extend(data_bytes)
        return len(views) - 1

    for mi, m in enumerate(meshes):
        uvs = []
        for chart, (s, t) in m.uv:
            u, v = chart.uv(s, t)
            uvs.append([u, 1.0 - v])  # glTF's v points down
        pos_b = b"".join(struct.pack("<3f", *p) for p in m.pos)
        nrm_b = b"".join(struct.pack("<3f", *n) for n in m.nrm)
        uv_b = b"".join(struct.pack("<2f", *uv) for uv in uvs)
        idx_b = b"".join(struct.pack("<I", i) for i in m.idx)
        lo = [min(p[c] for p in m.pos) for c in range(3)]
        hi = [max(p[c] for p in m.pos) for c in range(3)]
        # Round the bounds through float32 as the data are.
        lo = [struct.unpack("<f", struct.pack("<f", x))[0] for x in lo]
        hi = [struct.unpack("<f", struct.pack("<f", x))[0] for x in hi]
        a_pos = len(accessors)
        accessors.append({"bufferView": add(pos_b, 34962), "componentType": 5126, "count": len(m.pos),
                          "type": "VEC3", "min": lo, "max": hi})
        accessors.append({"bufferView": add(nrm_b, 34962), "componentType": 5126, "count": len(m.nrm), "type": "VEC3"})
        accessors.append({"bufferView": add(uv_b, 34962), "componentType": 5126, "count": len(uvs), "type": "VEC2"})
        accessors.append({"bufferView": add(idx_b, 34963), "componentType": 5125, "count": len(m.idx), "type": "SCALAR"})
        materials.append({"name": m.name, "pbrMetallicRoughness": {
            "baseColorFactor": m.albedo + [1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}})
        gl_meshes.append({"name": m.name, "primitives": [{
            "attributes": {"POSITION": a_pos, "NORMAL": a_pos + 1, "TEXCOORD_0": a_pos + 2, "TEXCOORD_1": a_pos + 2},
            "indices": a_pos + 3, "material": mi}]})
        nodes.append({"name": m.name, "mesh": mi})

    for k, (light_name, _, placement) in enumerate(lights):
        nodes.append(dict({"name": light_name}, **placement, extensions={"KHR_lights_punctual": {"light": k}}))
    gltf = {
        "asset": {"version": "2.0", "generator": "kiln scripts/blender/make_light_scene.py"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [dict({"name": n}, **light) for n, light, _ in lights]}},
        "scene": 0,
        "scenes": [{"name": name, "nodes": list(range(len(nodes)))}],
        "nodes": nodes, "meshes": gl_meshes, "materials": materials,
        "accessors": accessors, "bufferViews": views,
        "buffers": [{"uri": name + ".bin", "byteLength": len(buf)}],
    }
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, name + ".bin"), "wb") as f:
        f.write(buf)
    with open(os.path.join(out_dir, name + ".gltf"), "w") as f:
        json.dump(gltf, f, indent=1)
        f.write("\n")
    scene = {"objects": [{"file": name + ".gltf"}], "env_color": env}
    with open(os.path.join(out_dir, name + ".json"), "w") as f:
        json.dump(scene, f, indent=1)
        f.write("\n")
    tris = sum(len(m.idx) // 3 for m in meshes)
    print(f"wrote {out_dir}/{name}.gltf, .bin, .json: {len(meshes)} objects, {tris} triangles, "
          f"atlas scale {scale * 1024:.1f} texels/m at 1024^2")


if __name__ == "__main__":
    # make_light_scene.py [OUT_DIR [VARIANT]]: VARIANT light_scene (default) or light_grazing.
    write(sys.argv[1] if len(sys.argv) > 1 else "bench/data", sys.argv[2] if len(sys.argv) > 2 else "light_scene")
