"""Builds kiln's Blender-exported test meshes in tests/data/blender/ (and its README.md table).

    blender -b --python-exit-code 1 --factory-startup -P scripts/blender/make_test_assets.py

Run from anywhere: outputs go to tests/data/blender/ of the checkout this script is in (or to the
directory given after `--`). Every scene is built from an empty file with bpy and written by
Blender's own glTF exporter (bpy.ops.export_scene.gltf: GLB, images embedded as it does by
default, modifiers applied, no tangents), so the files are what a Blender user hands kiln.
The script is deterministic (fixed seeds, its own PNG encoder, no timestamps, every mesh rebuilt
in a canonical vertex and face order: see canonical()): running it again with the same Blender
(3.4.1) rewrites the same bytes; `git status tests/data/blender` stays clean.

Files (names are interfaces, tests read them):
  uv_sphere.glb           closed UV sphere 32 x 16, default UVs, smooth
  suzanne.glb             Suzanne, Subdivision Surface level 1 (applied, then unwrapped), smooth,
                          Smart UV Project; open (the eyes are separate parts)
  rock_high.glb           displaced icosphere (subdivisions 3), smooth, Smart UV Project, Base
                          Color = the packed 128x128 PNG rock_albedo.png
  rock_low.glb            the same mesh and UVs (a copy of the same data), plain material
  rock_albedo.png         the image embedded in rock_high.glb, the same bytes
  two_uv_sets.glb         beveled cube, UV maps "UVMap" (Smart UV Project) and "Lightmap"
                          (Lightmap Pack): TEXCOORD_0 and TEXCOORD_1
  crate_scene.glb         ground plane (grey), cube "crate" with a 64x64 red/green texture, a
                          sun and a point light (KHR_lights_punctual)
  textured_transform.glb  plane, Base Color image through a Mapping node (KHR_texture_transform),
                          image extension EXTEND (sampler CLAMP_TO_EDGE)

The README table is computed here: triangles, images and UV sets read back from each written GLB;
boundary, non-manifold and UV-seam edges counted with bmesh on the exported (evaluated) meshes
after merging vertices by distance 1e-6, and checked against the same counts computed from the
GLB's own triangles (welded by exact position, as `kiln info` does); the script fails if the two
disagree.
"""
import json
import math
import os
import random
import shutil
import struct
import sys
import tempfile
import zlib

import bmesh
import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
OUT = os.path.abspath(argv[0]) if argv else os.path.join(ROOT, "tests", "data", "blender")
TMP = tempfile.mkdtemp(prefix="kiln-blender-assets-")

FILES = ["uv_sphere.glb", "suzanne.glb", "rock_high.glb", "rock_low.glb", "two_uv_sets.glb",
         "crate_scene.glb", "textured_transform.glb", "rock_albedo.png", "README.md"]


# ---------------------------------------------------------------------------------------------
# Images: a tiny deterministic PNG encoder (8-bit RGB, no ancillary chunks). An image loaded from
# such a file and packed is embedded by the exporter byte for byte (its "happy path": the
# packed file's bytes are copied when the texture uses the image's own RGB channels).

def write_png(path, width, height, rgb):
    """rgb(x, y) -> (r, g, b) in 0..255, y = 0 the top row."""
    raw = bytearray()
    for y in range(height):
        raw.append(0)  # filter: none
        for x in range(width):
            raw.extend(rgb(x, y))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    png = (b"\x89PNG\r\n\x1a\n" +
           chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(bytes(raw), 9)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)


