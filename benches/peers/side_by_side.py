"""Side-by-side comparison of rendeq, Mitsuba 3 (llvm_ad_rgb) and Cycles on one
scene, same resolution and thread count, in one run:

    python3 benches/peers/side_by_side.py scenes/cornell.toml --reference ref.exr \
        [--spp 64] [--seconds 10] [--threads 2] [--cycles-python /work/peers-venv/bin/python]

1. Throughput: each renderer renders --spp samples per pixel; the median
   samples/s of 3 runs is printed.
2. Error at equal time: each renderer gets the spp that its measured throughput
   fits into --seconds, and the RMSE and relative MSE against the reference
   (a converged render, e.g. `rendeq render SCENE --spp 8192 --seed 12345`) are printed.
Build rendeq first (`cargo build --release`).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(here))
ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("--reference", required=True)
ap.add_argument("--spp", type=int, default=64)
ap.add_argument("--seconds", type=float, default=10.0)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--cycles-python", default="/work/peers-venv/bin/python")
a = ap.parse_args()
rendeq = os.path.join(root, "target", "release", "rendeq")
tmp = tempfile.mkdtemp()


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
    return p.stdout + p.stderr


def rendeq_run(spp, out, runs=3, sampler="independent"):
    rates = []
    for i in range(runs):
        s = run([rendeq, "render", a.scene, "--spp", str(spp), "--threads", str(a.threads), "--seed", str(i + 1), "--sampler", sampler, "-o", out])
        rates.append(float(re.search(r"([0-9.]+) M samples/s", s).group(1)))
    return sorted(rates)[len(rates) // 2]


def peer_run(script, python, spp, out, runs=3, extra=()):
    s = run([python, os.path.join(here, script), a.scene, "--spp", str(spp), "--threads", str(a.threads), "--runs", str(runs), "-o", out, *extra])
    return float(re.findall(r"([0-9.]+) M samples/s", s)[-1])


def error(out):
    s = run([rendeq, "diff", out, a.reference])
    return float(re.search(r"rmse ([0-9.e+-]+)", s).group(1)), float(re.search(r"rel_mse ([0-9.e+-]+)", s).group(1))


renderers = {
    "rendeq": lambda spp, out, runs=3: rendeq_run(spp, out, runs),
    "rendeq --sampler sobol": lambda spp, out, runs=3: rendeq_run(spp, out, runs, "sobol"),
    "mitsuba3 llvm_ad_rgb": lambda spp, out, runs=3: peer_run("mitsuba_render.py", sys.executable, spp, out, runs),
    "cycles (light tree off)": lambda spp, out, runs=3: peer_run("cycles_render.py", a.cycles_python, spp, out, runs),
}
with open(a.scene, "rb") as f:
    import tomllib

    w, h = tomllib.load(f)["camera"]["resolution"]
rates = {}
print(f"## Throughput: {os.path.basename(a.scene)} {w}x{h}, {a.spp} spp, {a.threads} threads (median of 3)\n")
print("| renderer | M samples/s | ratio rendeq / renderer |\n| --- | --- | --- |")
for name, fn in renderers.items():
    rates[name] = fn(a.spp, os.path.join(tmp, "t.exr"))
for name, r in rates.items():
    print(f"| {name} | {r:.3f} | {rates['rendeq'] / r:.2f} |")
print(f"\n## Error at equal time ({a.seconds:.0f} s budget each)\n")
print("| renderer | spp | RMSE | relative MSE | RMSE ratio renderer / rendeq |\n| --- | --- | --- | --- | --- |")
errs = {}
for name, fn in renderers.items():
    spp = max(1, int(a.seconds * rates[name] * 1e6 / (w * h)))
    out = os.path.join(tmp, f"eq_{len(errs)}.exr")
    fn(spp, out, 1)
    errs[name] = (spp, *error(out))
for name, (spp, rmse, rel) in errs.items():
    print(f"| {name} | {spp} | {rmse:.4e} | {rel:.4e} | {rmse / errs['rendeq'][1]:.2f} |")
