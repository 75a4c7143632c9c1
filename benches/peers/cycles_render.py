"""Renders a rendeq scene with Blender Cycles (CPU) for a side-by-side comparison.

    /work/peers-venv/bin/python benches/peers/cycles_render.py SCENE.toml --spp N --threads 2 -o out.exr \
        [--runs 3] [--seed 1] [--light-tree]

What is translated (scene_toml.load_full; anything else is refused, so a
comparison is never silently made on a different scene):

- Lambert materials: albedo, albedo_texture (Image Texture on the mesh's uvs,
  bilinear, repeat; rendeq and Blender both put uv (0, 0) at the image's
  bottom-left, so no flip; PNG/JPEG sRGB-decoded, EXR/HDR linear; multiplied
  by albedo), one-sided emission (front = winding normal);
- obj shapes (imported without axis conversion: the scene stays in rendeq's
  +Y-up coordinates, the camera is placed in them directly; an OBJ named by
  several shapes is imported once and its mesh shared) and quads, with their
  `transform` as the object matrix; `smooth_normals = true` -> smooth shading
  with Blender's vertex normals (angle-weighted, as rendeq's) and any file
  normals dropped; otherwise flat shading, or the file's `vn` as custom
  normals when it has them; Cycles' shadow-terminator offsets are set to 0
  (rendeq has none);
- [environment] constant, or latlong: a World Environment Texture behind a
  fixed rotation so that the direction -> texel mapping is rendeq's (u =
  atan2(d.x, -d.z)/2pi, v = acos(d.y)/pi, Y up; Cycles' own is u = 1/2 -
  atan2(b.y, b.x)/2pi, v from the top = acos(b.z)/pi, so b = (d.z, d.x, d.y)),
  after rendeq's rotate_y, times its scale; both address texels at their
  centres in u and v. Cubemaps are refused (Cycles has no cubemap world
  texture; resampling one to lat-long would change the sun's texels).

Fair settings as in shared/notes/peers.md: CPU, fixed thread count, no
denoising, no adaptive sampling, no clamping, 1-pixel box filter, "Standard"
view transform, light tree off unless --light-tree; max_bounces = max_depth - 1
(rendeq counts path vertices like Mitsuba), 1024 for max_depth -1 (then
Cycles' own Russian roulette ends paths, not rendeq's rr_depth).

Timing: each run (seed --seed + r) is one render call; Blender's progress
lines are captured, and the time printed (`median ... s`) is Cycles' own
clock from `Sample 0/N` to `Sample N/N`, i.e. path tracing alone, without the
scene synchronisation (BVH build, image loading, world importance map) that
each call repeats: the counterpart of rendeq's `s wall` (BVH build excluded).
The whole call's median is printed too (`render call median`). The EXR of the
last run is written after it, untimed. Needs Python 3.11 and `pip install bpy==4.5.17` (373 MB).
"""
import math
import os
import re
import statistics
import sys
import tempfile
import time

t_start = time.perf_counter()
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

import scene_toml  # noqa: E402

a = scene_toml.parse_args(
    "cycles.exr",
    [
        ("--light-tree", {"action": "store_true"}),
    ],
)

refusal = scene_toml.cycles_refusal(a.scene)
if refusal:
    print(refusal, file=sys.stderr, flush=True)
    os._exit(2)
cam, render, shapes, spp, w, h, env = scene_toml.settings(a, full=True)
tmp = tempfile.mkdtemp()

bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene


def linear_if_float(img, path):
    if os.path.splitext(path)[1].lower() in (".exr", ".hdr"):
        img.colorspace_settings.name = "Non-Color"  # stored values as they are (linear)
    else:
        img.colorspace_settings.name = "sRGB"
    return img


