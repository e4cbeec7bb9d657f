"""The second golden pair (tests/data/golden/character/): a sculpted high, a game low with many
small charts, and Cycles' AO bakes of the high onto the low.

  blender -b --python-exit-code 1 --factory-startup -P scripts/blender/make_golden_character.py \
      [-- OUT_DIR [--size 512] [--samples 1024] [--threads 2]]

The high is Ilya Baran's cheburashka (tests/data/meshes/cheburashka.obj), Catmull-Clark
subdivided once and displaced along its normals by Blender's Clouds noise: crevices and bumps a
low cannot follow, so AO has detail at every scale. The low is the original decimated to about
3,000 triangles and unwrapped by Smart UV Project at 30 degrees: many small charts, the case the
bunny pair (a few large charts) does not test. Both are written with Blender's own exporters
(high: GLB; low: OBJ with normals and GLB with tangents), so kiln reads what a Blender user hands
it. The bakes are selected-to-active AO at --size, with --samples (seed 0) as the reference and
256 samples with seed 1 as Cycles' own noise at a quarter of the samples; the UV mask marks texel
centres inside a UV triangle. The script prints the settings and bake times it used
(tests/data/golden/README.md records them).
"""
import argparse
import os
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_bake import bake_target, black_world, cycles_cpu, only_select, selected_to_active  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("out", nargs="?", default=os.path.join(ROOT, "tests/data/golden/character"))
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--samples", type=int, default=1024)
    p.add_argument("--threads", type=int, default=2)
    return p.parse_args(argv)


def import_obj(path):
    bpy.ops.wm.obj_import(filepath=path)
    return bpy.context.selected_objects[0]


def copy_of(src, name):
    """A linked-in copy of src with a mesh of its own."""
    obj = src.copy()
    obj.data = src.data.copy()
    obj.name = obj.data.name = name
    bpy.context.collection.objects.link(obj)
    return obj


def make_high(src, height):
    high = copy_of(src, "character_high")
    sub = high.modifiers.new("subdivide", "SUBSURF")
    sub.levels = sub.render_levels = 1
    tex = bpy.data.textures.new("sculpt", "CLOUDS")
    tex.noise_scale = 0.04 * height
    tex.noise_depth = 3
    tex.noise_basis = "BLENDER_ORIGINAL"
    disp = high.modifiers.new("sculpt", "DISPLACE")
    disp.texture = tex
    disp.texture_coords = "LOCAL"
    disp.direction = "NORMAL"
    disp.mid_level = 0.5
    disp.strength = 0.02 * height
    tri = high.modifiers.new("triangulate", "TRIANGULATE")
    tri.quad_method = "FIXED"
    only_select(high)
    for m in list(high.modifiers):
        bpy.ops.object.modifier_apply(modifier=m.name)
    for poly in high.data.polygons:
        poly.use_smooth = True
    return high


def make_low(src, faces):
    low = copy_of(src, "character_low")
    dec = low.modifiers.new("decimate", "DECIMATE")
    dec.ratio = faces / len(low.data.polygons)
    only_select(low)
    bpy.ops.object.modifier_apply(modifier=dec.name)
    for poly in low.data.polygons:
        poly.use_smooth = True
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(angle_limit=0.5236, island_margin=0.01, area_weight=0.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    return low


def uv_mask(low, size):
    """255 where a texel centre lies inside a UV triangle (top row first, like the images)."""
    me = low.data
    me.calc_loop_triangles()
    uv = me.uv_layers.active.data
    mask = np.zeros((size, size), dtype=bool)
    cy, cx = np.mgrid[0:size, 0:size]
    for t in me.loop_triangles:
        p = np.array([uv[i].uv[:] for i in t.loops]) * size
        x0, y0 = np.floor(p.min(0) - 0.5).astype(int).clip(0, size - 1)
        x1, y1 = np.ceil(p.max(0) + 0.5).astype(int).clip(0, size - 1)
        xs = cx[y0:y1 + 1, x0:x1 + 1] + 0.5
        ys = cy[y0:y1 + 1, x0:x1 + 1] + 0.5
        d = [(p[(k + 1) % 3][0] - p[k][0]) * (ys - p[k][1]) - (p[(k + 1) % 3][1] - p[k][1]) * (xs - p[k][0])
             for k in range(3)]
        inside = ((d[0] >= 0) & (d[1] >= 0) & (d[2] >= 0)) | ((d[0] <= 0) & (d[1] <= 0) & (d[2] <= 0))
        mask[y0:y1 + 1, x0:x1 + 1] |= inside
    return mask[::-1]  # row 0 of the file is the top (v = 1)


def save_mask(mask, path):
    size = mask.shape[0]
    img = bpy.data.images.new("mask", size, size, is_data=True)
    px = np.zeros((size, size, 4), dtype=np.float32)
    px[..., 3] = 1
    px[mask[::-1]] = 1  # Blender's pixel rows start at the bottom
    img.pixels.foreach_set(px.ravel())
    img.filepath_raw = path
    img.file_format = "PNG"
    img.save()


def bake_ao(scene, high, low, a, settings, samples, seed, path):
    cycles_cpu(scene, a.threads, samples, seed)
    image = bpy.data.images.new("ao_%d_%d" % (samples, seed), a.size, a.size, float_buffer=True, is_data=True)
    bake_target(low, image)
    selected_to_active(scene, high, low, settings["extrusion"], settings["max_distance"], 4)
    t0 = time.time()
    bpy.ops.object.bake(type="AO")
    seconds = time.time() - t0
    image.filepath_raw = path
    image.file_format = "PNG"
    image.save()  # a float image is written as 16-bit RGBA PNG, untagged
    print("baked AO %d samples seed %d in %.1f s -> %s" % (samples, seed, seconds, path))
    return seconds


def main():
    a = parse()
    os.makedirs(a.out, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    src = import_obj(os.path.join(ROOT, "tests/data/meshes/cheburashka.obj"))
    lo, hi = np.array(src.bound_box).min(0), np.array(src.bound_box).max(0)
    height = float((hi - lo).max())
    high = make_high(src, height)
    low = make_low(src, 3000)
    bpy.data.objects.remove(src)

    settings = {"height": height, "extrusion": 0.02 * height, "max_distance": 0.04 * height,
                "ao_distance": height / 8}
    only_select(high)
    bpy.ops.export_scene.gltf(filepath=os.path.join(a.out, "character_high.glb"), use_selection=True,
                              export_format="GLB", export_normals=True, export_texcoords=False,
                              export_materials="NONE", export_apply=True)
    only_select(low)
    bpy.ops.export_scene.gltf(filepath=os.path.join(a.out, "character_low.glb"), use_selection=True,
                              export_format="GLB", export_normals=True, export_tangents=True,
                              export_materials="NONE", export_apply=True)
    bpy.ops.wm.obj_export(filepath=os.path.join(a.out, "character_low.obj"), export_selected_objects=True,
                          export_materials=False, export_normals=True, export_uv=True)
    save_mask(uv_mask(low, a.size), os.path.join(a.out, "character_low_uvmask_%d.png" % a.size))

    scene = bpy.context.scene
    black_world(scene, settings["ao_distance"])
    seconds = {}
    for samples, seed in ((a.samples, 0), (256, 1)):
        name = "character_ao_%dspp_seed%d_%d.png" % (samples, seed, a.size)
        seconds[name] = bake_ao(scene, high, low, a, settings, samples, seed, os.path.join(a.out, name))
    print("settings", settings, "high triangles", len(high.data.polygons), "low triangles",
          len(low.data.polygons), "bake seconds", seconds)


main()
