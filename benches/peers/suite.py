"""The benchmark suite (`rendeq bench --list`) side by side with Mitsuba 3
and, with --cycles, Blender Cycles, every renderer measured in the same run
on the same machine:

    python3 benches/peers/suite.py [--scenes cornell,bunny_sky] [--runs 4] [--threads 2] \
        [--spp-scale 1] [--out DIR] [--json FILE] [--cycles] [--cycles-python PY]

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

Samplers: rendeq renders with each of --rendeq-samplers (default
independent and sobol) and Mitsuba with each of --mitsuba-samplers (default
independent, ldsampler, multijitter and orthogonal: the exported XML with
its sampler swapped, each kernel compiled by an untimed render first; a
sampler that adjusts the sample count, as orthogonal and multijitter may,
is timed at the count it takes). Each gets the variance over its K runs and
its efficiency, and each scene's line and row give rendeq's default
(`rendeq_default`, sobol) against Mitsuba's best sampler there
(`mitsuba_best`, `efficiency_ratio_best_*`)
beside the ratios against Mitsuba's independent sampler (the keys above,
unchanged). For rendeq each sampler also reports the variance its film
claims (the mean of the EXR's variance layer, the variance of a pixel's
mean) against the spread over the runs: `reported_over_true`, 1 for an
honest layer.

With --cycles (default off), for each of those scenes that
benches/peers/cycles_render.py translates faithfully (scene_toml.cycles_refusal:
Lambert materials, optionally textured, OBJ meshes and quads with transforms
and smooth normals, one-sided emitters, constant or lat-long environments; so
not the cubemap or Phong scenes):

- Cycles (bpy 4.5.17, CPU, light tree off, the fair settings of
  shared/notes/peers.md) renders it --runs times (seeds 1..K), each a process
  of its own (`--cycles-python benches/peers/cycles_render.py SCENE --spp N
  --runs 1 --seed k`);
- its time is the render alone as cycles_render.py prints it (Cycles' own
  clock from its first to its last sample, scene synchronisation excluded,
  like rendeq's render time), and the whole process time for reference;
- variance and efficiency as above (with the render time); efficiency ratios
  rendeq/Cycles with rendeq's process and render times; `rendeq diff
  --image-runs <rendeq> --reference-runs <Cycles>` gives the verdict.
  Cycles' sampler is a scrambled Sobol / blue-noise sequence, not independent
  samples: the spread over seeds is still the variance of one render.
- the JSON row gains cycles_* keys and efficiency_ratio_cycles_*; a scene
  Cycles cannot render gets "cycles_skipped" (the reason) instead. The keys
  without "cycles" are unchanged. A scene Mitsuba cannot take but Cycles can
  (spot_sky: textures are not exported) still prints its "not exported" line
  and keeps "skipped", then gets a rendeq-against-Cycles line and row
  (rendeq_* and cycles_* keys, no mitsuba_* keys).

Runs are interleaved (rendeq, Mitsuba, [Cycles,] rendeq, ...), so a drift of
the shared machine's speed hits all of them. Needs `cargo build --release`,
`pip install mitsuba==3.9.1 numpy` and libLLVM 19 (`apt-get install
libllvm19`; see shared/notes/peers.md); --cycles also a Python 3.11 with
`pip install bpy==4.5.17`.
"""
import argparse
import json
import os
import re
import runpy
import statistics
import subprocess
import sys
import tempfile
import time

import drjit as dr
import mitsuba as mi
import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
import scene_toml  # noqa: E402

root = os.path.dirname(os.path.dirname(here))
rendeq = os.path.join(root, "target", "release", "rendeq")

ap = argparse.ArgumentParser()
ap.add_argument("--scenes", default=None, help="comma-separated suite names (default: all)")
ap.add_argument("--runs", type=int, default=4)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--spp-scale", type=float, default=1.0, help="multiplies each scene's suite spp")
ap.add_argument("--out", default=None, help="keep the renders here (default: a temporary directory)")
ap.add_argument("--json", default=None)
ap.add_argument("--rendeq-samplers", default="independent,sobol", help="rendeq's --sampler values to measure")
ap.add_argument("--mitsuba-samplers", default="independent,ldsampler,multijitter,orthogonal",
                help="Mitsuba samplers to measure (independent is always measured)")
ap.add_argument("--cycles", action="store_true", help="also measure Blender Cycles (benches/peers/cycles_render.py)")
ap.add_argument("--cycles-python", default="/work/peers-venv/bin/python", help="a Python 3.11 with bpy 4.5.17")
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


