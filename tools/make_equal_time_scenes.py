#!/usr/bin/env python3
"""Builds, with real Blender, the cracked-ice Cornell boxes of the equal-time measurement
(tools/equal_time_error.py). None of them is used to tune the renderer.

    python3 tools/make_equal_time_scenes.py tools/equal_time

Needs Blender as a Python module (`pip install bpy==4.5.15`). Seeded: a rerun writes the same
geometry. Written:
- `cornell_ice8.dae`: a Cornell box 3 m wide and 3 m high, a 0.7 m ice cube fractured into 8
  Voronoi pieces (seed 2101), turned 25 degrees about z, resting on the floor.
- `cornell_ice12.dae`: the same room with a 0.8 m cube in 12 pieces (seed 2102), turned
  -40 degrees, off centre, and a smaller light.

Every piece is moved 1.5 mm away from the cube's centre (its origin is at its centre of mass), so
every crack is an air gap of 1.5 mm or more: wider than the ray offset Mitsuba 3 uses, so
Mitsuba renders each crack as two interfaces, as icefall does, and the two renderers converge to
the same image. The ice is material `ice` (a white lambert in COLLADA; the measurement's material
files make it glass).
"""
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

GAP_M = 0.0015


def cracked_cube(size, pieces, seed, turn_deg, centre):
    cells = bs.voronoi_cells(size, pieces, seed)
    objects = bs.add_pieces(cells, "ice", bs.ice_material(), origin="com")
    turn = Matrix.Rotation(math.radians(turn_deg), 4, "Z")
    for ob in objects:
        c = Vector(ob.location)
        ob.location = turn @ c + c.normalized() * GAP_M + Vector(centre)
        ob.rotation_euler = turn.to_euler()
    return objects


def cornell_ice8():
    bs.reset()
    cracked_cube(0.7, 8, 2101, 25.0, (0.0, 0.25, 0.35 + GAP_M))
    bs.cornell_box(1.5, 1.5, 3.0, light_power_w=80.0, light_size=0.8)
    bs.camera((0.0, -3.8, 1.5), (0.0, 0.2, 0.6), xfov_deg=40.0, aspect=16 / 9)


def cornell_ice12():
    bs.reset()
    cracked_cube(0.8, 12, 2102, -40.0, (0.3, 0.1, 0.4 + GAP_M))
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
