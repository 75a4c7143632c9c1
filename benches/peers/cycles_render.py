"""Renders a rendeq scene with Blender Cycles (CPU) for a side-by-side comparison.

    /work/peers-venv/bin/python benches/peers/cycles_render.py SCENE.toml --spp N --threads 2 -o out.exr [--runs 3] [--light-tree]

Fair settings as in shared/notes/peers.md: CPU, fixed thread count, no denoising,
no adaptive sampling, no clamping, 1-pixel box filter, "Standard" view
transform, one-sided emission, OBJ imported without axis conversion (the scene
stays in rendeq's +Y-up coordinates; the camera is placed in them directly).
Prints the median wall time of the render call and samples/s. Needs Python 3.11
and `pip install bpy==4.5.17` (373 MB).
"""
import os
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

import scene_toml  # noqa: E402

a = scene_toml.parse_args("cycles.exr", [("--light-tree", {"action": "store_true"})])

cam, render, shapes, spp, w, h = scene_toml.settings(a)
tmp = tempfile.mkdtemp()

bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
sc.world = world


def material(m, name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*m.get("albedo", [0.8] * 3), 1)
    diffuse.inputs["Roughness"].default_value = 0.0  # Lambert
    shader = diffuse.outputs["BSDF"]
    le = m.get("emission", [0, 0, 0])
    if any(x > 0 for x in le):
        if m.get("two_sided"):
            raise SystemExit("two-sided emitters are not translated")
        em = nt.nodes.new("ShaderNodeEmission")
        em.inputs["Color"].default_value = (*le, 1)
        em.inputs["Strength"].default_value = 1.0
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(em.outputs["Emission"], add.inputs[0])
        nt.links.new(shader, add.inputs[1])
        # emit on the front (winding-normal) side only
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(geo.outputs["Backfacing"], mix.inputs["Fac"])
        nt.links.new(add.outputs["Shader"], mix.inputs[1])
        nt.links.new(shader, mix.inputs[2])
        shader = mix.outputs["Shader"]
        mat.cycles.emission_sampling = "FRONT"
    nt.links.new(shader, out.inputs["Surface"])
    return mat


for i, sh in enumerate(shapes):
    if sh["type"] == "obj":
        path = sh["file"]
    elif sh["type"] == "quad":
        path = scene_toml.quad_obj(sh, os.path.join(tmp, f"quad{i}.obj"))
    else:
        raise SystemExit(f"unsupported shape {sh['type']} for Cycles")
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    for ob in set(bpy.data.objects) - before:
        ob.data.materials.clear()
        ob.data.materials.append(material(sh["mat"], f"m{i}"))

# camera in rendeq's coordinates: columns right, up, -forward
pos, at, up = Vector(cam["position"]), Vector(cam["look_at"]), Vector(cam.get("up", [0, 1, 0]))
fwd = (at - pos).normalized()
right = fwd.cross(up).normalized()
true_up = right.cross(fwd)
rot = Matrix((right, true_up, -fwd)).transposed()
cam_data = bpy.data.cameras.new("cam")
cam_data.sensor_fit = "HORIZONTAL"
import math  # noqa: E402

cam_data.angle = math.radians(cam["fov"])
cam_data.clip_start, cam_data.clip_end = 1e-3, 1e9  # the default 100-unit far plane would cut millimetre scenes
cam_ob = bpy.data.objects.new("cam", cam_data)
cam_ob.matrix_world = Matrix.Translation(pos) @ rot.to_4x4()
sc.collection.objects.link(cam_ob)
sc.camera = cam_ob

r = sc.render
r.engine = "CYCLES"
r.resolution_x, r.resolution_y, r.resolution_percentage = w, h, 100
r.threads_mode = "FIXED"
r.threads = a.threads
r.film_transparent = False
r.image_settings.file_format = "OPEN_EXR"
r.image_settings.color_depth = "32"
r.image_settings.color_mode = "RGB"
sc.view_settings.view_transform = "Standard"
c = sc.cycles
c.device = "CPU"
c.samples = spp
c.use_adaptive_sampling = False
c.use_denoising = False
c.sample_clamp_direct = 0.0
c.sample_clamp_indirect = 0.0
c.filter_type = "BOX"
c.filter_width = 1.0
c.use_light_tree = a.light_tree
c.max_bounces = c.diffuse_bounces = 1024 if render["max_depth"] < 0 else render["max_depth"] - 1
c.glossy_bounces = c.transmission_bounces = c.volume_bounces = c.transparent_max_bounces = 0
c.caustics_reflective = c.caustics_refractive = False
c.blur_glossy = 0.0

r.filepath = os.path.abspath(a.output)
bpy.ops.render.render(write_still=False)  # warm-up (kernel loading, BVH build)
times = []
for run in range(a.runs):
    c.seed = a.seed + run
    t = time.perf_counter()
    bpy.ops.render.render(write_still=(run == a.runs - 1))
    times.append(time.perf_counter() - t)
med = statistics.median(times)
print(f"cycles {w}x{h} spp {spp} threads {a.threads} light_tree {a.light_tree}: median {med:.3f} s over {a.runs} runs, {w * h * spp / med / 1e6:.3f} M samples/s", flush=True)
os._exit(0)  # bpy hangs at interpreter exit otherwise