def rock_albedo(x, y):
    # Every texel distinct: r/2 = x, g/2 = y; the low bit of r and g and all of b carry an 8x8
    # checker, so neighbours differ in every channel.
    c = ((x // 8) + (y // 8)) % 2
    return (2 * x + c, 2 * y + (1 - c), 48 + 160 * c + (x * 7 + y * 3) % 32)


def crate_albedo(x, y):
    # Left half red, right half green, a 4-texel dark frame and a blue square in the top-left
    # quarter (so a mirror or a turn of the texture shows).
    if x < 4 or y < 4 or x >= 60 or y >= 60:
        return (40, 30, 20)
    if 12 <= x < 24 and 12 <= y < 24:
        return (30, 60, 220)
    return (200, 30, 30) if x < 32 else (40, 190, 50)


def transform_albedo(x, y):
    # Quadrants of four colours with a gradient in each: orientation, offset and scale all show.
    q = (2 if y >= 32 else 0) + (1 if x >= 32 else 0)
    base = [(220, 40, 40), (40, 200, 60), (40, 80, 220), (230, 210, 40)][q]
    s = ((x % 32) + (y % 32)) / 62.0
    return tuple(int(round(c * (0.5 + 0.5 * s))) for c in base)


def packed_image(path):
    image = bpy.data.images.load(path)
    image.pack()
    return image


# ---------------------------------------------------------------------------------------------
# Scene helpers

def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"


def canonical(obj):
    """Rebuilds obj's mesh with its vertices sorted by position and its faces by their vertices
    (each face starting at its lowest vertex, winding kept), carrying every UV map, the smooth
    flags and material indices. Blender 3.4's primitives are not deterministic: the UV sphere's
    faces and vertices come out in a different order from run to run (the bmesh operators
    behind it walk pointer-keyed hash sets), and the order changes the normals' last bits and
    the exporter's vertex order. The positions themselves are kept bit for bit."""
    mesh = obj.data
    pos = [tuple(v.co) for v in mesh.vertices]
    order = sorted(range(len(pos)), key=lambda i: (pos[i], i))
    new_id = [0] * len(pos)
    for k, i in enumerate(order):
        new_id[i] = k
    layers = [layer.name for layer in mesh.uv_layers]
    active = mesh.uv_layers.active.name if mesh.uv_layers.active else None
    faces = []
    for poly in mesh.polygons:
        corners = [(new_id[mesh.loops[l].vertex_index],
                    [tuple(mesh.uv_layers[n].data[l].uv) for n in layers])
                   for l in range(poly.loop_start, poly.loop_start + poly.loop_total)]
        first = min(range(len(corners)), key=lambda c: corners[c][0])
        corners = corners[first:] + corners[:first]
        faces.append((tuple(c[0] for c in corners), corners, poly.use_smooth, poly.material_index))
    faces.sort(key=lambda f: f[0])
    new = bpy.data.meshes.new(mesh.name)
    new.from_pydata([pos[i] for i in order], [], [list(f[0]) for f in faces])
    for n in layers:
        uv = new.uv_layers.new(name=n)
        flat = [x for f in faces for c in f[1] for x in c[1][layers.index(n)]]
        uv.data.foreach_set("uv", flat)
    if active:
        new.uv_layers.active = new.uv_layers[active]
        new.uv_layers[active].active_render = True
    new.polygons.foreach_set("use_smooth", [f[2] for f in faces])
    new.polygons.foreach_set("material_index", [f[3] for f in faces])
    new.update()
    for m in mesh.materials:
        new.materials.append(m)
    name = mesh.name
    obj.data = new
    bpy.data.meshes.remove(mesh)
    new.name = name
    return obj


def activate(obj):
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj


def smart_uv(obj, margin=0.02):
    activate(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), island_margin=margin,
                             area_weight=0.0, correct_aspect=True, scale_to_bounds=False)
    bpy.ops.object.mode_set(mode="OBJECT")


def material(name, color=(0.5, 0.5, 0.5, 1.0), image=None, mapping=None, extension="REPEAT"):
    """A Principled BSDF material; with image, its Base Color is that image (through a UV Map
    node, and a Mapping node when mapping = (location, rotation_z, scale) is given)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = color
    bsdf.inputs["Roughness"].default_value = 0.8
    if image is not None:
        tex = nodes.new("ShaderNodeTexImage")
        tex.image = image
        tex.extension = extension
        tex.location = (-400, 200)
        links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
        uvmap = nodes.new("ShaderNodeUVMap")
        uvmap.uv_map = "UVMap"
        uvmap.location = (-900, 200)
        if mapping is not None:
            location, rotation_z, scale = mapping
            m = nodes.new("ShaderNodeMapping")
            m.vector_type = "POINT"
            m.location = (-650, 200)
            m.inputs["Location"].default_value = (location[0], location[1], 0.0)
            m.inputs["Rotation"].default_value = (0.0, 0.0, rotation_z)
            m.inputs["Scale"].default_value = (scale[0], scale[1], 1.0)
            links.new(uvmap.outputs["UV"], m.inputs["Vector"])
            links.new(m.outputs["Vector"], tex.inputs["Vector"])
        else:
            links.new(uvmap.outputs["UV"], tex.inputs["Vector"])
    return mat


def export(name, objects, lights=False):
    bpy.ops.object.select_all(action="DESELECT")
    for o in objects:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]
    path = os.path.join(OUT, name)
    bpy.ops.export_scene.gltf(
        filepath=path, export_format="GLB", use_selection=True, export_apply=True,
        export_tangents=False, export_normals=True, export_texcoords=True,
        export_materials="EXPORT", export_image_format="AUTO", export_lights=lights,
        export_cameras=False, export_yup=True, export_extras=False, export_animations=False)
    return path


def surface_counts(objects):
    """Boundary, non-manifold and UV-seam edges (UV set 0) of the exported surface of each mesh
    object (modifiers applied), welded by merging vertices by distance 1e-6; summed."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    total = {"boundary": 0, "nonmanifold": 0, "uv_seams": 0}
    for obj in objects:
        if obj.type != "MESH":
            continue
        bm = bmesh.new()
        bm.from_object(obj, depsgraph)
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
        bmesh.ops.remove_doubles(bm, verts=bm.verts[:], dist=1e-6)
        uv = bm.loops.layers.uv.active if bm.loops.layers.uv else None
        for e in bm.edges:
            faces = e.link_faces
            if len(faces) == 1:
                total["boundary"] += 1
            elif len(faces) > 2:
                total["nonmanifold"] += 1
            elif len(faces) == 2 and uv is not None:
                a, b = faces

                def uv_at(face, v):
                    for loop in face.loops:
                        if loop.vert == v:
                            return tuple(loop[uv].uv)

                # Equal within 1e-6 (UVs interpolated by a modifier can differ in the last bits
                # between the faces of a vertex); main() checks the count against the GLB's.
                if any(max(abs(p - q) for p, q in zip(uv_at(a, v), uv_at(b, v))) > 1e-6
                       for v in e.verts):
                    total["uv_seams"] += 1
        bm.free()
    return total


# ---------------------------------------------------------------------------------------------
# Reading the GLB back (what the table reports is what the file holds)

COMPONENT = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, length = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67 and version == 2 and length == len(data), path
    offset, doc, binary = 12, None, b""
    while offset < length:
        size, kind = struct.unpack_from("<II", data, offset)
        body = data[offset + 8:offset + 8 + size]
        if kind == 0x4E4F534A:
            doc = json.loads(body.decode("utf-8"))
        elif kind == 0x004E4942:
            binary = body
        offset += 8 + size
    return doc, binary


def accessor(doc, binary, index):
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    fmt = COMPONENT[acc["componentType"]]
    n = WIDTH[acc["type"]]
    size = struct.calcsize(fmt)
    stride = view.get("byteStride", size * n)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    return [struct.unpack_from("<" + fmt * n, binary, start + i * stride) for i in range(acc["count"])]


def glb_facts(path):
    doc, binary = read_glb(path)
    triangles = 0
    uv_sets = set()
    edges_total = {"boundary": 0, "nonmanifold": 0, "uv_seams": 0}
    for mesh in doc.get("meshes", []):
        for prim in mesh["primitives"]:
            assert prim.get("mode", 4) == 4, path
            attrs = prim["attributes"]
            uv_sets.update(k for k in attrs if k.startswith("TEXCOORD_"))
            pos = accessor(doc, binary, attrs["POSITION"])
            idx = [i[0] for i in accessor(doc, binary, prim["indices"])] if "indices" in prim \
                else list(range(len(pos)))
            triangles += len(idx) // 3
            # kiln info's count: weld by exact position, an edge's two sides compare UV set 0.
            weld = {}
            wid = [weld.setdefault(p, len(weld)) for p in pos]
            uv0 = accessor(doc, binary, attrs["TEXCOORD_0"]) if "TEXCOORD_0" in attrs else None
            sides = {}
            for t in range(len(idx) // 3):
                corner = idx[3 * t:3 * t + 3]
                for k in range(3):
                    i, j = corner[k], corner[(k + 1) % 3]
                    if wid[i] > wid[j]:
                        i, j = j, i
                    sides.setdefault((wid[i], wid[j]), []).append(
                        (uv0[i], uv0[j]) if uv0 else None)
            for s in sides.values():
                if len(s) == 1:
                    edges_total["boundary"] += 1
                elif len(s) > 2:
                    edges_total["nonmanifold"] += 1
                elif uv0 and s[0] != s[1]:
                    edges_total["uv_seams"] += 1
    images = []
    for img in doc.get("images", []):
        view = doc["bufferViews"][img["bufferView"]]
        blob = binary[view.get("byteOffset", 0):view.get("byteOffset", 0) + view["byteLength"]]
        assert blob.startswith(b"\x89PNG"), path
        w, h = struct.unpack_from(">II", blob, 16)
        images.append({"name": img.get("name", ""), "width": w, "height": h, "bytes": blob})
    return {"doc": doc, "triangles": triangles, "uv_sets": sorted(uv_sets), "images": images,
            "extensions": sorted(doc.get("extensionsUsed", [])), "glb_edges": edges_total}


# ---------------------------------------------------------------------------------------------
# The scenes. Each returns (file name, objects exported, description, extra checks).

def make_uv_sphere():
    reset()
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=1.0, calc_uvs=True)
    obj = bpy.context.active_object
    obj.name = obj.data.name = "uv_sphere"
    canonical(obj)
    bpy.ops.object.shade_smooth()
    obj.data.materials.append(material("sphere_grey"))
    return [("uv_sphere.glb", [obj], "closed UV sphere, 32 segments x 16 rings, r = 1, "
             "default UVs, smooth")]


def make_suzanne():
    reset()
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = obj.data.name = "suzanne"
    mod = obj.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = 1
    # Applied before unwrapping: UVs made on the cage and subdivided with it differ at a shared
    # vertex in the last bits from face to face (hundreds of false UV seams in the GLB).
    bpy.ops.object.modifier_apply(modifier=mod.name)
    canonical(obj)
    bpy.ops.object.shade_smooth()
    smart_uv(obj)
    obj.data.materials.append(material("suzanne_grey"))
    return [("suzanne.glb", [obj], "Suzanne, Subdivision Surface level 1 (Catmull-Clark, "
             "applied), smooth, then Smart UV Project; open: the eyes are separate parts")]


def rock_height(p, waves):
    return 1.0 + sum(a * math.sin(k * (d[0] * p[0] + d[1] * p[1] + d[2] * p[2]) + ph)
                     for a, k, d, ph in waves)


def make_rock():
    reset()
    rng = random.Random(20240317)
    waves = []
    for octave in range(5):
        z = rng.uniform(-1.0, 1.0)
        t = rng.uniform(0.0, 2.0 * math.pi)
        r = math.sqrt(1.0 - z * z)
        waves.append((0.09 / (1.6 ** octave), 2.0 * (1.7 ** octave),
                      (r * math.cos(t), r * math.sin(t), z), rng.uniform(0.0, 2.0 * math.pi)))
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=1.0)
    high = bpy.context.active_object
    high.name = high.data.name = "rock_high"
    canonical(high)
    for v in high.data.vertices:
        p = v.co.normalized()
        v.co = p * rock_height(p, waves)
    high.data.update()
    bpy.ops.object.shade_smooth()
    smart_uv(high, margin=0.03)

    albedo_path = os.path.join(OUT, "rock_albedo.png")
    write_png(albedo_path, 128, 128, rock_albedo)
    high.data.materials.append(material("rock_albedo", image=packed_image(albedo_path)))

    low = high.copy()
    low.data = high.data.copy()
    low.name = low.data.name = "rock_low"
    low.data.materials.clear()
    low.data.materials.append(material("rock_plain", color=(0.6, 0.55, 0.5, 1.0)))
    bpy.context.collection.objects.link(low)
    what = ("icosphere (subdivisions 3) displaced along the radius by 5 fixed sine waves, smooth, "
            "Smart UV Project (margin 0.03)")
    return [("rock_high.glb", [high], what + "; Base Color = rock_albedo.png (packed)"),
            ("rock_low.glb", [low], what + "; the same mesh and UVs as rock_high, plain material")]


