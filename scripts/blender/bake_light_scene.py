"""Cycles DIFFUSE bakes (direct + indirect, color pass off) of bench/data/light_scene.json: the
Blender side of the lighting benchmark (bench/light_bench.cpp compares kiln against these).

  blender -b --factory-startup -P scripts/blender/bake_light_scene.py -- \
      --scene bench/data/light_scene.json --out /tmp/blender_light \
      [--size 1024] [--samples 16,64,256,1024] [--threads 2] [--bounces 4] [--passes DIRECT]

Each sample count is baked by a Blender process of its own (see main). Writes
OUT/blender_diffuse_<N>spp.exr (RGBA float, alpha 1 on baked texels and 0 elsewhere:
margin 0, so alpha is Blender's coverage) and OUT/blender_times.csv (samples, bake-call wall and
process CPU seconds, whole-process seconds so far, load average).

Units. The scene is glTF (KHR_lights_punctual, kiln's units one to one). The script reads the
glTF itself (Debian's glTF importer needs numpy, which is not installed) and sets the Blender
lights from the glTF values:
  sun:   strength S = E0 (lux = W/m^2 here), angle 0 (a hard, exact directional light)
  point: power P = 4 pi I (I in cd = W/sr here), radius 0 (a true point, hard shadows)
  world: Background colour = the uniform radiance (cd/m^2), strength 1
Materials are replaced by a single Diffuse BSDF (roughness 0: Lambert) of the glTF
baseColorFactor, so nothing specular takes part. Cycles: CPU, fixed thread count, diffuse bounces
= --bounces (the same count as kiln's --bounces: N reflections of indirect light), glossy and
transmission bounces 0, no clamping, light threshold 0, no denoising, no adaptive sampling.
A DIFFUSE bake with the color pass off stores irradiance / pi (kiln's irradiance map stores E).
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import time

import bpy
import mathutils


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--scene", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--size", type=int, default=1024)
    p.add_argument("--samples", default="16,64,256,1024")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--bounces", type=int, default=4)
    p.add_argument("--passes", default="DIRECT,INDIRECT", help="diagnostics: DIRECT or INDIRECT alone")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sources", default="all", help="diagnostics: comma list of light names and 'environment'")
    return p.parse_args(argv)


def load_scene(path):
    with open(path) as f:
        desc = json.load(f)
    gltf_path = os.path.join(os.path.dirname(os.path.abspath(path)), desc["objects"][0]["file"])
    with open(gltf_path) as f:
        gltf = json.load(f)
    return desc, gltf_path, gltf


def to_blender(v):
    """glTF world (+Y up) to Blender's (+Z up): (x, y, z) -> (x, -z, y)."""
    return mathutils.Vector((v[0], -v[2], v[1]))


def quat_rotate(q, v):
    x, y, z, w = q
    return mathutils.Quaternion((w, x, y, z)) @ mathutils.Vector(v)


def accessor(gltf, blob, index):
    a = gltf["accessors"][index]
    view = gltf["bufferViews"][a["bufferView"]]
    comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3}[a["type"]]
    fmt = {5126: "f", 5125: "I"}[a["componentType"]]
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    flat = struct.unpack_from("<%d%s" % (a["count"] * comps, fmt), blob, start)
    return [flat[i:i + comps] for i in range(0, len(flat), comps)] if comps > 1 else list(flat)


