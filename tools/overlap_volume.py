"""How much ice lies inside two pieces at once, per frame, measured with exact mesh booleans.

Reads frames written by `icefall sim SCENE --export-dae DIR` (every closed mesh is a piece),
intersects every pair of pieces whose bounding boxes overlap as exact solids (the `manifold3d`
package), and prints per frame: the share of the ice volume that lies inside two pieces, the
pair with the largest overlap relative to the smaller of its two pieces, and that share.

    python tools/overlap_volume.py DIR [--from FRAME] [--every K] [--json OUT]

Needs `pip install manifold3d numpy`. Frames come from the COLLADA reading of `dae_facts.py`
(node transforms composed as the spec says), independent of icefall's reader."""
import argparse
import glob
import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
from manifold3d import Manifold, Mesh

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from dae_facts import NS, _apply, _identity, _local, _mat_mul, _mesh  # noqa: E402


def pieces(path):
    """[(name, Manifold)] of the closed meshes of a frame, in world coordinates; a solid nested in
    another (an air bubble, a child of its piece) is part of that piece, not a piece."""
    root = ET.parse(path).getroot()
    geometries = {g.get("id"): g for g in root.iter(NS + "geometry")}
    out = []

    def walk(node, parent, in_piece=False):
        world = _mat_mul(parent, _local(node))
        ig = node.find(NS + "instance_geometry")
        if ig is not None and not in_piece:
            positions, tris = _mesh(geometries[ig.get("url")[1:]])
            verts = np.array([_apply(world, p) for p in positions], dtype=np.float64)
            mesh = Mesh(vert_properties=verts.astype(np.float32), tri_verts=np.array(tris, dtype=np.uint32))
            mesh.merge()
            try:
                solid = Manifold(mesh)
            except Exception:  # an open mesh (a wall, the floor): newer manifold3d raises
                solid = None
            if solid is not None and solid.status().name == "NoError" and solid.volume() > 0:
                out.append((node.get("name"), solid))
                in_piece = True
        for child in node.findall(NS + "node"):
            walk(child, world, in_piece)

    for vs in root.iter(NS + "visual_scene"):
        for node in vs.findall(NS + "node"):
            walk(node, _identity())
    return out


def overlap(path):
    """(total volume, overlap volume, worst share, worst pair) of one frame."""
    solids = pieces(path)
    boxes = [s.bounding_box() for _, s in solids]
    volumes = [s.volume() for _, s in solids]
    inside, worst, pair = 0.0, 0.0, None
    for i in range(len(solids)):
        for j in range(i + 1, len(solids)):
            a, b = boxes[i], boxes[j]
            if any(a[k] > b[k + 3] or b[k] > a[k + 3] for k in range(3)):
                continue
            v = (solids[i][1] ^ solids[j][1]).volume()
            if v <= 0:
                continue
            inside += v
            share = v / min(volumes[i], volumes[j])
            if share > worst:
                worst, pair = share, (solids[i][0], solids[j][0])
    return sum(volumes), inside, worst, pair


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--from", dest="first", type=int, default=0, help="the first frame measured")
    ap.add_argument("--every", type=int, default=1, help="measure every K-th frame from the first")
    ap.add_argument("--json", help="write the per-frame rows here")
    args = ap.parse_args()
    rows = []
    for path in sorted(glob.glob(os.path.join(args.dir, "frame_*.dae"))):
        frame = int(os.path.basename(path)[6:10])
        if frame < args.first or (frame - args.first) % args.every:
            continue
        total, inside, worst, pair = overlap(path)
        rows.append({"frame": frame, "volume": total, "overlap_percent": 100 * inside / total,
                     "worst_pair_percent": 100 * worst, "worst_pair": pair})
        print(f"frame {frame:4d}: {100 * inside / total:7.3f} % of the ice in two pieces; "
              f"worst pair {100 * worst:6.2f} % of the smaller {pair or ''}", flush=True)
    if rows:
        print(f"max over frames: {max(r['overlap_percent'] for r in rows):.3f} % of the volume, "
              f"worst pair {max(r['worst_pair_percent'] for r in rows):.2f} %")
    if args.json:
        with open(args.json + ".tmp", "w") as f:
            json.dump(rows, f, indent=1)
        os.replace(args.json + ".tmp", args.json)


if __name__ == "__main__":
    main()
