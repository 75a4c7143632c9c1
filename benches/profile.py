#!/usr/bin/env python3
"""Where a render's time goes, by component: samples `rendeq render` with
`perf record` (the cpu-clock event, since virtual machines often expose no
hardware counters) and gives each sample to the component of the innermost
rendeq source file in its inline chain (addr2line -i over the binary's debug
information, which the release profile keeps).

    python3 benches/profile.py [--rendeq BIN] [--spp N] [--json OUT] SCENE...

Prints one table row per scene: the share of the render's samples in each
component (traversal, environment, lights, BSDF, sampler, film, integrator,
camera, math library, kernel, other) and, apart, the share spent loading the scene
and building the BVH and writing the images, which the render shares
exclude. The components are the
source files of `COMPONENTS`; a sample in the C math library (atan2f, sinf,
...) has no rendeq frame and is counted as `libm`; one in the kernel (page faults
of the film's first touch, the threads' start) as `kernel`.

Needs `perf` and `addr2line` (binutils). The figures in docs/performance.md
were made with it.
"""

import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile

# (component, path prefixes under src/), first match wins
COMPONENTS = [
    ("output", ["provenance.rs", "image_io.rs", "render_state.rs"]),
    ("build", ["accel/sah.rs", "accel/collapse.rs", "accel/huge_pages.rs", "scene/", "prepared.rs",
               "bundled.rs"]),
    ("traversal", ["accel/", "accel.rs", "shape.rs"]),
    ("environment", ["light/environment.rs", "bilinear_distribution.rs", "texture.rs"]),
    ("lights", ["light/", "distribution.rs"]),
    ("bsdf", ["bsdf/", "material.rs", "normal_map.rs"]),
    ("sampler", ["sampler.rs"]),
    ("film", ["film.rs", "repro_sum.rs", "filter.rs"]),
    ("camera", ["camera.rs"]),
    ("integrator", ["integrator/", "render.rs", "frame.rs", "warp.rs", "color.rs", "parallel.rs"]),
]
# by the (demangled) function name, for a sample whose inline chain has no
# rendeq source file (a library function, or rendeq code attributed to the
# std source it inlined): (component, substrings), first match wins
BY_NAME = [
    ("output", ["miniz_oxide", "png::", "exr::", "image_io", "provenance", "render_state", "rayon_core::registry"]),
    ("build", ["obvhs", "tobj", "rendeq::scene", "rendeq::accel::sah", "rendeq::accel::collapse",
               "rendeq::prepared"]),
    ("environment", ["bilinear_distribution", "light::environment", "rendeq::texture"]),
    ("traversal", ["rendeq::accel", "rendeq::shape", "intersect_with"]),
    ("lights", ["rendeq::light", "rendeq::distribution"]),
    ("bsdf", ["rendeq::bsdf", "rendeq::material"]),
    ("sampler", ["rendeq::sampler"]),
    ("film", ["rendeq::film", "repro_sum"]),
    ("integrator", ["rendeq::integrator", "rendeq::render"]),
]
# by the crate a frame's source file is in
CRATES = [
    ("output", ["/miniz_oxide-", "/png-", "/exr-", "/fdeflate-", "/flate2-", "/zune-"]),
    ("build", ["/obvhs-", "/tobj-", "/toml-", "/serde"]),
    # the 128-bit integer conversions of the exact film sums (src/repro_sum.rs)
    ("film", ["compiler-builtins"]),
]
# components outside the render loop: reported apart
APART = ("build", "output")
ORDER = ["traversal", "environment", "lights", "bsdf", "sampler", "film", "camera", "integrator",
         "libm", "kernel", "other"]


