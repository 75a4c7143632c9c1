"""Renders a rendeq scene with Mitsuba 3 (llvm_ad_rgb, path integrator, box
filter, independent sampler by default) for a side-by-side comparison. The
integrator gets the scene's max_depth and rr_depth (Russian roulette from the
same path vertex as rendeq), so both run the same estimator.

    python3 benches/peers/mitsuba_render.py SCENE.toml --spp N --threads 2 -o out.exr \
        [--runs 3] [--rr-depth D] [--sampler independent|multijitter|ldsampler|...] \
        [--samples-per-pass 64]

The sample count is rounded up to whole passes of equal size (at most
--samples-per-pass), and a stratified sampler may round it further; the
summary line reports the count taken.

Prints the median wall time of the render call (scene loading and the first,
JIT-compiling render excluded) and samples/s. Needs `pip install mitsuba==3.9.1 numpy`
and, for llvm_ad_rgb on this machine, `apt-get install libllvm19` (see shared/notes/peers.md).
"""
import statistics
import tempfile
import time

import drjit as dr
import mitsuba as mi

import scene_toml

a = scene_toml.parse_args(
    "mitsuba.exr",
    [
        ("--variant", {"default": "llvm_ad_rgb"}),
        ("--sampler", {"default": "independent"}),
        ("--samples-per-pass", {"type": int, "default": 64}),
        ("--rr-depth", {"type": int, "default": None, "help": "overrides [render] rr_depth"}),
    ],
)
if a.samples_per_pass < 1:
    raise SystemExit(f"--samples-per-pass must be >= 1, got {a.samples_per_pass}")

mi.set_variant(a.variant)
dr.set_thread_count(a.threads)
cam, render, shapes, spp, w, h = scene_toml.settings(a)
tmp = tempfile.mkdtemp()


def rgb(v):
    return {"type": "rgb", "value": [float(x) for x in v]}


d = {
    "type": "scene",
    # passes of at most --samples-per-pass: one wavefront of all samples slows
    # down at high spp (measured: 2.8 M samples/s at 600 spp in one pass, 4.3
    # in passes of 64)
    "integrator": {
        "type": "path",
        "max_depth": render["max_depth"],
        "rr_depth": render["rr_depth"],
        "samples_per_pass": a.samples_per_pass,
    },
    "sensor": {
        "type": "perspective",
        "fov": cam["fov"],
        "fov_axis": "x",
        "to_world": mi.ScalarTransform4f().look_at(origin=cam["position"], target=cam["look_at"], up=cam.get("up", [0, 1, 0])),
        "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
        "sampler": {"type": a.sampler, "sample_count": spp},
    },
}
for i, sh in enumerate(shapes):
    m = sh["mat"]
    # rendeq's scattering surfaces are two-sided; Mitsuba's diffuse is one-sided unless wrapped
    bsdf = {"type": "twosided", "material": {"type": "diffuse", "reflectance": rgb(m.get("albedo", [0.8] * 3))}}
    e = scene_toml.mitsuba_shape(sh, tmp, i)
    e["bsdf"] = bsdf
    if any(x > 0 for x in m.get("emission", [0, 0, 0])):
        if m.get("two_sided"):
            raise SystemExit("two-sided emitters are not translated")
        e["emitter"] = {"type": "area", "radiance": rgb(m["emission"])}
    d[f"shape{i}"] = e

# Mitsuba needs the count to be a multiple of the pass size, and stratified
# samplers round the count (multijitter to a product of two close integers):
# round it up to whole equal passes until the sampler keeps it, then time and
# report that count.
def settle(n):
    for _ in range(200):
        n = mi.load_dict({**d["sensor"]["sampler"], "sample_count": n}).sample_count()
        count = -(-n // a.samples_per_pass)
        size = -(-n // count)
        if size * count == n:
            return n, size
        n = size * count
    raise SystemExit(f"sampler {a.sampler} takes no count of equal passes near {n}")


spp, d["integrator"]["samples_per_pass"] = settle(spp)
d["sensor"]["sampler"]["sample_count"] = spp
scene = mi.load_dict(d)
img = mi.render(scene, spp=spp, seed=0)  # warm-up: JIT compilation
dr.eval(img)
dr.sync_thread()  # the launch is asynchronous: without this its run would be timed as the next one's
times = []
for run in range(a.runs):
    t = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=a.seed + run)
    dr.eval(img)
    dr.sync_thread()
    times.append(time.perf_counter() - t)
    print(f"run {run}: {times[-1]:.3f} s")
mi.util.write_bitmap(a.output, img)
med = statistics.median(times)
print(f"mitsuba {a.variant} {a.sampler} rr_depth {render['rr_depth']} {w}x{h} spp {spp} (passes of {d['integrator']['samples_per_pass']}) threads {a.threads}: median {med:.3f} s over {a.runs} runs, {w * h * spp / med / 1e6:.3f} M samples/s")
