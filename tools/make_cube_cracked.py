#!/usr/bin/env python3
"""Builds fractures/cube_cracked.dae with real Blender: the scene `icefall sim` ships with.

    python3 tools/make_cube_cracked.py fractures/cube_cracked.dae

A 0.8 m ice cube cracked into 30 Voronoi pieces (seeded; origins at each piece's centre of
mass, material "ice"), its centre 2.5 m above the floor, inside a Cornell-like room of open
planes (floor at z = 0, 6 m × 6 m, 5 m high, red wall at −x, green at +x, no front wall), a
400 W square area light of 1.5 m under the ceiling and a camera framing the fall and the burst
(pieces flying 1-2 m outward land well inside the room). Blender's exporter writes the ice as a
plain <lambert> with IOR 1.31; fractures/cube_cracked.materials.toml beside it makes it rough
glass. Needs `pip install bpy==4.5.15`.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402

SIZE_M = 0.8
PIECES = 30
SEED = 2026
CENTRE = (0.0, 0.0, 2.5)


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    bs.reset()
    cells = bs.voronoi_cells(SIZE_M, PIECES, SEED)
    pieces = bs.add_pieces(cells, "ice", bs.ice_material(), CENTRE, origin="com")
    bs.cornell_box(3.0, 3.0, 5.0, light_power_w=400.0, light_size=1.5)
    bs.camera((0.0, -6.5, 2.2), (0.0, 0.0, 1.35), xfov_deg=50.0)
    bs.export(sys.argv[1])
    print(sys.argv[1], bs.facts(pieces))
    return 0


if __name__ == "__main__":
    sys.exit(main())
