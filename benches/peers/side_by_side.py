"""Side-by-side comparison of rendeq, Mitsuba 3 (llvm_ad_rgb) and Cycles on one
scene, same resolution and thread count, in one run:

    python3 benches/peers/side_by_side.py scenes/cornell.toml --reference ref.exr \
        [--spp 64] [--seconds 10] [--threads 2] [--rounds 5] [--error-runs K] [--rr-depth D] \
        [--cycles-python /work/peers-venv/bin/python]

rendeq and Mitsuba run the same estimator: path tracing with MIS, Russian
roulette from the scene's rr_depth (or --rr-depth) with a throughput-based
survival probability. Each runs with its independent sampler and with its
stratified one (rendeq: Sobol; Mitsuba: multijitter, which had the lowest
MSE x time of Mitsuba's samplers on the Cornell box at 64 spp). Cycles keeps its
own roulette (it has no start-depth setting to translate).

1. Throughput: --rounds rounds (default 5); in each round every renderer
   renders --spp samples per pixel once, one after the other (in an order that
   rotates from round to round), so a drift of the shared machine's speed hits
   all of them alike. Printed: each renderer's
   median samples/s and the median over rounds of the paired ratios
   rendeq / renderer (each ratio taken within one round), with their range
   and the number of rounds in which rendeq was the faster.
2. Error at equal time: each renderer gets the spp that its measured throughput
   fits into --seconds, and the RMSE and relative MSE against the reference
   (a converged render, e.g. `rendeq render SCENE --spp 8192 --seed 12345`) are
   printed, with the time each render took (a render that missed the budget by
   more than 10 % is redone with its spp scaled to fit). With --error-runs K,
   each renderer renders K times (seeds 1..K) and the MSE is their mean.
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
ap.add_argument("--rounds", type=int, default=5)
ap.add_argument("--error-runs", type=int, default=1, help="equal-time renders per renderer (seeds 1..K); the MSE is their mean")
ap.add_argument("--rr-depth", type=int, default=None, help="overrides the scene's [render] rr_depth for rendeq and Mitsuba")
ap.add_argument("--cycles-python", default="/work/peers-venv/bin/python")
a = ap.parse_args()
rendeq = os.path.join(root, "target", "release", "rendeq")
tmp = tempfile.mkdtemp()


def run(cmd):
    """Runs cmd; returns its stdout, where every renderer prints its summary line."""
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
    return p.stdout


def rendeq_run(spp, out, seed, sampler="independent"):
    rr = ["--rr-depth", str(a.rr_depth)] if a.rr_depth is not None else []
    s = run([rendeq, "render", a.scene, "--spp", str(spp), "--threads", str(a.threads), "--seed", str(seed), "--sampler", sampler, *rr, "-o", out])
    return float(re.search(r"([0-9.]+) M samples/s", s).group(1)), spp


def peer_run(script, python, spp, out, seed, extra=()):
    # the peer scripts time their render after a warm-up render in the same process
    s = run([python, os.path.join(here, script), a.scene, "--spp", str(spp), "--threads", str(a.threads), "--runs", "1", "--seed", str(seed), "-o", out, *extra])
    # the summary line; a stratified sampler may round the count, so it reports the one taken
    m = re.findall(r"^(?:mitsuba|cycles) .*? spp (\d+) .*?([0-9.]+) M samples/s$", s, re.M)
    if not m:
        sys.exit(f"{script}: no summary line in its output:\n{s[-2000:]}")
    return float(m[-1][1]), int(m[-1][0])


def error(out):
    s = run([rendeq, "diff", out, a.reference])
    return float(re.search(r"rmse ([0-9.e+-]+)", s).group(1)), float(re.search(r"rel_mse ([0-9.e+-]+)", s).group(1))


mitsuba_rr = ["--rr-depth", str(a.rr_depth)] if a.rr_depth is not None else []
renderers = {
    "rendeq": lambda spp, out, seed: rendeq_run(spp, out, seed),
    "rendeq --sampler sobol": lambda spp, out, seed: rendeq_run(spp, out, seed, "sobol"),
    "mitsuba3 llvm_ad_rgb": lambda spp, out, seed: peer_run("mitsuba_render.py", sys.executable, spp, out, seed, mitsuba_rr),
    "mitsuba3 multijitter": lambda spp, out, seed: peer_run(
        "mitsuba_render.py", sys.executable, spp, out, seed, ["--sampler", "multijitter", *mitsuba_rr]
    ),
    "cycles (light tree off)": lambda spp, out, seed: peer_run("cycles_render.py", a.cycles_python, spp, out, seed),
}
with open(a.scene, "rb") as f:
    import tomllib

    w, h = tomllib.load(f)["camera"]["resolution"]
rounds = {name: [] for name in renderers}
names = list(renderers)
for r in range(a.rounds):
    # rotate the order: a run right after another was measured up to 5 % slower
    for name in names[r % len(names):] + names[: r % len(names)]:
        rounds[name].append(renderers[name](a.spp, os.path.join(tmp, "t.exr"), r + 1)[0])


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def paired(ours, name):
    """Median, min and max over rounds of ours / name, and the rounds ours was faster in."""
    rs = [x / y for x, y in zip(rounds[ours], rounds[name])]
    return median(rs), min(rs), max(rs), sum(r > 1 for r in rs)


def paired_cell(ours, name):
    if ours == name:
        return "1"
    med, lo, hi, wins = paired(ours, name)
    return f"{med:.2f} ({lo:.2f} - {hi:.2f}, faster in {wins}/{len(rounds[name])})"


rates = {name: median(xs) for name, xs in rounds.items()}
for r in range(a.rounds):
    order = names[r % len(names):] + names[: r % len(names)]
    print(f"round {r + 1}: " + ", ".join(f"{name} {rounds[name][r]:.3f}" for name in order))
print()
print(f"## Throughput: {os.path.basename(a.scene)} {w}x{h}, {a.spp} spp, {a.threads} threads, {a.rounds} interleaved rounds\n")
print("Paired ratios: median over rounds (min - max, rounds in which rendeq was the faster).\n")
print("| renderer | M samples/s (median) | min - max | rendeq / renderer | rendeq sobol / renderer |\n| --- | --- | --- | --- | --- |")
for name, xs in rounds.items():
    print(f"| {name} | {rates[name]:.3f} | {min(xs):.3f} - {max(xs):.3f} | {paired_cell('rendeq', name)} | {paired_cell('rendeq --sampler sobol', name)} |")
print(f"\n## Error at equal time ({a.seconds:.0f} s budget each)\n")
print("Each renderer gets the spp its median rate fits into the budget. A renderer whose rate")
print("depends on the spp (Mitsuba's multijitter slows down at high counts) is run again with the")
print("spp scaled by budget / time taken if it missed the budget by more than 10 %.\n")
print("'RMSE at budget' scales the RMSE by sqrt(time taken / budget), exact for independent")
print("samples and lenient towards an over-budget stratified sampler (whose error falls faster).\n")
print(f"With --error-runs {a.error_runs}: each renderer renders that many times (seeds 1..{a.error_runs})")
print("at its equal-time spp; RMSE is the root of the mean MSE over the runs, 'range' the")
print("runs' own RMSE at budget (a few hundred light-edge pixels carry most of the error, so")
print("one run's RMSE is itself noisy).\n")
print("| renderer | spp | time taken (s, mean) | RMSE | RMSE at budget | range | relative MSE | RMSE at budget, renderer / rendeq |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
errs = {}
for name, fn in renderers.items():
    spp = max(1, int(a.seconds * rates[name] * 1e6 / (w * h)))
    out = os.path.join(tmp, f"eq_{len(errs)}.exr")
    for attempt in range(3):
        rate, taken = fn(spp, out, 1)
        secs = taken * w * h / (rate * 1e6)
        if abs(secs / a.seconds - 1) <= 0.1 or attempt == 2:
            break
        spp = max(1, int(taken * a.seconds / secs))
    runs = [(secs, *error(out))]
    for seed in range(2, a.error_runs + 1):
        rate, _ = fn(taken, out, seed)
        runs.append((taken * w * h / (rate * 1e6), *error(out)))
    k = len(runs)
    mse = sum(r ** 2 for _, r, _ in runs) / k
    scaled = [r * (t / a.seconds) ** 0.5 for t, r, _ in runs]
    mse_budget = sum(x ** 2 for x in scaled) / k
    errs[name] = (taken, sum(t for t, _, _ in runs) / k, mse ** 0.5, mse_budget ** 0.5, min(scaled), max(scaled), sum(rel for _, _, rel in runs) / k)
for name, (spp, secs, rmse, scaled, lo, hi, rel) in errs.items():
    print(f"| {name} | {spp} | {secs:.1f} | {rmse:.4e} | {scaled:.4e} | {lo:.3e} - {hi:.3e} | {rel:.4e} | {scaled / errs['rendeq'][3]:.2f} |")