def reported_variance(path):
    """The mean over pixels and channels of an EXR's variance layer (rendeq's film)."""
    b = dict(mi.Bitmap(path).split())
    return float(np.mean(np.array(b["variance"], dtype=np.float64)))


def with_sampler(xml, sampler):
    """The exported XML with its independent sampler swapped for `sampler`."""
    text = open(xml).read()
    if sampler == "independent":
        return xml
    assert text.count('<sampler type="independent">') == 1, xml
    path = xml[: -len(".xml")] + f"_{sampler}.xml"
    with open(path, "w") as f:
        f.write(text.replace('<sampler type="independent">', f'<sampler type="{sampler}">'))
    return path


def variance_of_one_render(images):
    """Per-pixel sample variance over independent renders, mean over pixels and channels."""
    return float(np.mean(np.var(np.stack(images), axis=0, ddof=1)))


suite = []
for line in run([rendeq, "bench", "--list"]).stdout.splitlines()[1:]:  # under the header
    name, file, spp, _quick_spp = line.split()
    suite.append((name, file, int(spp)))
if a.scenes:
    wanted = a.scenes.split(",")
    suite = [s for s in suite if s[0] in wanted]



def mitsuba_render(sc, spp, seed, path, images, times):
    """One timed Mitsuba render (the render call alone), written to `path`."""
    t = time.perf_counter()
    img = mi.render(sc, spp=spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    times.append(time.perf_counter() - t)
    mi.util.write_bitmap(path, img, write_async=False)
    images.append(rgb(path))


def run_cycles(scene, spp, seed, path):
    """One Cycles render in a process of its own: (render seconds as printed, process seconds)."""
    cmd = [a.cycles_python, os.path.join(here, "cycles_render.py"), scene, "--spp", str(spp), "--runs", "1",
           "--seed", str(seed), "--threads", str(a.threads), "-o", path]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    proc = time.perf_counter() - t
    m = re.search(r"^cycles \d+x\d+ .*: median ([0-9.]+) s", p.stdout, re.M)
    if p.returncode != 0 or not m or not os.path.exists(path):
        sys.exit(f"{' '.join(cmd)} failed (exit {p.returncode}):\n{p.stdout[-1500:]}\n{p.stderr[-1500:]}")
    return float(m.group(1)), proc


def mitsuba_row(name, spp, w, h, tp, tr, tm, rv, mv, r_imgs, m_imgs):
    """The JSON row and printed line of rendeq against Mitsuba (keys and text as before --cycles)."""
    verdict = run(
        [rendeq, "diff", "--image-runs"] + [os.path.join(out, f"{name}_rendeq_{k}.exr") for k in range(1, a.runs + 1)]
        + ["--reference-runs"] + [os.path.join(out, f"{name}_mitsuba_{k}.exr") for k in range(1, a.runs + 1)]
    )
    agree = "agree" if verdict.returncode == 0 else "DIFFER"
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
    line = (
        f"{name:<20} {w}x{h} {spp:>4} spp | time rendeq {tp:6.2f} s process, {tr:6.2f} s render; mitsuba {tm:6.2f} s"
        f" | variance ratio rendeq/mitsuba {rv / mv:5.2f} | efficiency rendeq/mitsuba {row['efficiency_ratio_process']:5.2f}x"
        f" (render only {row['efficiency_ratio_render']:5.2f}x) | images {agree}"
    )
    return row, line


rendeq_samplers = a.rendeq_samplers.split(",")
mitsuba_samplers = ["independent"] + [s for s in a.mitsuba_samplers.split(",") if s != "independent"]
# rendeq's default sampler (`[render] sampler`); the rows above render the
# independent sampler explicitly, and the efficiency ratios are the default's
RENDEQ_DEFAULT = "sobol"


def sampler_rows(row, spp, rv, tp, tr, reported, r_others, mv, tm, others):
    """Every sampler's variance and efficiency, and rendeq's default against Mitsuba's best."""
    mits = {"independent": {"spp": spp, "variance": mv, "render_seconds": tm, "efficiency": 1 / (mv * tm)}}
    for s, (_, n, imgs, times) in others.items():
        v, t = variance_of_one_render(imgs), statistics.median(times)
        mits[s] = {"spp": n, "variance": v, "render_seconds": t, "efficiency": 1 / (v * t)}
    best = max(mits, key=lambda s: mits[s]["efficiency"])
    def entry(v, process, render, claimed):
        return {"variance": v, "process_seconds": process, "render_seconds": render,
                "efficiency_process": 1 / (v * process), "efficiency_render": 1 / (v * render),
                "reported_variance": claimed, "reported_over_true": claimed / v}

    rend = {"independent": entry(rv, tp, tr, reported)}
    for s, (imgs, procs, renders, claimed) in r_others.items():
        rend[s] = entry(variance_of_one_render(imgs), statistics.median(procs), statistics.median(renders),
                        statistics.mean(claimed))
    row["mitsuba_samplers"] = mits
    row["rendeq_samplers"] = rend
    row["mitsuba_best"] = best
    default = RENDEQ_DEFAULT if RENDEQ_DEFAULT in rend else "independent"
    row["rendeq_default"] = default
    row["efficiency_ratio_best_process"] = rend[default]["efficiency_process"] / mits[best]["efficiency"]
    row["efficiency_ratio_best_render"] = rend[default]["efficiency_render"] / mits[best]["efficiency"]
    extra = "\n    mitsuba " + ", ".join(
        f"{s} {m['variance']:.2e} var {m['render_seconds']:.2f} s" for s, m in mits.items())
    extra += "\n    rendeq  " + ", ".join(
        f"{s} {r['variance']:.2e} var {r['process_seconds']:.2f} s (reports {r['reported_over_true']:.2f}x)"
        for s, r in rend.items())
    extra += "\n    " + "; ".join(
        f"rendeq {s}{' (default)' if s == default else ''} / mitsuba best ({best}): "
        f"{r['efficiency_process'] / mits[best]['efficiency']:.2f}x"
        f" (render only {r['efficiency_render'] / mits[best]['efficiency']:.2f}x)"
        for s, r in rend.items())
    return row, extra


results = []
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "unknown CPU")
print(f"{cpu}; {a.threads} threads; {a.runs} runs per renderer; Mitsuba {mi.__version__} llvm_ad_rgb"
      + ("; Cycles (bpy 4.5.17, CPU, light tree off)" if a.cycles else ""))