def text_segment(binary):
    """(file offset, virtual address) of the executable LOAD segment."""
    out = subprocess.run(["readelf", "-lW", binary], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        f = line.split()
        # LOAD Offset VirtAddr PhysAddr FileSiz MemSiz Flg... Align
        if f and f[0] == "LOAD" and "E" in "".join(f[6:-1]):
            return int(f[1], 16), int(f[2], 16)
    sys.exit(f"{binary}: no executable LOAD segment")


def classify(chain):
    """The component of an inline chain [(function, file)], innermost first."""
    for _, path in chain:
        for comp, crates in CRATES:
            if any(c in path for c in crates):
                return comp
        m = re.search(r"/src/(.+)$", path)
        if not m or "/rustc/" in path or "/.cargo/" in path:
            continue
        rel = m.group(1)
        for comp, prefixes in COMPONENTS:
            if any(rel.startswith(p) for p in prefixes):
                return comp
        return "other"
    for fn, _ in reversed(chain):
        for comp, names in BY_NAME:
            if any(n in fn for n in names):
                return comp
    return None


def profile(rendeq, scene, spp, freq):
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "perf.data")
        subprocess.run(["perf", "record", "-q", "-F", str(freq), "-o", data, rendeq, "render", scene,
                        "--spp", str(spp), "-o", os.path.join(tmp, "out.exr")],
                       check=True, capture_output=True)
        mmaps = subprocess.run(["perf", "script", "-i", data, "--show-mmap-events", "-F", "ip,dso,sym"],
                               capture_output=True, text=True).stdout
    binary = os.path.realpath(rendeq)
    base = None
    ips, other = [], collections.Counter()
    for line in mmaps.splitlines():
        m = re.search(r"\[(0x[0-9a-f]+)\((0x[0-9a-f]+)\) @ (0x[0-9a-f]+) .*r-xp (\S+)$", line)
        if m and os.path.realpath(m.group(4)) == binary:
            base = (int(m.group(1), 16), int(m.group(3), 16))
            continue
        f = line.split()
        if len(f) < 2 or line.startswith("PERF_RECORD"):
            continue
        ip, dso = f[0], f[-1]
        if binary in dso or "rendeq" in dso:
            ips.append(int(ip, 16))
        elif "libm" in dso:
            other["libm"] += 1
        elif "kernel" in dso:
            other["kernel"] += 1
        else:
            other["other"] += 1
    if base is None:
        sys.exit(f"{scene}: no mapping of {binary} in the profile")
    seg_off, seg_vaddr = text_segment(binary)
    addrs = [hex(ip - base[0] + base[1] - seg_off + seg_vaddr) for ip in ips]
    out = subprocess.run(["addr2line", "-e", binary, "-i", "-f", "-C", "-a"], input="\n".join(addrs),
                         capture_output=True, text=True, check=True).stdout
    counts = collections.Counter(other)
    chain = None
    for line in out.splitlines() + ["0x"]:
        if line.startswith("0x"):
            if chain is not None:
                comp = classify(chain) or "other"
                counts[comp] += 1
                if comp == "other" and os.environ.get("PROFILE_DEBUG"):
                    print("other:", chain[:3], file=sys.stderr)
            chain, fn = [], None
        elif fn is None:
            fn = line
        else:
            chain.append((fn, line.split(":")[0]))
            fn = None
    apart = sum(counts.pop(c, 0) for c in APART)
    total = sum(counts.values())
    return {c: counts.get(c, 0) / total for c in ORDER}, apart / (total + apart), total + apart


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--rendeq", default="target/release/rendeq")
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--freq", type=int, default=999, help="samples per second and thread")
    ap.add_argument("--json")
    args = ap.parse_args()
    rows = {}
    print(f"{'scene':28s} " + " ".join(f"{c:>11s}" for c in ORDER) + "  load/build/output  samples")
    for scene in args.scenes:
        shares, build, n = profile(args.rendeq, scene, args.spp, args.freq)
        rows[scene] = {"render_shares": shares, "load_build_output_share": build, "samples": n}
        print(f"{os.path.basename(scene):28s} " + " ".join(f"{100 * shares[c]:10.1f}%" for c in ORDER)
              + f"  {100 * build:16.1f}%  {n:7d}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"spp": args.spp, "scenes": rows}, f, indent=1)


if __name__ == "__main__":
    main()
