#!/usr/bin/env python3
"""Builds, with real Blender, the scenes icefall is compared with Mitsuba 3 on.

    python3 tools/make_reference_scenes.py OUT_DIR [--crack-study]

Needs Blender as a Python module (`pip install bpy==4.5.15`). Seeded: a rerun writes the same
geometry. None of these scenes was used to tune the renderer.

Always written (the scenes of tests/fixtures/reference, see the README there):
- `cornell_cracked.dae`: a Cornell box 3 m wide and 3 m high with a 0.7 m ice cube fractured into
  8 Voronoi pieces (seed 777), turned 30° about z, its pieces pulled 4 mm apart (each moved away
  from the cube's centre; the cube rests on the floor, so every crack is a real air gap a few mm wide; see
  docs/mitsuba-agreement.md for why not zero). Material `ice`.
- `course_spheres.dae`: a course-renderer style scene: a room with a white floor, red and blue
  side walls and an area light, and four icospheres of radius 0.45 (1280 flat triangles each): `glass`,
  `mirror`, `roughglass` and `copper`.

- `slab_coincident.dae`, `slab_gap1e-3.dae`: a 0.8 m ice cube in a Cornell box, cut in two by a
  tilted plane, the upper piece left in place (the two cut faces coincide exactly) or moved along
  the cut's normal by 0.8 mm (1e-3 of the cube's size).

With --crack-study, also the other scenes of the crack study (docs/mitsuba-agreement.md):
`slab_whole.dae` (the cube uncut) and `slab_gap1e-2.dae` (moved by 8 mm).
"""
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
import bpy  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

SLAB_SIZE = 0.8
SLAB_CENTRE = (0.0, 0.0, 1.5)
# The cut's normal: tilted, so rays inside the cube meet the crack at all angles (some beyond
# the critical angle of 49.8°).
SLAB_CUT_NORMAL = (0.35, -0.45, 1.0)


def slab(gap):
    """The cube, whole (gap None) or cut in two with the upper piece moved by `gap` metres."""
    bs.reset()
    cuts = [] if gap is None else [0.0]
    pieces = bs.add_pieces(bs.slivers(SLAB_SIZE, cuts, SLAB_CUT_NORMAL), "ice", bs.ice_material(), SLAB_CENTRE)
    if gap:
        n = Vector(SLAB_CUT_NORMAL).normalized()
        pieces[1].location = n * gap
    bs.cornell_box(2.0, 2.0, 4.0, light_power_w=200.0, light_size=1.0)
    bs.camera((1.2, -4.5, 2.6), SLAB_CENTRE, xfov_deg=22.0, aspect=3 / 2)


def cornell_cracked():
    bs.reset()
    centre = Vector((0.1, 0.2, 0.36))
    pieces = bs.add_pieces(bs.voronoi_cells(0.7, 8, 777), "ice", bs.ice_material(), origin="com")
    turn = Matrix.Rotation(math.radians(30.0), 4, "Z")
    for ob in pieces:
        # Origins are at the pieces' centres of mass: moving each away from the cube's centre
        # opens every crack into a gap (4 mm along the line through the two centres).
        c = Vector(ob.location)
        ob.location = turn @ c + c.normalized() * 0.004 + centre
        ob.rotation_euler = turn.to_euler()
    bs.cornell_box(1.5, 1.5, 3.0, light_power_w=80.0, light_size=0.8)
    bs.camera((0.0, -3.6, 1.4), (0.0, 0.2, 0.5), xfov_deg=36.0, aspect=3 / 2)


def ico_sphere(name, centre, radius, mat):
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=radius, location=centre, calc_uvs=False)
    ob = bpy.context.active_object
    ob.name = name
    ob.data.materials.append(mat)
    return ob


def course_spheres():
    bs.reset()
    white, red, blue = bs.material("white", bs.WHITE), bs.material("red", bs.RED), bs.material("blue", (0.1, 0.15, 0.6))
    x, y, z = 2.0, 2.0, 3.0
    bs.plane("floor", [(-x, -y, 0), (x, -y, 0), (x, y, 0), (-x, y, 0)], white)
    bs.plane("back", [(-x, y, 0), (x, y, 0), (x, y, z), (-x, y, z)], white)
    bs.plane("left", [(-x, -y, 0), (-x, y, 0), (-x, y, z), (-x, -y, z)], red)
    bs.plane("right", [(x, -y, 0), (x, -y, z), (x, y, z), (x, y, 0)], blue)
    bs.plane("ceiling", [(-x, -y, z), (-x, y, z), (x, y, z), (x, -y, z)], white)
    r = 0.45
    ico_sphere("glass_ball", (-1.4, 0.4, r), r, bs.material("glass", (1, 1, 1), transmission=1.0))
    ico_sphere("mirror_ball", (-0.45, 0.9, r), r, bs.material("mirror", (0.9, 0.9, 0.9)))
    ico_sphere("roughglass_ball", (0.5, 0.3, r), r, bs.material("roughglass", (1, 1, 1), transmission=1.0))
    ico_sphere("copper_ball", (1.4, 0.8, r), r, bs.material("copper", (0.95, 0.64, 0.54)))
    data = bpy.data.lights.new("Area", "AREA")
    data.energy = 120.0
    data.shape = "SQUARE"
    data.size = 1.0
    light = bpy.data.objects.new("Area", data)
    bpy.context.scene.collection.objects.link(light)
    light.location = (0.0, 0.0, z - 0.02)
    bs.camera((0.0, -4.6, 1.6), (0.0, 0.2, 0.5), xfov_deg=48.0, aspect=3 / 2)


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    builds = {"cornell_cracked.dae": cornell_cracked, "course_spheres.dae": course_spheres}
    slabs = [("coincident", 0.0), ("gap1e-3", 1e-3 * SLAB_SIZE)]
    if "--crack-study" in sys.argv:
        slabs += [("whole", None), ("gap1e-2", 1e-2 * SLAB_SIZE)]
    for name, gap in slabs:
        builds[f"slab_{name}.dae"] = lambda gap=gap: slab(gap)
    for name, build in builds.items():
        build()
        bs.export(out / name)
        print(out / name, (out / name).stat().st_size, "bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
