"""What the bake scripts share (bake_golden.py, bake_hits.py, make_golden_character.py): Cycles on
the CPU as the comparisons need it, a black world for AO, the image a bake writes into, and
selected-to-active from high to low. Imported by putting this folder on sys.path first."""
import bpy


def cycles_cpu(scene, threads, samples, seed=0):
    """Cycles on the CPU with a fixed thread count: no denoising (Debian's Blender has no
    OpenImageDenoise; with it on, a bake comes out blank), no adaptive sampling."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.cycles.samples = samples
    scene.cycles.seed = seed
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False


def black_world(scene, ao_distance):
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    world.light_settings.distance = ao_distance
    scene.world = world


def bake_target(obj, image):
    """obj's only material: an image texture node, active and unconnected, that bakes write into."""
    mat = bpy.data.materials.new("bake")
    mat.use_nodes = True
    node = mat.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    mat.node_tree.nodes.active = node
    obj.data.materials.clear()
    obj.data.materials.append(mat)


def only_select(*objs):
    """Selects objs alone, the last one active."""
    bpy.ops.object.select_all(action="DESELECT")
    for o in objs:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objs[-1]


def selected_to_active(scene, high, low, extrusion, max_distance, margin):
    """The next bake traces from low (active, pushed out by extrusion) to high (selected)."""
    bake = scene.render.bake
    bake.use_selected_to_active = True
    bake.cage_extrusion = extrusion
    bake.max_ray_distance = max_distance
    bake.margin = margin
    bake.margin_type = "EXTEND"
    only_select(high, low)
