"""The benchmark suite (`rendeq bench --list`) side by side with Mitsuba 3,
every renderer measured in the same run on the same machine:

    python3 benches/peers/suite.py [--scenes cornell,bunny_sky] [--runs 4] [--threads 2] \
        [--spp-scale 1] [--out DIR] [--json FILE]

For each suite scene that `rendeq export mitsuba` can translate (the
normalized Phong materials of phong_spheres have no Mitsuba counterpart):

- rendeq renders it --runs times (seeds 1..K), as a process of its own;
- Mitsuba 3.9.1 llvm_ad_rgb renders the exported XML --runs times (seeds
  1..K) in this process, after one untimed render that compiles its kernels;
- the variance of one render is the per-pixel sample variance over the K
  runs (K - 1 degrees of freedom), averaged over pixels and channels, the
  same estimate for both (rendeq's film variance would favour neither);
- efficiency = 1 / (variance of one render x its time): for rendeq with its
  whole process time (loading, BVH build, render, writing: the harsher
  figure) and with its render time alone, for Mitsuba with the render call
  alone;
- `rendeq diff --image-runs ... --reference-runs ...` says whether the two
  renderers' images agree within their noise.

Runs are interleaved (rendeq, Mitsuba, rendeq, ...), so a drift of the
shared machine's speed hits both. Needs `cargo build --release`, `pip
install mitsuba==3.9.1 numpy` and libLLVM 19 (`apt-get install libllvm19`;
see shared/notes/peers.md).
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import drjit as dr
import mitsuba as mi
import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(here))
rendeq = os.path.join(root, "target", "release", "rendeq")

ap = argparse.ArgumentParser()
ap.add_argument("--scenes", default=None, help="comma-separated suite names (default: all)")
ap.add_argument("--runs", type=int, default=4)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--spp-scale", type=float, default=1.0, help="multiplies each scene's suite spp")
ap.add_argument("--out", default=None, help="keep the renders here (default: a temporary directory)")
ap.add_argument("--json", default=None)
a = ap.parse_args()
if a.runs < 2:
    sys.exit("--runs must be >= 2 (the variance is the spread of the runs)")
out = a.out or tempfile.mkdtemp()
os.makedirs(out, exist_ok=True)

mi.set_variant("llvm_ad_rgb")
dr.set_thread_count(a.threads)


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 1):
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
    return p


def rgb(path):
    """The R, G, B channels of an EXR as a float64 array (H, W, 3)."""
    b = dict(mi.Bitmap(path).split())
    return np.array(b["<root>"], dtype=np.float64)


def variance_of_one_render(images):
    """Per-pixel sample variance over independent renders, mean over pixels and channels."""
    return float(np.mean(np.var(np.stack(images), axis=0, ddof=1)))


suite = []
for line in run([rendeq, "bench", "--list"]).stdout.splitlines():
    name, file, spp = line.split()
    suite.append((name, file, int(spp)))
if a.scenes:
    wanted = a.scenes.split(",")
    suite = [s for s in suite if s[0] in wanted]

results = []
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "unknown CPU")
print(f"{cpu}; {a.threads} threads; {a.runs} runs per renderer; Mitsuba {mi.__version__} llvm_ad_rgb")
for name, file, spp in suite:
    spp = max(2, round(spp * a.spp_scale))
    scene = os.path.join(root, "scenes", file)
    xml = os.path.join(out, f"{name}.xml")
    e = run([rendeq, "export", "mitsuba", scene, "-o", xml])
    if e.returncode != 0:
        print(f"{name}: not exported ({e.stderr.strip().splitlines()[-1]})")
        results.append({"name": name, "skipped": e.stderr.strip().splitlines()[-1]})
        continue
    msc = mi.load_file(xml, spp=spp)
    dr.eval(mi.render(msc, spp=spp, seed=0))  # compiles the kernels
    dr.sync_thread()
    r_imgs, r_proc, r_render, m_imgs, m_times = [], [], [], [], []
    for k in range(1, a.runs + 1):
        path = os.path.join(out, f"{name}_rendeq_{k}.exr")
        t = time.perf_counter()
        p = run([rendeq, "render", scene, "--spp", str(spp), "--seed", str(k), "--threads", str(a.threads), "-o", path])
        r_proc.append(time.perf_counter() - t)
        m = re.search(r": ([0-9.]+) s wall", p.stdout)
        r_render.append(float(m.group(1)))
        r_imgs.append(rgb(path))
        t = time.perf_counter()
        img = mi.render(msc, spp=spp, seed=k)
        dr.eval(img)
        dr.sync_thread()
        m_times.append(time.perf_counter() - t)
        mpath = os.path.join(out, f"{name}_mitsuba_{k}.exr")
        mi.util.write_bitmap(mpath, img, write_async=False)
        m_imgs.append(rgb(mpath))
    rv, mv = variance_of_one_render(r_imgs), variance_of_one_render(m_imgs)
    tp, tr, tm = statistics.median(r_proc), statistics.median(r_render), statistics.median(m_times)
    verdict = run(
        [rendeq, "diff", "--image-runs"] + [os.path.join(out, f"{name}_rendeq_{k}.exr") for k in range(1, a.runs + 1)]
        + ["--reference-runs"] + [os.path.join(out, f"{name}_mitsuba_{k}.exr") for k in range(1, a.runs + 1)]
    )
    agree = "agree" if verdict.returncode == 0 else "DIFFER"
    h, w, _ = r_imgs[0].shape
    row = {
        "name": name,
        "spp": spp,
        "width": w,
        "height": h,
        "rendeq_process_seconds": tp,
        "rendeq_render_seconds": tr,
        "mitsuba_render_seconds": tm,
        "rendeq_variance": rv,
        "mitsuba_variance": mv,
        "rendeq_efficiency_process": 1 / (rv * tp),
        "rendeq_efficiency_render": 1 / (rv * tr),
        "mitsuba_efficiency": 1 / (mv * tm),
        "agree": verdict.returncode == 0,
        "rendeq_mean": float(np.mean(np.stack(r_imgs))),
        "mitsuba_mean": float(np.mean(np.stack(m_imgs))),
    }
    row["efficiency_ratio_process"] = row["rendeq_efficiency_process"] / row["mitsuba_efficiency"]
    row["efficiency_ratio_render"] = row["rendeq_efficiency_render"] / row["mitsuba_efficiency"]
    results.append(row)
    print(
        f"{name:<20} {w}x{h} {spp:>4} spp | time rendeq {tp:6.2f} s process, {tr:6.2f} s render; mitsuba {tm:6.2f} s"
        f" | variance ratio rendeq/mitsuba {rv / mv:5.2f} | efficiency rendeq/mitsuba {row['efficiency_ratio_process']:5.2f}x"
        f" (render only {row['efficiency_ratio_render']:5.2f}x) | images {agree}"
    )
    sys.stdout.flush()
if a.json:
    with open(a.json, "w") as f:
        json.dump({"machine": cpu, "threads": a.threads, "runs": a.runs, "scenes": results}, f, indent=2)
