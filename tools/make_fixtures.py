#!/usr/bin/env python3
"""Builds the Blender-written test fixtures with real Blender and exports them as COLLADA.

    python3 tools/make_fixtures.py tests/fixtures/blender

Needs Blender as a Python module (`pip install bpy==4.5.15`). Writes one .dae per fixture plus
facts.json: per file, what the written file says, read by tools/dae_facts.py as the COLLADA
spec composes transforms (piece count = closed meshes, their triangles, total volume, world
bounding box), the object/light/camera counts, and under "blender_scene" the same facts
measured in Blender before the export.
Seeded: running it again writes the same geometry (the files differ only in their timestamps).
See tests/fixtures/blender/README.md for what each file contains.
"""
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
import bpy  # noqa: E402
import dae_facts  # noqa: E402

CUBE_CENTRE = (0.0, 0.0, 1.5)


def cracked(count, seed, origin, size=1.0, offset=CUBE_CENTRE):
    bs.reset()
    return bs.add_pieces(bs.voronoi_cells(size, count, seed), "ice", bs.ice_material(), offset, origin)


def fixture_cube(count, origin):
    return cracked(count, seed=count, origin=origin)


def fixture_parented():
    # Built around the origin, then placed by the empty: world = empty · piece.
    pieces = cracked(40, seed=140, origin="com", offset=(0, 0, 0))
    bs.parent_under_empty(pieces, "Empty", (0.2, -0.1, 2.0), (0.3, -0.5, 0.8), (1.5, 1.5, 1.5))
    return pieces


def fixture_decomposed():
    pieces = cracked(12, seed=112, origin="com", offset=(0, 0, 0))
    bs.rotate_objects_keep_shape(pieces, seed=5)
    bs.parent_under_empty(pieces, "Empty", (-0.3, 0.4, 1.6), (-0.4, 0.2, 1.3), (1.25, 1.25, 1.25))
    return pieces


def fixture_slivers():
    bs.reset()
    # Slabs 10, 5, 4 and 2 mm thin between thick ones, under a slightly tilted normal.
    cuts = [-0.2, -0.19, -0.185, 0.0, 0.004, 0.1, 0.102, 0.2]
    cells = bs.slivers(0.6, cuts, tilt=(0.05, 0.03, 1.0))
    return bs.add_pieces(cells, "sliver", bs.ice_material(), (0.0, 0.0, 1.0), "com")


def fixture_cornell():
    pieces = cracked(12, seed=212, origin="com", size=0.8)
    bs.cornell_box(2.0, 2.0, 4.0, light_power_w=200.0, light_size=1.0)
    bs.camera((0.0, -7.5, 2.0), (0.0, 0.0, 1.6), xfov_deg=54.43)
    return pieces


FIXTURES = {
    "cube12_origin_world.dae": (lambda: fixture_cube(12, "world"), False),
    "cube12_origin_com.dae": (lambda: fixture_cube(12, "com"), False),
    "cube40_origin_world.dae": (lambda: fixture_cube(40, "world"), False),
    "cube40_origin_com.dae": (lambda: fixture_cube(40, "com"), False),
    "cube40_parented.dae": (fixture_parented, False),
    "cube12_decomposed.dae": (fixture_decomposed, True),
    "slivers.dae": (fixture_slivers, False),
    "cornell_ice.dae": (fixture_cornell, False),
}


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    all_facts = {}
    for name, (build, decomposed) in FIXTURES.items():
        pieces = build()
        bs.export(out / name, decomposed=decomposed)
        # What the file says (read by the COLLADA spec), and what the Blender scene was: they
        # differ only for decomposed exports, where Blender 4.5 writes scale, rotate, translate
        # in an order the spec (and Blender's own importer) composes differently.
        f = dae_facts.summary(out / name)
        f["blender_scene"] = bs.facts(pieces)
        objects = list(bpy.context.scene.objects)
        f["objects"] = len(objects)
        f["meshes"] = sum(o.type == "MESH" for o in objects)
        f["lights"] = sum(o.type == "LIGHT" for o in objects)
        f["cameras"] = sum(o.type == "CAMERA" for o in objects)
        f["transforms"] = "decomposed" if decomposed else "matrix"
        all_facts[name] = f
        size = (out / name).stat().st_size
        print(f"{name}: {size} bytes, {f}")
    (out / "facts.json").write_text(json.dumps(all_facts, indent=2, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