def build_meshes(gltf, gltf_path):
    """The glTF's meshes as Blender objects (no importer: Debian's needs numpy, which is absent).
    Every node of this scene has an identity transform except the light nodes; vertices are kept
    as written (seams stay split), with the glTF normals as custom split normals."""
    with open(os.path.join(os.path.dirname(gltf_path), gltf["buffers"][0]["uri"]), "rb") as f:
        blob = f.read()
    objects = []
    for node in gltf["nodes"]:
        if "mesh" not in node:
            continue
        if any(k in node for k in ("matrix", "translation", "rotation", "scale")):
            raise RuntimeError(f"node {node['name']}: transforms are not handled here")
        prim = gltf["meshes"][node["mesh"]]["primitives"][0]
        at = prim["attributes"]
        pos = [to_blender(p) for p in accessor(gltf, blob, at["POSITION"])]
        nrm = [to_blender(n).normalized() for n in accessor(gltf, blob, at["NORMAL"])]
        uv = accessor(gltf, blob, at["TEXCOORD_1"])
        idx = accessor(gltf, blob, prim["indices"])
        faces = [idx[i:i + 3] for i in range(0, len(idx), 3)]
        me = bpy.data.meshes.new(node["name"])
        me.from_pydata(pos, [], faces)
        layer = me.uv_layers.new(name="lightmap")
        for loop in me.loops:
            u, v = uv[loop.vertex_index]
            layer.data[loop.index].uv = (u, 1.0 - v)  # glTF's v points down
        for poly in me.polygons:
            poly.use_smooth = True
        me.use_auto_smooth = True
        me.normals_split_custom_set_from_vertices(nrm)
        me.validate()
        ob = bpy.data.objects.new(node["name"], me)
        bpy.context.scene.collection.objects.link(ob)
        objects.append((ob, gltf["materials"][prim["material"]]))
    return objects


def setup_lights(gltf, sources):
    defs = gltf["extensions"]["KHR_lights_punctual"]["lights"]
    for node in gltf["nodes"]:
        ext = node.get("extensions", {}).get("KHR_lights_punctual")
        if ext is None or (sources != {"all"} and node["name"] not in sources):
            continue
        d = defs[ext["light"]]
        if d["type"] == "directional":
            light = bpy.data.lights.new(node["name"], "SUN")
            light.energy = d["intensity"]
            light.angle = 0.0
        elif d["type"] == "point":
            light = bpy.data.lights.new(node["name"], "POINT")
            light.energy = 4.0 * math.pi * d["intensity"]
            light.shadow_soft_size = 0.0
        else:
            raise RuntimeError(f"light {d['name']}: type {d['type']} not handled")
        light.color = d.get("color", [1, 1, 1])
        light.cycles.cast_shadow = True
        ob = bpy.data.objects.new(node["name"], light)
        bpy.context.scene.collection.objects.link(ob)
        ob.location = to_blender(node.get("translation", [0, 0, 0]))
        # A light shines along its local -Z in glTF and in Blender: aim Blender's -Z along the
        # converted glTF direction.
        direction = to_blender(quat_rotate(node.get("rotation", [0, 0, 0, 1]), (0, 0, -1)))
        ob.rotation_mode = "QUATERNION"
        ob.rotation_quaternion = direction.to_track_quat("-Z", "Y")
        bpy.context.view_layer.update()
        check = ob.matrix_world.to_3x3() @ mathutils.Vector((0, 0, -1))
        print(f"light {ob.name}: {light.type} energy {light.energy:.4f} at {tuple(round(x, 4) for x in ob.location)}"
              f" shining along {tuple(round(x, 4) for x in check)}")


def setup_materials(objects, image):
    meshes = []
    for ob, material in objects:
        name = material["name"]
        albedo = material["pbrMetallicRoughness"]["baseColorFactor"][:3]
        mat = bpy.data.materials.new(f"bake_{name}")
        mat.use_nodes = True
        nt = mat.node_tree
        nt.nodes.clear()
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")
        bsdf.inputs["Color"].default_value = list(albedo) + [1.0]
        bsdf.inputs["Roughness"].default_value = 0.0
        nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
        tex = nt.nodes.new("ShaderNodeTexImage")  # the bake target: selected, active, unconnected
        tex.image = image
        tex.select = True
        nt.nodes.active = tex
        ob.data.materials.append(mat)
        meshes.append(ob)
    return meshes


def setup_world(color):
    world = bpy.data.worlds.new("uniform")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = list(color) + [1.0]
    bg.inputs["Strength"].default_value = 1.0
    bpy.context.scene.world = world