def make_world(env):
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    nt = world.node_tree
    bg = nt.nodes["Background"]
    if env is None:
        bg.inputs["Color"].default_value = (0, 0, 0, 1)
        return world
    bg.inputs["Strength"].default_value = float(env["scale"])
    if env["type"] == "constant":
        bg.inputs["Color"].default_value = (*env["radiance"], 1)
        return world
    if env["type"] != "latlong":
        raise SystemExit(f"{a.scene}: [environment] type {env['type']} is not translated for Cycles (no cubemap world texture)")
    # lookup vector b = P R_y(-rotate_y) d, d the world direction (Generated = ray direction for the world)
    th = math.radians(env["rotate_y"])
    c, s = math.cos(th), math.sin(th)
    # R_y(-th): x' = c x - s z, y' = y, z' = s x + c z
    Rinv = [[c, 0, -s], [0, 1, 0], [s, 0, c]]
    P = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]  # b = (e.z, e.x, e.y)
    M = [[sum(P[i][k] * Rinv[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    tc = nt.nodes.new("ShaderNodeTexCoord")
    comb = nt.nodes.new("ShaderNodeCombineXYZ")
    for i, axis in enumerate("XYZ"):
        dot = nt.nodes.new("ShaderNodeVectorMath")
        dot.operation = "DOT_PRODUCT"
        dot.inputs[1].default_value = M[i]
        nt.links.new(tc.outputs["Generated"], dot.inputs[0])
        nt.links.new(dot.outputs["Value"], comb.inputs[axis])
    tex = nt.nodes.new("ShaderNodeTexEnvironment")
    tex.image = linear_if_float(bpy.data.images.load(env["file"]), env["file"])
    tex.projection = "EQUIRECTANGULAR"
    tex.interpolation = "Linear"
    nt.links.new(comb.outputs["Vector"], tex.inputs["Vector"])
    nt.links.new(tex.outputs["Color"], bg.inputs["Color"])
    # importance-sampled with MIS; the automatic map resolution costs seconds of
    # synchronisation per render for a 128 x 64 sky: take twice the image width
    world.cycles.sampling_method = "MANUAL"
    world.cycles.sample_map_resolution = 2 * tex.image.size[0]
    return world


sc.world = make_world(env)

materials = {}


def material(m):
    if m["name"] in materials:
        return materials[m["name"]]
    mat = bpy.data.materials.new(m["name"])
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*m.get("albedo", [0.8] * 3), 1)
    diffuse.inputs["Roughness"].default_value = 0.0  # Lambert
    if "albedo_texture" in m:
        uv = nt.nodes.new("ShaderNodeTexCoord")
        tex = nt.nodes.new("ShaderNodeTexImage")
        img = bpy.data.images.load(m["albedo_texture"])
        img.alpha_mode = "CHANNEL_PACKED"  # colour as stored, alpha not applied (rendeq's path tracer ignores it)
        tex.image = linear_if_float(img, m["albedo_texture"])
        tex.interpolation = "Linear"
        tex.extension = "REPEAT"
        nt.links.new(uv.outputs["UV"], tex.inputs["Vector"])
        mul = nt.nodes.new("ShaderNodeVectorMath")
        mul.operation = "MULTIPLY"
        mul.inputs[1].default_value = m["albedo"]
        nt.links.new(tex.outputs["Color"], mul.inputs[0])
        nt.links.new(mul.outputs["Vector"], diffuse.inputs["Color"])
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
    materials[m["name"]] = mat
    return mat


meshes = {}  # (file, smooth) -> meshes of the imported OBJ


def import_obj(path, smooth):
    key = (path, smooth)
    if key in meshes:
        return meshes[key]
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    new = sorted(set(bpy.data.objects) - before, key=lambda o: o.name)
    mlist = []
    for ob in new:
        me = ob.data
        me.materials.clear()
        me.materials.append(None)
        if smooth:
            if me.has_custom_normals:
                with bpy.context.temp_override(object=ob, active_object=ob, selected_objects=[ob]):
                    bpy.ops.mesh.customdata_custom_splitnormals_clear()
            me.shade_smooth()
        elif not me.has_custom_normals:
            me.shade_flat()
        me.use_fake_user = True  # kept while unlinked
        mlist.append(me)
        bpy.data.objects.remove(ob)  # placed again below, once per shape
    meshes[key] = mlist
    return mlist


t_import = time.perf_counter()
for i, sh in enumerate(shapes):
    if sh["type"] == "obj":
        mlist = import_obj(sh["file"], bool(sh.get("smooth_normals", False)))
    elif sh["type"] == "quad":
        textured = "albedo_texture" in sh["mat"]
        mlist = import_obj(scene_toml.quad_obj(sh, os.path.join(tmp, f"quad{i}.obj"), uv=textured), False)
    else:
        raise SystemExit(f"unsupported shape {sh['type']} for Cycles")
    for j, me in enumerate(mlist):
        ob = bpy.data.objects.new(f"shape{i}_{j}", me)
        sc.collection.objects.link(ob)
        if "matrix" in sh:
            ob.matrix_world = Matrix(sh["matrix"])
        ob.material_slots[0].link = "OBJECT"
        ob.material_slots[0].material = material(sh["mat"])
        ob.cycles.shadow_terminator_offset = 0.0
        ob.cycles.shadow_terminator_geometry_offset = 0.0
t_import = time.perf_counter() - t_import

# camera in rendeq's coordinates: columns right, up, -forward
pos, at, up = Vector(cam["position"]), Vector(cam["look_at"]), Vector(cam.get("up", [0, 1, 0]))
fwd = (at - pos).normalized()
right = fwd.cross(up).normalized()
true_up = right.cross(fwd)
rot = Matrix((right, true_up, -fwd)).transposed()
cam_data = bpy.data.cameras.new("cam")
cam_data.sensor_fit = "HORIZONTAL"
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
sc.view_settings.look = "None"
sc.view_settings.exposure = 0.0
sc.view_settings.gamma = 1.0
c = sc.cycles
c.device = "CPU"
c.samples = spp
c.use_adaptive_sampling = False
c.use_denoising = False
c.sample_clamp_direct = 0.0
c.sample_clamp_indirect = 0.0
c.light_sampling_threshold = 0.0  # no light sample is dropped at random
c.filter_type = "BOX"
c.filter_width = 1.0
c.use_light_tree = a.light_tree
c.max_bounces = c.diffuse_bounces = 1024 if render["max_depth"] < 0 else max(0, render["max_depth"] - 1)
c.glossy_bounces = c.transmission_bounces = c.volume_bounces = c.transparent_max_bounces = 0
c.caustics_reflective = c.caustics_refractive = False
c.blur_glossy = 0.0

setup = time.perf_counter() - t_start
progress = re.compile(r"Time:([0-9:.]+) .*\| Sample (\d+)/(\d+)")


def seconds(stamp):
    t = 0.0
    for part in stamp.split(":"):
        t = 60 * t + float(part)
    return t


def render_once():
    """One render call with Cycles' progress lines captured (fd 1): returns
    (seconds of the call, seconds from Cycles' `Sample 0/N` to `Sample N/N`,
    i.e. path tracing without the scene synchronisation)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile() as f:
        os.dup2(f.fileno(), 1)
        try:
            t = time.perf_counter()
            bpy.ops.render.render(write_still=False)
            call = time.perf_counter() - t
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
        f.seek(0)
        text = f.read().decode(errors="replace")
    stamps = {int(m.group(2)): seconds(m.group(1)) for m in progress.finditer(text) if int(m.group(3)) == spp}
    if 0 not in stamps or spp not in stamps:
        sys.stdout.write(text[-3000:])
        raise SystemExit("cycles: no `Sample 0/N` .. `Sample N/N` progress lines to time the render")
    return call, stamps[spp] - stamps[0]


calls, times = [], []
for run in range(a.runs):
    c.seed = a.seed + run
    call, pt = render_once()
    calls.append(call)
    times.append(pt)
bpy.data.images["Render Result"].save_render(os.path.abspath(a.output), scene=sc)
med = statistics.median(times)
ntri = sum(len(me.polygons) for ml in meshes.values() for me in ml)
print(f"cycles setup: {setup:.3f} s (bpy start, obj import {t_import:.3f} s, {ntri} faces); render call median {statistics.median(calls):.3f} s (scene sync included)", flush=True)
print(f"cycles {w}x{h} spp {spp} threads {a.threads} light_tree {a.light_tree}: median {med:.3f} s over {a.runs} runs, {w * h * spp / med / 1e6:.3f} M samples/s", flush=True)
os._exit(0)  # bpy hangs at interpreter exit otherwise
