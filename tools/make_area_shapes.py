#!/usr/bin/env python3
"""Writes tests/fixtures/blender4_lights/area_shapes.dae with real Blender 4.5: a small cracked
cube and four area lights, one of each shape Blender has (SQUARE, RECTANGLE, DISK, ELLIPSE), so that a
test can check how Blender's COLLADA exporter writes `<area_shape>` and how icefall reads it.

    /path/to/bpy4-venv/bin/python tools/make_area_shapes.py tests/fixtures/blender4_lights

Needs `pip install bpy==4.5.15` (Python 3.11). Also writes area_shapes.json: each light's name,
shape, size, size_y, energy and location as set in Blender.
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
import bpy  # noqa: E402

LIGHTS = [
    ("Square", "SQUARE", 0.5, 0.5, 40.0, (-1.0, 0.0, 3.0)),
    ("Rectangle", "RECTANGLE", 0.8, 0.3, 50.0, (1.0, 0.0, 3.0)),
    ("Disk", "DISK", 0.6, 0.6, 60.0, (0.0, -1.0, 3.0)),
    ("Ellipse", "ELLIPSE", 0.9, 0.4, 70.0, (0.0, 1.0, 3.0)),
]


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    bs.reset()
    bs.add_pieces(bs.voronoi_cells(0.5, 4, seed=4), "ice", bs.ice_material(), (0, 0, 1), "com")
    facts = []
    for name, shape, size, size_y, energy, location in LIGHTS:
        data = bpy.data.lights.new(name, "AREA")
        data.shape = shape
        data.size = size
        data.size_y = size_y
        data.energy = energy
        ob = bpy.data.objects.new(name, data)
        bpy.context.scene.collection.objects.link(ob)
        ob.location = location
        facts.append({"name": name, "shape": shape.lower(), "size": size, "size_y": size_y,
                      "power_w": energy, "position": list(location)})
    bs.export(out / "area_shapes.dae")
    (out / "area_shapes.json").write_text(json.dumps(facts, indent=2) + "\n")


if __name__ == "__main__":
    main()
