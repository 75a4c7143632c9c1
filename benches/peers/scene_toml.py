"""Reads the subset of a rendeq scene file the peer scripts translate:
camera, render, lambert materials (albedo, emission, two_sided) and obj / quad /
sphere shapes without transforms. Anything else is refused, so a comparison is
never silently made on a different scene."""
import argparse
import os
import tomllib


def load(path):
    with open(path, "rb") as f:
        s = tomllib.load(f)
    base = os.path.dirname(os.path.abspath(path))
    mats = {}
    for m in s.get("material", []):
        if m.get("type") != "lambert" or set(m) - {"name", "type", "albedo", "emission", "two_sided"}:
            raise SystemExit(f"{path}: material {m.get('name')}: only plain lambert materials are translated")
        mats[m["name"]] = m
    shapes = []
    for i, sh in enumerate(s.get("shape", [])):
        if "transform" in sh:
            raise SystemExit(f"{path}: shape #{i + 1}: transforms are not translated")
        sh = dict(sh)
        if sh["type"] == "obj":
            sh["file"] = os.path.join(base, sh["file"])
        sh["mat"] = mats[sh["material"]]
        shapes.append(sh)
    r = s.get("render", {})
    # the defaults are rendeq's (src/scene/file.rs): keep them in step
    render = {"spp": r.get("spp", 16), "max_depth": r.get("max_depth", -1), "rr_depth": r.get("rr_depth", 3), "seed": r.get("seed", 0)}
    return s["camera"], render, shapes


def quad_obj(sh, path):
    """Writes a quad shape as a two-triangle OBJ with the same winding (normal edge_u x edge_v)."""
    c, u, v = sh["corner"], sh["edge_u"], sh["edge_v"]
    pts = [c, [c[i] + u[i] for i in range(3)], [c[i] + u[i] + v[i] for i in range(3)], [c[i] + v[i] for i in range(3)]]
    with open(path, "w") as f:
        for p in pts:
            f.write("v %r %r %r\n" % tuple(p))
        f.write("f 1 2 3\nf 1 3 4\n")
    return path


def mitsuba_shape(sh, tmp, i):
    """The Mitsuba 3 dict of shape `sh` (the i-th) without its BSDF and emitter:
    OBJs with face normals (rendeq shades them flat unless they carry vertex
    normals, which load() would have refused), quads as two-triangle OBJs in
    `tmp`, analytic spheres."""
    if sh["type"] == "obj":
        return {"type": "obj", "filename": sh["file"], "face_normals": True}
    if sh["type"] == "quad":
        return {"type": "obj", "filename": quad_obj(sh, os.path.join(tmp, f"quad{i}.obj")), "face_normals": True}
    if sh["type"] == "sphere":
        return {"type": "sphere", "center": sh["center"], "radius": sh["radius"]}
    raise SystemExit(f"unsupported shape {sh['type']}")


def parse_args(default_output, extra=()):
    """The command line shared by the peer scripts: SCENE --spp --threads --runs
    --seed --resolution -o, plus `extra` (a list of (flag, add_argument kwargs)).
    Timed run r (from 0) renders with seed --seed + r."""
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, default=None)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--resolution", default=None)
    ap.add_argument("-o", "--output", default=default_output)
    for flag, kwargs in extra:
        ap.add_argument(flag, **kwargs)
    return ap.parse_args()


def settings(a):
    """Loads the scene named on the command line and applies --spp and --resolution:
    returns (camera, render, shapes, spp, width, height)."""
    cam, render, shapes = load(a.scene)
    spp = a.spp or render["spp"]
    if getattr(a, "rr_depth", None) is not None:
        render["rr_depth"] = a.rr_depth
    w, h = cam["resolution"]
    if a.resolution:
        w, h = map(int, a.resolution.lower().split("x"))
    return cam, render, shapes, spp, w, h