def make_two_uv_sets():
    reset()
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = obj.data.name = "beveled_cube"
    mod = obj.modifiers.new("Bevel", "BEVEL")
    mod.width = 0.15
    mod.segments = 2
    mod.limit_method = "NONE"
    activate(obj)
    bpy.ops.object.modifier_apply(modifier=mod.name)  # UVs are made on the beveled surface
    canonical(obj)
    bpy.ops.object.shade_flat()
    obj.data.uv_layers[0].name = "UVMap"
    smart_uv(obj)
    light = obj.data.uv_layers.new(name="Lightmap")
    obj.data.uv_layers.active = light
    activate(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.lightmap_pack(PREF_CONTEXT="ALL_FACES", PREF_PACK_IN_ONE=True,
                             PREF_NEW_UVLAYER=False, PREF_BOX_DIV=12, PREF_MARGIN_DIV=0.2)
    bpy.ops.object.mode_set(mode="OBJECT")
    obj.data.uv_layers.active = obj.data.uv_layers["UVMap"]
    obj.data.uv_layers["UVMap"].active_render = True
    obj.data.materials.append(material("cube_grey"))
    return [("two_uv_sets.glb", [obj], "cube 2 m, bevel 0.15 x 2 segments (applied), flat "
             "shaded; UV maps UVMap (Smart UV Project) and Lightmap (Lightmap Pack)")]


def make_crate_scene():
    reset()
    bpy.ops.mesh.primitive_plane_add(size=8.0, location=(0.0, 0.0, 0.0))
    ground = bpy.context.active_object
    ground.name = ground.data.name = "ground"
    canonical(ground)
    ground.data.materials.append(material("ground_grey", color=(0.5, 0.5, 0.5, 1.0)))

    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, 0.5),
                                    rotation=(0.0, 0.0, math.radians(20.0)))
    crate = bpy.context.active_object
    crate.name = crate.data.name = "crate"
    canonical(crate)
    path = os.path.join(TMP, "crate_albedo.png")
    write_png(path, 64, 64, crate_albedo)
    crate.data.materials.append(material("crate", image=packed_image(path)))

    sun_data = bpy.data.lights.new("sun", "SUN")
    sun_data.energy = 3.0  # W/m^2; the exporter writes lux x 683 ("Standard" lighting mode)
    sun = bpy.data.objects.new("sun", sun_data)
    sun.rotation_euler = (math.radians(40.0), 0.0, math.radians(30.0))
    bpy.context.collection.objects.link(sun)
    lamp_data = bpy.data.lights.new("lamp", "POINT")
    lamp_data.energy = 100.0  # W; the exporter writes W / 4 pi x 683 cd
    lamp_data.shadow_soft_size = 0.0
    lamp = bpy.data.objects.new("lamp", lamp_data)
    lamp.location = (1.5, -1.5, 2.5)
    bpy.context.collection.objects.link(lamp)
    return [("crate_scene.glb", [ground, crate, sun, lamp],
             "ground plane 8 x 8 m (grey 0.5), cube 'crate' 1 m turned 20 deg standing on it "
             "(64x64 red/green texture), sun 3 W/m^2 and point light 100 W (KHR_lights_punctual)",
             "lights")]


