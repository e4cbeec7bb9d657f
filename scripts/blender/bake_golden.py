"""Blender's side of the speed comparison on the golden bunny pair (tests/data/golden/README.md
gives the settings): a selected-to-active bake of the 69k-triangle bunny onto its 2k decimation.

  blender -b --factory-startup -P scripts/blender/bake_golden.py -- \
      --low tests/data/golden/bunny_low.obj --high tests/data/meshes/stanford-bunny.obj \
      --type NORMAL|AO --size 2048 --samples 1 --out /tmp/blender_normal.png [--threads 2] [--seed 0]

Prints one line "blender <type> <size> <samples> bake_seconds <s> process_seconds <s>", the bake
call's wall time and the process's wall time up to the end of the bake (Blender's start-up and
the OBJ imports included). Cycles on the CPU, extrusion 0.005, max ray distance 0.01, margin 4
(EXTEND); AO with the world's AO distance 0.05 and a black world.
"""
import argparse
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_bake import bake_target, black_world, cycles_cpu, selected_to_active  # noqa: E402


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--low", required=True)
    p.add_argument("--high", required=True)
    p.add_argument("--type", default="NORMAL", choices=["NORMAL", "AO"])
    p.add_argument("--size", type=int, default=2048)
    p.add_argument("--samples", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.obj_import(filepath=a.high)
    high = bpy.context.selected_objects[0]
    bpy.ops.wm.obj_import(filepath=a.low)
    low = bpy.context.selected_objects[0]
    for o in (high, low):
        for poly in o.data.polygons:
            poly.use_smooth = True

    scene = bpy.context.scene
    cycles_cpu(scene, a.threads, a.samples, a.seed)
    black_world(scene, 0.05)
    image = bpy.data.images.new("bake", a.size, a.size, float_buffer=True, is_data=True)
    bake_target(low, image)
    selected_to_active(scene, high, low, 0.005, 0.01, 4)
    scene.render.bake.normal_space = "TANGENT"

    t0 = time.time()
    bpy.ops.object.bake(type=a.type)
    bake_seconds = time.time() - t0
    process_seconds = time.time() - START
    image.filepath_raw = a.out
    image.file_format = "PNG"
    image.save()
    print("blender %s %d %d bake_seconds %.3f process_seconds %.3f" % (a.type, a.size, a.samples, bake_seconds,
                                                                        process_seconds))


START = time.time()
main()