def setup_cycles(threads, bounces):
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    sc.render.threads_mode = "FIXED"
    sc.render.threads = threads
    c = sc.cycles
    c.device = "CPU"
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = 0
    c.max_bounces = max(12, bounces)
    c.diffuse_bounces = bounces
    c.glossy_bounces = 0
    c.transmission_bounces = 0
    c.volume_bounces = 0
    c.transparent_max_bounces = 0
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.light_sampling_threshold = 0.0
    c.caustics_reflective = False
    c.caustics_refractive = False
    c.blur_glossy = 0.0
    c.use_fast_gi = False


def main():
    args = parse_args()
    counts = [int(x) for x in args.samples.split(",")]
    if len(counts) > 1:
        # One Blender process per bake: in one process, a second bake into the same image kept
        # the first bake's values on every object but one (measured: the 256-sample image equal
        # to the 64-sample one on 94 % of the texels), whatever the image was reset to.
        argv = sys.argv[sys.argv.index("--") + 1:]
        i = argv.index("--samples") if "--samples" in argv else None
        for n in counts:
            rest = argv[:i] + argv[i + 2:] if i is not None else argv
            subprocess.run([bpy.app.binary_path, "-b", "--factory-startup", "-P", os.path.abspath(__file__), "--",
                            *rest, "--samples", str(n)], check=True)
        return
    t_start = time.perf_counter()
    desc, gltf_path, gltf = load_scene(args.scene)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    objects = build_meshes(gltf, gltf_path)
    sources = set(args.sources.split(","))
    setup_lights(gltf, sources)
    image = bpy.data.images.new("bake", args.size, args.size, alpha=True, float_buffer=True)
    # Non-Color: the bake writes scene-linear values unchanged (with "Linear" the saved EXR came
    # out sRGB-encoded: the sun-lit floor read 0.908 = srgb(3 cos θ / π = 0.804)).
    image.colorspace_settings.name = "Non-Color"
    meshes = setup_materials(objects, image)
    setup_world(desc["env_color"] if sources == {"all"} or "environment" in sources else [0, 0, 0])
    setup_cycles(args.threads, args.bounces)
    bpy.context.scene.cycles.seed = args.seed

    bpy.ops.object.select_all(action="DESELECT")
    for ob in meshes:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = meshes[0]
    os.makedirs(args.out, exist_ok=True)
    passes = set(args.passes.split(","))
    tag = "" if passes == {"DIRECT", "INDIRECT"} else "_" + "_".join(sorted(passes)).lower()
    if sources != {"all"}:
        tag += "_" + "_".join(sorted(sources))
    times_path = os.path.join(args.out, f"blender_times{tag}.csv")
    new_file = not os.path.exists(times_path)
    with open(times_path, "a") as times:
        if new_file:
            times.write("samples,size,threads,bounces,bake_wall_s,bake_cpu_s,process_s,loadavg,seed\n")
        for n in counts:
            bpy.context.scene.cycles.samples = n
            zero = [0.0] * (args.size * args.size * 4)
            image.pixels.foreach_set(zero)  # alpha 0 marks texels the bake does not reach
            with open("/proc/loadavg") as f:
                load = f.read().split()[0]
            w0, c0 = time.perf_counter(), time.process_time()
            bpy.ops.object.bake(type="DIFFUSE", pass_filter=passes, margin=0,
                                use_clear=False, target="IMAGE_TEXTURES", use_selected_to_active=False)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            path = os.path.join(args.out, f"blender_diffuse{tag}_{n}spp.exr")
            image.filepath_raw = path
            image.file_format = "OPEN_EXR"
            image.use_half_precision = False
            image.save()
            times.write(f"{n},{args.size},{args.threads},{args.bounces},{wall:.3f},{cpu:.3f},"
                        f"{time.perf_counter() - t_start:.3f},{load},{args.seed}\n")
            times.flush()
            print(f"baked {n} samples at {args.size}^2 in {wall:.2f} s (CPU {cpu:.2f} s, load {load}): {path}", flush=True)


main()
