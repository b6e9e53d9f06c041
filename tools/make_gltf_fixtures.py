#!/usr/bin/env python3
"""Builds glTF test fixtures with real Blender 5 and writes what Blender reads back from them.

    V/bin/python tools/make_gltf_fixtures.py tests/fixtures/blender5

Needs Blender 5 as a Python module (Python 3.13: `python3.13 -m venv V && V/bin/pip install
bpy==5.2.3`). For each fixture it builds the scene (tools/blender_scenes.py), exports it with
Blender's own glTF 2.0 exporter (cameras and punctual lights on), then empties Blender, imports
the file with Blender's own glTF importer and writes facts.json: per file, for every imported
mesh object its name, triangle count and world bounding box (Z up, metres), every light's kind,
power (W; a sun's W/m²), colour and position, and the camera's position, forward, up and
horizontal field of view. Under "blender_scene" it also keeps the lights and camera as they were
set before the export, so a test can check the whole round trip.
Seeded: running it again writes the same geometry.
"""
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
import bmesh  # noqa: E402
import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402


def cracked(count, seed, origin, size=1.0, offset=(0.0, 0.0, 1.5)):
    bs.reset()
    return bs.add_pieces(bs.voronoi_cells(size, count, seed), "ice", bs.ice_material(), offset, origin)


def light(name, kind, location, energy, color=(1.0, 1.0, 1.0), rotation=(0.0, 0.0, 0.0), **settings):
    data = bpy.data.lights.new(name, kind)
    data.energy = energy
    data.color = color
    for key, value in settings.items():
        setattr(data, key, value)
    ob = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(ob)
    ob.location = location
    ob.rotation_euler = rotation
    return ob


def emissive_panel(name, centre, size, strength, color=(1.0, 0.9, 0.8)):
    """A square facing down (−Z) whose Principled BSDF emits `strength` × `color`."""
    m = bpy.data.materials.new(name)
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    bsdf.inputs["Emission Color"].default_value = (*color, 1.0)
    bsdf.inputs["Emission Strength"].default_value = strength
    x, y, z = centre
    h = size / 2
    bs.plane(name, [(x - h, y - h, z), (x - h, y + h, z), (x + h, y + h, z), (x + h, y - h, z)], m)


def fixture_cube():
    cracked(12, seed=12, origin="com")


def fixture_parented():
    pieces = cracked(40, seed=140, origin="com", offset=(0, 0, 0))
    bs.parent_under_empty(pieces, "Empty", (0.2, -0.1, 2.0), (0.3, -0.5, 0.8), (1.5, 1.5, 1.5))


def fixture_cornell():
    cracked(12, seed=212, origin="com", size=0.8)
    bs.cornell_box(2.0, 2.0, 4.0, light_power_w=200.0, light_size=1.0)
    bs.camera((0.0, -7.5, 2.0), (0.0, 0.0, 1.6), xfov_deg=54.43)
    light("Point", "POINT", (1.2, -1.0, 3.0), 150.0, color=(1.0, 0.8, 0.6))
    light("Spot", "SPOT", (-1.0, -1.5, 3.5), 300.0, rotation=(0.5, -0.3, 0.0), spot_size=math.radians(50), spot_blend=0.2)
    light("Sun", "SUN", (0.0, 0.0, 6.0), 2.5, rotation=(0.3, 0.2, 0.0))
    emissive_panel("Panel", (0.0, 1.0, 3.9), 0.6, 8.0)


FIXTURES = {
    "cube12.glb": (fixture_cube, "GLB"),
    "cube40_parented.glb": (fixture_parented, "GLB"),
    "cornell.glb": (fixture_cornell, "GLB"),
    "cube12_separate.gltf": (fixture_cube, "GLTF_SEPARATE"),
}

LIGHT_KINDS = {"POINT": "point", "SUN": "sun", "SPOT": "spot", "AREA": "area"}


def export(path, fmt):
    bpy.context.view_layer.update()
    result = bpy.ops.export_scene.gltf(
        filepath=str(path), export_format=fmt, export_cameras=True, export_lights=True, export_apply=True
    )
    assert result == {"FINISHED"}, result


def mesh_facts(ob):
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bm.transform(ob.matrix_world)
    bmesh.ops.triangulate(bm, faces=bm.faces)
    lo = [min(v.co[k] for v in bm.verts) for k in range(3)]
    hi = [max(v.co[k] for v in bm.verts) for k in range(3)]
    facts = {"name": ob.name, "triangles": len(bm.faces), "bbox_min": lo, "bbox_max": hi}
    bm.free()
    return facts


def light_facts(ob):
    d = ob.data
    f = {
        "name": ob.name,
        "kind": LIGHT_KINDS[d.type],
        "power_w": d.energy,
        "color": list(d.color),
        "position": list(ob.matrix_world.translation),
        "forward": list(ob.matrix_world.to_3x3() @ Vector((0, 0, -1))),
    }
    if d.type == "SPOT":
        f["spot_size_deg"] = math.degrees(d.spot_size)
        f["spot_blend"] = d.spot_blend
    return f


def camera_facts(ob):
    m = ob.matrix_world.to_3x3()
    r = bpy.context.scene.render
    aspect = r.resolution_x * r.pixel_aspect_x / (r.resolution_y * r.pixel_aspect_y)
    data = ob.data
    # Blender's sensor fit: AUTO fits the larger film side, so with a wide film `angle` is the
    # horizontal field of view; with VERTICAL it is the vertical one.
    if data.sensor_fit == "VERTICAL" or (data.sensor_fit == "AUTO" and aspect < 1):
        xfov = 2 * math.atan(aspect * math.tan(data.angle / 2))
    else:
        xfov = data.angle
    return {
        "name": ob.name,
        "position": list(ob.matrix_world.translation),
        "forward": list((m @ Vector((0, 0, -1))).normalized()),
        "up": list((m @ Vector((0, 1, 0))).normalized()),
        "xfov_deg": math.degrees(xfov),
    }


def scene_facts():
    bpy.context.view_layer.update()
    obs = sorted(bpy.context.scene.objects, key=lambda o: o.name)
    cams = [camera_facts(o) for o in obs if o.type == "CAMERA"]
    return {
        "meshes": [mesh_facts(o) for o in obs if o.type == "MESH"],
        "lights": [light_facts(o) for o in obs if o.type == "LIGHT"],
        "empties": [
            {"name": o.name, "position": list(o.matrix_world.translation),
             "forward": list(o.matrix_world.to_3x3() @ Vector((0, 0, -1)))}
            for o in obs if o.type == "EMPTY"
        ],
        "camera": cams[0] if cams else None,
    }


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    all_facts = {}
    for name, (build, fmt) in FIXTURES.items():
        build()
        before = scene_facts()
        export(out / name, fmt)
        bpy.ops.wm.read_factory_settings(use_empty=True)
        # The importer's film: Blender's default 1920 × 1080, as the fixture's camera was set up.
        result = bpy.ops.import_scene.gltf(filepath=str(out / name))
        assert result == {"FINISHED"}, result
        bpy.context.view_layer.update()
        facts = scene_facts()
        facts["blender_scene"] = {"lights": before["lights"], "camera": before["camera"]}
        all_facts[name] = facts
        print(f"{name}: {(out / name).stat().st_size} bytes, {len(facts['meshes'])} meshes, "
              f"{len(facts['lights'])} lights, camera {facts['camera'] is not None}")
    (out / "facts.json").write_text(json.dumps(all_facts, indent=2, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