for name, file, spp in suite:
    spp = max(2, round(spp * a.spp_scale))
    scene = os.path.join(root, "scenes", file)
    xml = os.path.join(out, f"{name}.xml")
    e = run([rendeq, "export", "mitsuba", scene, "-o", xml])
    c_refusal = scene_toml.cycles_refusal(scene) if a.cycles else None
    use_cycles = a.cycles and c_refusal is None
    have_mitsuba = e.returncode == 0
    if not have_mitsuba:
        print(f"{name}: not exported ({e.stderr.strip().splitlines()[-1]})")
        if not use_cycles:
            results.append({"name": name, "skipped": e.stderr.strip().splitlines()[-1]})
            continue
        # rendeq against Cycles alone; the row keeps "skipped" (the Mitsuba reason)
    else:
        # the export's Mitsuba plugins (the Phong family), when it wrote them
        plugins = xml[: -len(".xml")] + "_plugins.py"
        if os.path.exists(plugins):
            runpy.run_path(plugins)
        msc = mi.load_file(xml, spp=spp)
        dr.eval(mi.render(msc, spp=spp, seed=0))  # compiles the kernels
        dr.sync_thread()
        # the other samplers, each at the sample count it takes
        others = {}
        for s in mitsuba_samplers[1:]:
            sc = mi.load_file(with_sampler(xml, s), spp=spp)
            n = sc.sensors()[0].sampler().sample_count()
            dr.eval(mi.render(sc, spp=n, seed=0))
            dr.sync_thread()
            others[s] = (sc, n, [], [])
        # rendeq's other samplers: images, process and render times, reported variance
        r_others = {s: ([], [], [], []) for s in rendeq_samplers if s != "independent"}
    r_imgs, r_proc, r_render, m_imgs, m_times = [], [], [], [], []
    r_reported = []
    c_imgs, c_render, c_proc = [], [], []
    for k in range(1, a.runs + 1):
        path = os.path.join(out, f"{name}_rendeq_{k}.exr")
        t = time.perf_counter()
        p = run([rendeq, "render", scene, "--spp", str(spp), "--seed", str(k), "--sampler", "independent",
                 "--threads", str(a.threads), "-o", path])
        r_proc.append(time.perf_counter() - t)
        m = re.search(r": ([0-9.]+) s wall", p.stdout)
        r_render.append(float(m.group(1)))
        r_imgs.append(rgb(path))
        r_reported.append(reported_variance(path))
        for s, (imgs, procs, renders, reported) in (r_others.items() if have_mitsuba else []):
            spath = os.path.join(out, f"{name}_rendeq_{s}_{k}.exr")
            t = time.perf_counter()
            p = run([rendeq, "render", scene, "--spp", str(spp), "--seed", str(k), "--sampler", s,
                     "--threads", str(a.threads), "-o", spath])
            procs.append(time.perf_counter() - t)
            renders.append(float(re.search(r": ([0-9.]+) s wall", p.stdout).group(1)))
            imgs.append(rgb(spath))
            reported.append(reported_variance(spath))
        for s, (sc, n, imgs, times) in (others.items() if have_mitsuba else []):
            mitsuba_render(sc, n, k, os.path.join(out, f"{name}_mitsuba_{s}_{k}.exr"), imgs, times)
        if have_mitsuba:
            mitsuba_render(msc, spp, k, os.path.join(out, f"{name}_mitsuba_{k}.exr"), m_imgs, m_times)
        if use_cycles:
            cpath = os.path.join(out, f"{name}_cycles_{k}.exr")
            tc_k, tcp_k = run_cycles(scene, spp, k, cpath)
            c_render.append(tc_k)
            c_proc.append(tcp_k)
            c_imgs.append(rgb(cpath))
    h, w, _ = r_imgs[0].shape
    rv = variance_of_one_render(r_imgs)
    tp, tr = statistics.median(r_proc), statistics.median(r_render)
    if not have_mitsuba:
        row = {
            "name": name,
            "skipped": e.stderr.strip().splitlines()[-1],
            "spp": spp,
            "width": w,
            "height": h,
            "rendeq_process_seconds": tp,
            "rendeq_render_seconds": tr,
            "rendeq_variance": rv,
            "rendeq_efficiency_process": 1 / (rv * tp),
            "rendeq_efficiency_render": 1 / (rv * tr),
            "rendeq_mean": float(np.mean(np.stack(r_imgs))),
        }
        line = f"{name:<20} {w}x{h} {spp:>4} spp | time rendeq {tp:6.2f} s process, {tr:6.2f} s render; no mitsuba"
    else:
        mv, tm = variance_of_one_render(m_imgs), statistics.median(m_times)
        row, line = mitsuba_row(name, spp, w, h, tp, tr, tm, rv, mv, r_imgs, m_imgs)
        row, extra = sampler_rows(row, spp, rv, tp, tr, statistics.mean(r_reported), r_others, mv, tm, others)
        line += extra
    if a.cycles and not use_cycles:
        row["cycles_skipped"] = c_refusal
        line += f" | cycles: not translated ({c_refusal.split(': ', 1)[-1]})"
    elif use_cycles:
        cv = variance_of_one_render(c_imgs)
        tc, tcp = statistics.median(c_render), statistics.median(c_proc)
        cverdict = run(
            [rendeq, "diff", "--image-runs"] + [os.path.join(out, f"{name}_rendeq_{k}.exr") for k in range(1, a.runs + 1)]
            + ["--reference-runs"] + [os.path.join(out, f"{name}_cycles_{k}.exr") for k in range(1, a.runs + 1)]
        )
        row.update({
            "cycles_render_seconds": tc,
            "cycles_process_seconds": tcp,
            "cycles_variance": cv,
            "cycles_efficiency": 1 / (cv * tc),
            "cycles_efficiency_process": 1 / (cv * tcp),
            "cycles_agree": cverdict.returncode == 0,
            "cycles_mean": float(np.mean(np.stack(c_imgs))),
        })
        row["efficiency_ratio_cycles_process"] = row["rendeq_efficiency_process"] / row["cycles_efficiency"]
        row["efficiency_ratio_cycles_render"] = row["rendeq_efficiency_render"] / row["cycles_efficiency"]
        line += (
            f" || cycles {tc:6.2f} s render ({tcp:6.2f} s process) | variance ratio rendeq/cycles {rv / cv:5.2f}"
            f" | efficiency rendeq/cycles {row['efficiency_ratio_cycles_process']:5.2f}x"
            f" (render only {row['efficiency_ratio_cycles_render']:5.2f}x) | images vs cycles {'agree' if cverdict.returncode == 0 else 'DIFFER'}"
        )
    results.append(row)
    print(line)
    sys.stdout.flush()
if a.json:
    with open(a.json, "w") as f:
        json.dump({"machine": cpu, "threads": a.threads, "runs": a.runs, "scenes": results}, f, indent=2)
