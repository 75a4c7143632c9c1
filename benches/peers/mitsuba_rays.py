"""Times Embree, through Mitsuba 3 (llvm_ad_rgb), on the rays that
`cargo bench --bench rays -- SCENE OUTDIR` wrote, for a side-by-side of
traversal alone:

    python3 benches/peers/mitsuba_rays.py SCENE.toml OUTDIR [--threads 2] [--runs 5]

Closest-hit sets (camera, bounce) go through `scene.ray_intersect_preliminary`
(t, primitive and uv: less than rendeq's full hit record), shadow rays
through `scene.ray_test`, each as one wavefront of all the set's rays.
Prints the median Mrays/s over --runs timings (after a warm-up that compiles
the kernel) and the number of hits, which must agree with rendeq's.
Needs what mitsuba_render.py needs (see shared/notes/peers.md).
"""
import argparse
import os
import statistics
import tempfile
import time

import drjit as dr
import mitsuba as mi
import numpy as np

import scene_toml

ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("rays")
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--runs", type=int, default=5)
a = ap.parse_args()

mi.set_variant("llvm_ad_rgb")
dr.set_thread_count(a.threads)
_, _, shapes = scene_toml.load(a.scene)
tmp = tempfile.mkdtemp()
scene = mi.load_dict({"type": "scene", **{f"shape{i}": scene_toml.mitsuba_shape(sh, tmp, i) for i, sh in enumerate(shapes)}})

for name in ["camera", "bounce", "shadow"]:
    for order in ["in_order", "shuffled"]:
        path = os.path.join(a.rays, f"{name}_{order}.bin")
        r = np.fromfile(path, dtype="<f4").reshape(-1, 7)
        ray = mi.Ray3f(mi.Point3f(*(mi.Float(np.ascontiguousarray(r[:, k])) for k in range(3))),
                       mi.Vector3f(*(mi.Float(np.ascontiguousarray(r[:, k])) for k in range(3, 6))))
        # Dr.Jit rays take a finite maxt
        ray.maxt = mi.Float(np.minimum(r[:, 6], np.finfo(np.float32).max).astype(np.float32))
        dr.eval(ray)
        dr.sync_thread()
        times = []
        for run in range(a.runs + 1):
            t = time.perf_counter()
            hit = scene.ray_test(ray) if name == "shadow" else scene.ray_intersect_preliminary(ray).is_valid()
            hits = dr.count(hit)
            dr.eval(hits)
            dr.sync_thread()
            if run:  # the first run compiles the kernel
                times.append(time.perf_counter() - t)
        print(f"mitsuba {a.threads}T {name:<6} {order:<8}: {len(r):>7} rays, {int(hits[0]):>7} hits, {len(r) / statistics.median(times) / 1e6:>6.2f} Mrays/s")
