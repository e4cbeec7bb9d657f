"""Where Cycles' selected-to-active rays land: the high's position and shading normal at each
texel's hit, baked as emission (EXR, float, margin 0, so texels without a hit stay 0 in alpha).
A diagnostic for per-texel comparisons with kiln's position and normal-object maps.

  blender -b --factory-startup -P scripts/blender/bake_hits.py -- --low LOW.obj --high HIGH.glb \
      --size 512 --extrusion E --max-distance D --out DIR [--threads 2]

Writes DIR/blender_position.exr and DIR/blender_normal.exr (world space, Blender's Z-up axes
turned back to the files' Y-up: x, z, -y).
"""
import argparse
import os
import sys

import bpy
import numpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_bake import bake_target, cycles_cpu, selected_to_active  # noqa: E402

# Debian's numpy 1.24 dropped the alias Blender 3.4's glTF importer still uses.
if not hasattr(numpy, "bool"):
    numpy.bool = bool


def load(path):
    if path.endswith(".obj"):
        bpy.ops.wm.obj_import(filepath=path)
    else:
        bpy.ops.import_scene.gltf(filepath=path)
    return bpy.context.selected_objects[0]


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    p = argparse.ArgumentParser()
    for k in ("--low", "--high", "--out"):
        p.add_argument(k, required=True)
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--extrusion", type=float, required=True)
    p.add_argument("--max-distance", type=float, required=True)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    high, low = load(a.high), load(a.low)
    for o in (high, low):
        for poly in o.data.polygons:
            poly.use_smooth = True
    scene = bpy.context.scene
    cycles_cpu(scene, a.threads, 1)
    for what in ("Position", "Normal"):
        m = bpy.data.materials.new("emit_" + what)
        m.use_nodes = True
        nt = m.node_tree
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        sep = nt.nodes.new("ShaderNodeSeparateXYZ")
        neg = nt.nodes.new("ShaderNodeMath")
        neg.operation = "MULTIPLY"
        neg.inputs[1].default_value = -1
        comb = nt.nodes.new("ShaderNodeCombineXYZ")
        nt.links.new(geo.outputs[what], sep.inputs[0])
        nt.links.new(sep.outputs["X"], comb.inputs["X"])
        nt.links.new(sep.outputs["Z"], comb.inputs["Y"])
        nt.links.new(sep.outputs["Y"], neg.inputs[0])
        nt.links.new(neg.outputs[0], comb.inputs["Z"])
        emit = nt.nodes.new("ShaderNodeEmission")
        nt.links.new(comb.outputs[0], emit.inputs["Color"])
        out = nt.nodes["Material Output"]
        nt.links.new(emit.outputs[0], out.inputs["Surface"])
        high.data.materials.clear()
        high.data.materials.append(m)
        img = bpy.data.images.new(what, a.size, a.size, float_buffer=True, is_data=True, alpha=True)
        bake_target(low, img)
        selected_to_active(scene, high, low, a.extrusion, a.max_distance, 0)
        scene.render.bake.use_clear = True
        bpy.ops.object.bake(type="EMIT")
        img.filepath_raw = os.path.join(a.out, "blender_%s.exr" % what.lower())
        img.file_format = "OPEN_EXR"
        img.save()


main()