def make_textured_transform():
    reset()
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = obj.data.name = "plane"
    canonical(obj)
    path = os.path.join(TMP, "quadrants.png")
    write_png(path, 64, 64, transform_albedo)
    obj.data.materials.append(material(
        "transformed", image=packed_image(path),
        mapping=((0.25, 0.1), math.radians(30.0), (2.0, 2.0)), extension="EXTEND"))
    return [("textured_transform.glb", [obj], "plane 2 x 2 m, default UVs; Base Color 64x64 "
             "image through UV Map -> Mapping (Point: location 0.25, 0.1; rotation Z 30 deg; "
             "scale 2) -> Image Texture (extension EXTEND)")]


# ---------------------------------------------------------------------------------------------

def main():
    os.makedirs(OUT, exist_ok=True)
    for f in FILES:  # rebuild from nothing: no stale output survives a failed run unnoticed
        p = os.path.join(OUT, f)
        if os.path.exists(p):
            os.remove(p)

    rows = []
    for make in (make_uv_sphere, make_suzanne, make_rock, make_two_uv_sets, make_crate_scene,
                 make_textured_transform):
        for entry in make():
            name, objects, what = entry[0], entry[1], entry[2]
            lights = len(entry) > 3 and entry[3] == "lights"
            path = export(name, objects, lights=lights)
            counts = surface_counts(objects)
            facts = glb_facts(path)
            if counts != facts["glb_edges"]:
                raise RuntimeError(f"{name}: bmesh counts {counts} but the GLB gives "
                                   f"{facts['glb_edges']}")
            rows.append((name, what, counts, facts))
            print(f"wrote {path}: {facts['triangles']} triangles, {counts}, "
                  f"{facts['extensions']}", flush=True)

    checks(rows)
    write_readme(rows)
    shutil.rmtree(TMP, ignore_errors=True)


