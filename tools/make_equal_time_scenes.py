#!/usr/bin/env python3
"""Builds, with real Blender, the cracked-ice Cornell boxes of the equal-time measurement
(tools/equal_time_error.py). None of them is used to tune the renderer.

    python3 tools/make_equal_time_scenes.py tools/equal_time

Needs Blender as a Python module (`pip install bpy==4.5.15`). Seeded: a rerun writes the same
geometry. Written:
- `cornell_ice8.dae`: a Cornell box 3 m wide and 3 m high, a 0.7 m ice cube fractured into 8
  Voronoi pieces (seed 2101), turned 25 degrees about z, on the floor.
- `cornell_ice12.dae`: the same room with a 0.8 m cube in 12 pieces (seed 2102), turned
  -40 degrees, off centre, and a smaller light.

The pieces are spread apart so that every crack is an air gap of at least 1.5 mm: each cell is
moved by s times its Voronoi point p (the cube's centre at the origin), which opens the crack
between cells i and j, on the plane half-way between their points, by exactly
s |p_i - p_j|; s is 1.5 mm over the smallest distance between two points. (Moving each piece a
fixed 1.5 mm away from the centre does not do it: two neighbours on the same side of the centre
move almost alike, and their crack stays nearly closed.) That is wider than the ray offset
Mitsuba 3 uses, so Mitsuba renders each crack as two interfaces, as icefall does, and the two
renderers converge to the same image. The cube is lifted by as much as its lowest piece moves
down, plus 1.5 mm, so it floats just above the floor. The ice is material `ice` (a white
lambert in COLLADA; the measurement's material files make it glass).
"""
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

GAP_M = 0.0015


def cracked_cube(size, pieces, seed, turn_deg, centre):
    """The cracked cube of edge `size`, its centre `size / 2` above `centre`'s floor point plus
    the lift that keeps its spread pieces off the floor."""
    points = bs.voronoi_points(size, pieces, seed)
    cells = bs.voronoi_cells(size, pieces, seed)
    objects = bs.add_pieces(cells, "ice", bs.ice_material(), origin="com")
    closest = min((p - q).length for i, p in enumerate(points) for q in points[i + 1:])
    s = GAP_M / closest
    lift = s * max(-p.z for p in points) + GAP_M
    turn = Matrix.Rotation(math.radians(turn_deg), 4, "Z")
    base = Vector(centre) + Vector((0.0, 0.0, size / 2 + lift))
    for ob, p in zip(objects, points):
        ob.location = turn @ (Vector(ob.location) + s * p) + base
        ob.rotation_euler = turn.to_euler()
    return objects


def cornell_ice8():
    bs.reset()
    cracked_cube(0.7, 8, 2101, 25.0, (0.0, 0.25, 0.0))
    bs.cornell_box(1.5, 1.5, 3.0, light_power_w=80.0, light_size=0.8)
    bs.camera((0.0, -3.8, 1.5), (0.0, 0.2, 0.6), xfov_deg=40.0, aspect=16 / 9)


def cornell_ice12():
    bs.reset()
    cracked_cube(0.8, 12, 2102, -40.0, (0.3, 0.1, 0.0))
    bs.cornell_box(1.5, 1.5, 3.0, light_power_w=60.0, light_size=0.5)
    bs.camera((-0.4, -3.9, 1.2), (0.1, 0.2, 0.55), xfov_deg=42.0, aspect=16 / 9)


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for name, build in {"cornell_ice8.dae": cornell_ice8, "cornell_ice12.dae": cornell_ice12}.items():
        build()
        bs.export(out / name)
        print(out / name, (out / name).stat().st_size, "bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
