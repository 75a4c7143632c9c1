"""Writes a copy of a rendeq scene whose non-emissive OBJ meshes have every
triangle split into 4^levels, for throughput comparisons on a large mesh:

    python3 benches/peers/dense_scene.py scenes/cornell.toml OUTDIR [--levels 6]

Each triangle is split at its edge midpoints, `--levels` times; midpoints are
shared between neighbours, so the mesh stays watertight. The split triangles
lie in the planes of the originals (to f32 rounding), so the scene renders
the same image (a reference of the original scene serves), while every ray
traverses a deep BVH. Emissive meshes are copied byte for byte, so light
sampling does not change. Only what the peer scripts translate is accepted:
OBJ meshes of positions and faces (no normals, uvs or MTL materials; the
scene's shapes name their materials) and no textures or environment maps,
whose paths the copy would break. Prints the new scene file and its triangle
count.
"""
import argparse
import os
import re
import shutil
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
if "environment" in scene:
    raise SystemExit(f"{a.scene}: [environment] is not supported (its map's path would break)")
for m in scene.get("material", []):
    if any(k.endswith(("_texture", "_map")) for k in m):
        raise SystemExit(f"{a.scene}: material {m.get('name')}: textures are not supported")
emissive = {m["name"] for m in scene.get("material", []) if max(m.get("emission", [0, 0, 0])) > 0}


def read_obj(path):
    """Positions and triangles (polygons as fans, as tobj triangulates them)."""
    verts, faces = [], []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            p = line.split()
            if not p or p[0] in ("#", "o", "g", "s"):
                continue
            if p[0] == "v":
                verts.append(tuple(float(x) for x in p[1:4]))
            elif p[0] == "f":
                # 1-based, or negative: relative to the vertices read so far
                idx = [int(x.split("/")[0]) for x in p[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                if len(idx) < 3 or not all(0 <= i < len(verts) for i in idx):
                    raise SystemExit(f"{path}:{n}: bad face {line.strip()!r}")
                faces += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
            else:
                raise SystemExit(f"{path}:{n}: '{p[0]}' is not supported (only v and f lines are copied)")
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
written = {}  # scene's file string -> (output path, split or not)
for i, sh in enumerate(scene.get("shape", [])):
    if sh.get("type") != "obj":
        continue
    if "material" not in sh:
        raise SystemExit(f"{a.scene}: shape #{i + 1}: needs a `material` (MTL materials are not copied)")
    dense = sh["material"] not in emissive
    if sh["file"] in written:
        if written[sh["file"]][1] != dense:
            raise SystemExit(f"{a.scene}: {sh['file']} is used by an emissive and a non-emissive shape")
        continue
    src = os.path.join(base, sh["file"])
    verts, faces = read_obj(src)
    dst = os.path.join(os.path.abspath(a.outdir), f"shape{i + 1}_{os.path.basename(src)}")
    if dense:
        for _ in range(a.levels):
            verts, faces = split(verts, faces)
        with open(dst, "w") as f:
            f.writelines("v %r %r %r\n" % v for v in verts)
            f.writelines("f %d %d %d\n" % (i + 1, j + 1, k + 1) for i, j, k in faces)
    else:
        shutil.copyfile(src, dst)
    total += len(faces)
    written[sh["file"]] = (dst, dense)
    pattern = r"""file\s*=\s*(["'])%s\1""" % re.escape(sh["file"])
    text, n = re.subn(pattern, lambda m: 'file = "%s"' % dst.replace("\\", "/"), text)
    if n == 0:
        raise SystemExit(f"{a.scene}: cannot find `file = \"{sh['file']}\"` to rewrite")
name = os.path.splitext(os.path.basename(a.scene))[0]
out = os.path.join(a.outdir, f"{name}_dense.toml")
with open(out, "w") as f:
    f.write(text)
print(out, total, "triangles")
