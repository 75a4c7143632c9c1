"""Reads the subset of a rendeq scene file the peer scripts translate:
camera, render, lambert materials (albedo, emission, two_sided) and obj / quad /
sphere shapes without transforms. Anything else is refused, so a comparison is
never silently made on a different scene.

`load` / `settings` (used by the Mitsuba scripts) keep that subset. `load_full`
/ `settings(a, full=True)` (used by cycles_render.py) also accept shape
`transform`s (returned as a 4x4 row-major matrix in sh["matrix"]), OBJ
`smooth_normals`, Lambert `albedo_texture` (path resolved against the scene
file) and the `[environment]` table (returned with its paths resolved, or
None)."""
import argparse
import math
import os
import tomllib

LAMBERT_FIELDS = {"name", "type", "albedo", "emission", "two_sided"}
SHAPE_FIELDS = {
    "obj": {"type", "name", "file", "material"},
    "quad": {"type", "name", "corner", "edge_u", "edge_v", "material"},
    "sphere": {"type", "name", "center", "radius", "material"},
}


def _matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def transform_matrix(t):
    """The 4x4 (row-major, acting on column vectors) matrix of a rendeq
    `transform` table: `matrix`, or scale, then rotate, then translate."""
    if "matrix" in t:
        m = t["matrix"]
        if set(t) != {"matrix"} or len(m) != 16:
            raise SystemExit(f"transform {t}: `matrix` takes 16 numbers and nothing else")
        return [list(map(float, m[4 * i:4 * i + 4])) for i in range(4)]
    if set(t) - {"scale", "rotate", "translate"}:
        raise SystemExit(f"transform {t}: unknown field")
    s = t.get("scale", 1.0)
    sx, sy, sz = (s, s, s) if isinstance(s, (int, float)) else s
    S = [[sx, 0, 0, 0], [0, sy, 0, 0], [0, 0, sz, 0], [0, 0, 0, 1]]
    R = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    if "rotate" in t:
        ax = t["rotate"]["axis"]
        n = math.sqrt(sum(x * x for x in ax))
        x, y, z = (c / n for c in ax)
        th = math.radians(t["rotate"]["angle"])
        c, si, C = math.cos(th), math.sin(th), 1 - math.cos(th)
        R = [  # Rodrigues, right-handed
            [c + x * x * C, x * y * C - z * si, x * z * C + y * si, 0],
            [y * x * C + z * si, c + y * y * C, y * z * C - x * si, 0],
            [z * x * C - y * si, z * y * C + x * si, c + z * z * C, 0],
            [0, 0, 0, 1],
        ]
    tx, ty, tz = t.get("translate", [0, 0, 0])
    T = [[1, 0, 0, tx], [0, 1, 0, ty], [0, 0, 1, tz], [0, 0, 0, 1]]
    return _matmul(T, _matmul(R, S))