def checks(rows):
    by = {r[0]: r for r in rows}
    fail = []
    sphere = by["uv_sphere.glb"]
    if sphere[2]["boundary"] != 0 or sphere[2]["nonmanifold"] != 0:
        fail.append("uv_sphere.glb is not closed")
    high, low = by["rock_high.glb"][3], by["rock_low.glb"][3]
    albedo = open(os.path.join(OUT, "rock_albedo.png"), "rb").read()
    if len(high["images"]) != 1 or high["images"][0]["bytes"] != albedo:
        fail.append("rock_high.glb does not embed rock_albedo.png byte for byte")
    if low["images"]:
        fail.append("rock_low.glb has an image")
    for key in ("POSITION", "NORMAL", "TEXCOORD_0"):
        def values(f):
            doc, binary = read_glb(os.path.join(OUT, f))
            prim = doc["meshes"][0]["primitives"][0]
            return accessor(doc, binary, prim["attributes"][key]), \
                accessor(doc, binary, prim["indices"])
        if values("rock_high.glb") != values("rock_low.glb"):
            fail.append(f"rock_high and rock_low differ in {key} or indices")
    if by["two_uv_sets.glb"][3]["uv_sets"] != ["TEXCOORD_0", "TEXCOORD_1"]:
        fail.append("two_uv_sets.glb lacks TEXCOORD_1")
    if "KHR_lights_punctual" not in by["crate_scene.glb"][3]["extensions"]:
        fail.append("crate_scene.glb has no KHR_lights_punctual")
    tt = by["textured_transform.glb"][3]["doc"]
    info = tt["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]
    sampler = tt["samplers"][tt["textures"][info["index"]]["sampler"]]
    if "KHR_texture_transform" not in info.get("extensions", {}) or \
            "KHR_texture_transform" not in tt.get("extensionsUsed", []):
        fail.append("textured_transform.glb has no KHR_texture_transform")
    if sampler.get("wrapS") != 33071 or sampler.get("wrapT") != 33071:
        fail.append("textured_transform.glb's sampler is not CLAMP_TO_EDGE")
    for name, _, _, facts in rows:
        size = os.path.getsize(os.path.join(OUT, name))
        if size > 300_000:
            fail.append(f"{name} is {size} bytes")
    if fail:
        raise RuntimeError("; ".join(fail))


def write_readme(rows):
    out = []
    out.append("# Meshes exported by Blender's glTF exporter\n")
    out.append("Written by `scripts/blender/make_test_assets.py` with Blender "
               f"{bpy.app.version_string} (glTF exporter "
               f"{'.'.join(map(str, addon_version()))}); do not edit: rerun from the repository root\n")
    out.append("    blender -b --python-exit-code 1 --factory-startup -P scripts/blender/make_test_assets.py\n")
    out.append("which rebuilds every file below (and this table) from nothing, byte for byte the same. "
               "GLB, images embedded, modifiers applied, no tangents, +Y up. Triangles, images and UV "
               "sets are read back from each file; boundary, non-manifold and UV-seam edges are those "
               "of the welded surface (bmesh, merge by distance 1e-6, per object, summed), equal to "
               "the counts from the GLB's triangles welded by exact position as `kiln info` counts "
               "them. A UV-seam edge is an edge of two triangles whose UV set 0 differs at either end.\n")
    out.append("| file | what | triangles | images | UV sets | boundary edges | non-manifold edges "
               "| UV-seam edges | glTF extensions | bytes |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for name, what, counts, facts in rows:
        images = ", ".join(f"{i['name'] or 'image'} {i['width']}x{i['height']} PNG"
                           for i in facts["images"]) or "none"
        out.append(f"| `{name}` | {what} | {facts['triangles']} | {images} | "
                   f"{', '.join(facts['uv_sets']) or 'none'} | {counts['boundary']} | "
                   f"{counts['nonmanifold']} | {counts['uv_seams']} | "
                   f"{', '.join(facts['extensions']) or 'none'} | "
                   f"{os.path.getsize(os.path.join(OUT, name))} |")
    albedo = os.path.join(OUT, "rock_albedo.png")
    out.append(f"| `rock_albedo.png` | the image embedded in `rock_high.glb`, the same bytes: 8-bit "
               "sRGB RGB; texel (x, y), y from the top: r = 2x + c, g = 2y + 1 − c, "
               "b = 48 + 160c + (7x + 3y) mod 32, c = (⌊x/8⌋ + ⌊y/8⌋) mod 2, so every texel is "
               f"distinct | | 128x128 | | | | | | {os.path.getsize(albedo)} |")
    out.append("")
    tt = [r for r in rows if r[0] == "textured_transform.glb"][0][3]["doc"]
    info = tt["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]
    sampler = tt["samplers"][tt["textures"][info["index"]]["sampler"]]
    crate = [r for r in rows if r[0] == "crate_scene.glb"][0][3]["doc"]
    lights = crate["extensions"]["KHR_lights_punctual"]["lights"]
    out.append("Notes:\n")
    out.append("- `rock_low.glb` and `rock_high.glb` hold the same POSITION, NORMAL, TEXCOORD_0 and "
               "indices (checked by the script), so `kiln bake --low rock_low.glb --high "
               "rock_high.glb --maps texture --size 128` should give `rock_albedo.png` texel for "
               "texel where the UVs cover.")
    out.append("- `textured_transform.glb`: baseColorTexture "
               f"`{json.dumps(info, sort_keys=True)}`, sampler `{json.dumps(sampler, sort_keys=True)}` "
               "(33071 = CLAMP_TO_EDGE). Blender 3.4 writes KHR_texture_transform for a Mapping node "
               "of type Point with only a Z rotation between the UV Map and Image Texture nodes.")
    out.append("- `crate_scene.glb` lights as written (the exporter's default \"Standard\" lighting "
               "mode: sun W/m² × 683 = lux, point W / 4π × 683 = cd): "
               + "; ".join(f"`{json.dumps(l, sort_keys=True)}`" for l in lights) + ".")
    with open(os.path.join(OUT, "README.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")


def addon_version():
    import addon_utils
    for mod in addon_utils.modules():
        if mod.__name__ == "io_scene_gltf2":
            return mod.bl_info["version"]
    return ("?",)


main()
