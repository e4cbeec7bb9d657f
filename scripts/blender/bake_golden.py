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
import sys
import time

import bpy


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
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.render.threads_mode = "FIXED"
    scene.render.threads = a.threads
    scene.cycles.samples = a.samples
    scene.cycles.seed = a.seed
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    world.light_settings.distance = 0.05
    scene.world = world

    image = bpy.data.images.new("bake", a.size, a.size, float_buffer=True, is_data=True)
    mat = bpy.data.materials.new("bake")
    mat.use_nodes = True
    node = mat.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    mat.node_tree.nodes.active = node
    low.data.materials.clear()
    low.data.materials.append(mat)

    bake = scene.render.bake
    bake.use_selected_to_active = True
    bake.cage_extrusion = 0.005
    bake.max_ray_distance = 0.01
    bake.margin = 4
    bake.margin_type = "EXTEND"
    bake.normal_space = "TANGENT"
    bpy.ops.object.select_all(action="DESELECT")
    high.select_set(True)
    low.select_set(True)
    bpy.context.view_layer.objects.active = low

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