def _load(path, full):
    with open(path, "rb") as f:
        s = tomllib.load(f)
    base = os.path.dirname(os.path.abspath(path))
    mats = {}
    for m in s.get("material", []):
        allowed = LAMBERT_FIELDS | ({"albedo_texture"} if full else set())
        if m.get("type") != "lambert" or set(m) - allowed:
            raise SystemExit(f"{path}: material {m.get('name')}: only plain lambert materials are translated")
        m = dict(m)
        if "albedo_texture" in m:
            m["albedo_texture"] = os.path.join(base, m["albedo_texture"])
            m.setdefault("albedo", [1.0, 1.0, 1.0])  # rendeq's default with a texture
        mats[m["name"]] = m
    shapes = []
    for i, sh in enumerate(s.get("shape", [])):
        if not full:
            if "transform" in sh:
                raise SystemExit(f"{path}: shape #{i + 1}: transforms are not translated")
        else:
            allowed = set(SHAPE_FIELDS.get(sh["type"], ()))
            if sh["type"] in ("obj", "quad"):
                allowed.add("transform")
            if sh["type"] == "obj":
                allowed.add("smooth_normals")
            if sh["type"] not in SHAPE_FIELDS or set(sh) - allowed:
                raise SystemExit(f"{path}: shape #{i + 1}: fields {sorted(set(sh) - allowed)} of {sh['type']} are not translated")
        sh = dict(sh)
        if sh["type"] == "obj":
            sh["file"] = os.path.join(base, sh["file"])
        if full and "transform" in sh:
            sh["matrix"] = transform_matrix(sh["transform"])
        sh["mat"] = mats[sh["material"]]
        shapes.append(sh)
    r = s.get("render", {})
    # the defaults are rendeq's (src/scene/file.rs): keep them in step
    render = {"spp": r.get("spp", 16), "max_depth": r.get("max_depth", -1), "rr_depth": r.get("rr_depth", 3), "seed": r.get("seed", 0)}
    env = s.get("environment")
    if full and env is not None:
        env = dict(env)
        if set(env) - {"type", "file", "files", "radiance", "scale", "rotate_y"}:
            raise SystemExit(f"{path}: [environment]: unknown fields {sorted(set(env) - {'type', 'file', 'files', 'radiance', 'scale', 'rotate_y'})}")
        env.setdefault("scale", 1.0)
        env.setdefault("rotate_y", 0.0)
        if "file" in env:
            env["file"] = os.path.join(base, env["file"])
        if "files" in env:
            env["files"] = [os.path.join(base, f) for f in env["files"]]
    return s["camera"], render, shapes, env


def cycles_refusal(path):
    """None if cycles_render.py translates the scene faithfully, else the reason."""
    try:
        _, _, shapes, env = load_full(path)
    except SystemExit as e:
        return str(e)
    if env is not None and env.get("type") not in ("constant", "latlong"):
        return f"{path}: [environment] type {env.get('type')}: Cycles has no cubemap world texture"
    for i, sh in enumerate(shapes):
        if sh["type"] == "sphere":
            return f"{path}: shape #{i + 1}: analytic spheres are not translated for Cycles"
        if sh["mat"].get("two_sided") and any(x > 0 for x in sh["mat"].get("emission", [0])):
            return f"{path}: shape #{i + 1}: two-sided emitters are not translated for Cycles"
    return None


def load(path):
    """Camera, render settings and shapes of a scene without an environment
    (the scripts that use it translate no sky, so a scene with one is an
    error rather than a render without its light)."""
    cam, render, shapes, env = _load(path, full=False)
    if env is not None:
        raise SystemExit(f"{path}: [environment] is not translated by this script (use suite.py, which exports the scene with `rendeq export mitsuba`)")
    return cam, render, shapes


def load_full(path):
    """As `load`, with transforms, smooth_normals, albedo_texture and the
    environment: returns (camera, render, shapes, environment or None)."""
    return _load(path, full=True)


def quad_obj(sh, path, uv=False):
    """Writes a quad shape as a two-triangle OBJ with the same winding (normal
    edge_u x edge_v); with `uv`, also rendeq's quad uvs ((0, 0) at corner, u
    along edge_u, v along edge_v)."""
    c, u, v = sh["corner"], sh["edge_u"], sh["edge_v"]
    pts = [c, [c[i] + u[i] for i in range(3)], [c[i] + u[i] + v[i] for i in range(3)], [c[i] + v[i] for i in range(3)]]
    with open(path, "w") as f:
        for p in pts:
            f.write("v %r %r %r\n" % tuple(p))
        if uv:
            f.write("vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
        else:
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


def settings(a, full=False):
    """Loads the scene named on the command line and applies --spp and --resolution:
    returns (camera, render, shapes, spp, width, height), and with `full`
    (load_full) the environment as a seventh element."""
    if full:
        cam, render, shapes, env = load_full(a.scene)
    else:
        cam, render, shapes = load(a.scene)
    spp = a.spp or render["spp"]
    if getattr(a, "rr_depth", None) is not None:
        render["rr_depth"] = a.rr_depth
    w, h = cam["resolution"]
    if a.resolution:
        w, h = map(int, a.resolution.lower().split("x"))
    if full:
        return cam, render, shapes, spp, w, h, env
    return cam, render, shapes, spp, w, h
