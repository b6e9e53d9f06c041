#!/usr/bin/env python3
"""Imports a .dae (e.g. one written by icefall) into real Blender and reports what Blender made of it.

    python3 tools/check_blender_import.py FILE.dae [--objects N] [--meshes N]
                                          [--bbox MINX MINY MINZ MAXX MAXY MAXZ] [--tol 1e-4]

Needs Blender as a Python module (`pip install bpy==4.5.15`, about 350 MB), so it is not part of
CI. Prints one JSON object: object counts by type, per-mesh triangle counts, materials, lights
(type, power), cameras (horizontal field of view) and the world bounding box of all meshes.
With --objects / --meshes / --bbox it checks those facts and exits 1 on a mismatch.
"""
import argparse
import json
import math
import sys

import bpy
from mathutils import Vector


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("--objects", type=int, help="expected number of objects of any type")
    ap.add_argument("--meshes", type=int, help="expected number of mesh objects")
    ap.add_argument("--bbox", type=float, nargs=6, help="expected world bbox of all meshes")
    ap.add_argument("--tol", type=float, default=1e-4, help="bbox tolerance (relative to its size)")
    args = ap.parse_args()

    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.wm.collada_import(filepath=args.file)
    if result != {"FINISHED"}:
        print(f"error: Blender did not import {args.file}: {result}", file=sys.stderr)
        return 1

    objects = list(bpy.context.scene.objects)
    counts = {}
    for o in objects:
        counts[o.type] = counts.get(o.type, 0) + 1
    lo = Vector((math.inf,) * 3)
    hi = Vector((-math.inf,) * 3)
    meshes = {}
    for o in objects:
        if o.type != "MESH":
            continue
        me = o.data
        me.calc_loop_triangles()
        meshes[o.name] = {
            "triangles": len(me.loop_triangles),
            "materials": [m.name if m else None for m in me.materials],
            "parent": o.parent.name if o.parent else None,
        }
        for v in me.vertices:
            p = o.matrix_world @ v.co
            lo = Vector(map(min, lo, p))
            hi = Vector(map(max, hi, p))
    lights = [
        {"name": o.name, "type": o.data.type, "energy_w": o.data.energy,
         "position": list(o.matrix_world.translation)}
        for o in objects if o.type == "LIGHT"
    ]
    cameras = [
        {"name": o.name, "xfov_deg": math.degrees(o.data.angle_x), "position": list(o.matrix_world.translation)}
        for o in objects if o.type == "CAMERA"
    ]
    report = {
        "file": args.file,
        "objects": len(objects),
        "by_type": counts,
        "meshes": meshes,
        "mesh_triangles": sum(m["triangles"] for m in meshes.values()),
        "lights": lights,
        "cameras": cameras,
        "bbox_min": list(lo) if meshes else None,
        "bbox_max": list(hi) if meshes else None,
    }
    print(json.dumps(report, indent=1))

    failures = []
    if args.objects is not None and len(objects) != args.objects:
        failures.append(f"{len(objects)} objects, expected {args.objects}")
    if args.meshes is not None and len(meshes) != args.meshes:
        failures.append(f"{len(meshes)} meshes, expected {args.meshes}")
    if args.bbox is not None:
        want_lo, want_hi = Vector(args.bbox[:3]), Vector(args.bbox[3:])
        scale = max((want_hi - want_lo).length, 1e-12)
        if not meshes or (lo - want_lo).length > args.tol * scale or (hi - want_hi).length > args.tol * scale:
            failures.append(f"bbox {list(lo)} .. {list(hi)}, expected {list(want_lo)} .. {list(want_hi)}")
    for f in failures:
        print(f"error: {args.file}: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
