"""Writes a copy of a rendeq scene whose non-emissive OBJ meshes are split
into 4^levels triangles each, for throughput comparisons on a large mesh:

    python3 benches/peers/dense_scene.py scenes/cornell.toml OUTDIR [--levels 6]

Each triangle is split at its edge midpoints, `--levels` times; midpoints are
shared between neighbours, so the mesh stays watertight. The split triangles
lie in the planes of the originals, so the scene renders the same image (a
reference of the original scene serves), while every ray traverses a deep BVH.
Emissive meshes are copied as they are, so light sampling does not change.
Prints the path of the new scene file and its triangle count.
"""
import argparse
import os
import re
import tomllib

ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("outdir")
ap.add_argument("--levels", type=int, default=6)
a = ap.parse_args()
if a.levels < 0:
    raise SystemExit(f"--levels must be >= 0, got {a.levels}")

with open(a.scene, "rb") as f:
    scene = tomllib.load(f)
base = os.path.dirname(os.path.abspath(a.scene))
emissive = {m["name"] for m in scene.get("material", []) if max(m.get("emission", [0, 0, 0])) > 0}


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                verts.append(tuple(float(x) for x in p[1:4]))
            elif p[0] == "f":
                idx = [int(x.split("/")[0]) for x in p[1:]]
                if len(idx) != 3:
                    raise SystemExit(f"{path}: only triangles are split, found a face of {len(idx)} vertices")
                faces.append(tuple(i - 1 for i in idx))
    return verts, faces


def split(verts, faces):
    verts = list(verts)
    mid = {}

    def m(i, j):
        key = (min(i, j), max(i, j))
        if key not in mid:
            mid[key] = len(verts)
            verts.append(tuple((verts[i][k] + verts[j][k]) / 2 for k in range(3)))
        return mid[key]

    out = []
    for a_, b, c in faces:
        ab, bc, ca = m(a_, b), m(b, c), m(c, a_)
        out += [(a_, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return verts, out


os.makedirs(a.outdir, exist_ok=True)
text = open(a.scene).read()
total = 0
for sh in scene.get("shape", []):
    if sh.get("type") != "obj":
        continue
    src = os.path.join(base, sh["file"])
    verts, faces = read_obj(src)
    if sh.get("material") not in emissive:
        for _ in range(a.levels):
            verts, faces = split(verts, faces)
    total += len(faces)
    dst = os.path.join(os.path.abspath(a.outdir), os.path.basename(src))
    with open(dst, "w") as f:
        f.writelines("v %r %r %r\n" % v for v in verts)
        f.writelines("f %d %d %d\n" % (i + 1, j + 1, k + 1) for i, j, k in faces)
    text = re.sub(r'file\s*=\s*"%s"' % re.escape(sh["file"]), 'file = "%s"' % dst, text)
name = os.path.splitext(os.path.basename(a.scene))[0]
out = os.path.join(a.outdir, f"{name}_dense.toml")
with open(out, "w") as f:
    f.write(text)
print(out, total, "triangles")
