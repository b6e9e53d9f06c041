"""Cross-check `icefall info --json` against Blender's own COLLADA importer (an independent reader).

Usage (needs `pip install bpy==4.5.15`; not part of the test suite):
    cargo build --release
    python3 tools/check_reader_with_blender.py tests/fixtures/handwritten/*.dae

For each file: imports it into an empty Blender scene, and compares per mesh object the triangle
count and the world bounding box (1e-5 relative), per light its kind, position and power, and the
camera's position and viewing direction, with what icefall reports. Prints one line per file and
exits 1 if anything differs. Objects are matched by name (Blender may suffix duplicates, ".001").
Analytic CGL spheres have no Blender counterpart and are skipped. Known, expected differences:
Blender ignores the CGL extras (its area light reads as a point light), gives plain-COLLADA lights
(no Blender extra) 1 W whatever their colour (icefall: the largest colour component), misplaces
`<instance_node>` copies, and reads neither `<lookat>` nor `<tristrips>`/`<trifans>`.
"""

import json
import math
import subprocess
import sys

import bpy
from mathutils import Vector

TOL = 1e-5


def close(a, b):
    return all(abs(x - y) <= TOL * max(1.0, abs(y)) for x, y in zip(a, b))


def blender_view(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.collada_import(filepath=path)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    meshes, lights, cameras = {}, {}, {}
    for ob in bpy.context.scene.objects:
        if ob.type == "MESH":
            mesh = ob.evaluated_get(depsgraph).to_mesh()
            mesh.calc_loop_triangles()
            pts = [ob.matrix_world @ v.co for v in mesh.vertices]
            tris = len(mesh.loop_triangles)
            lo = [min(p[i] for p in pts) for i in range(3)] if pts else None
            hi = [max(p[i] for p in pts) for i in range(3)] if pts else None
            meshes[ob.name] = (tris, lo, hi)
        elif ob.type == "LIGHT":
            kind = {"POINT": "point", "SUN": "sun", "SPOT": "spot", "AREA": "area"}[ob.data.type]
            lights[ob.name] = (kind, list(ob.matrix_world.translation), ob.data.energy)
        elif ob.type == "CAMERA":
            m = ob.matrix_world
            fwd = (m.to_3x3() @ Vector((0, 0, -1))).normalized()
            cameras[ob.name] = (list(m.translation), list(fwd))
    return meshes, lights, cameras


def main(paths):
    failed = False
    for path in paths:
        ours = json.loads(subprocess.check_output(["target/release/icefall", "info", "--json", path]))
        meshes, lights, cameras = blender_view(path)
        problems = []
        for node in ours["nodes"]:
            if node["kind"] != "mesh":
                continue
            name = node["name"]
            if name.endswith("]") and "[" in name:
                # icefall splits a node with several geometries into name[0], name[1], ...;
                # Blender into name, name.001, ...
                base, k = name[:-1].rsplit("[", 1)
                name = base if k == "0" else f"{base}.{int(k):03d}"
            match = [k for k in meshes if k == name or k.startswith(name + ".")]
            if not match:
                problems.append(f"{node['name']}: not in Blender ({sorted(meshes)})")
                continue
            tris, lo, hi = meshes.pop(match[0])
            if tris != node["triangles"]:
                problems.append(f"{node['name']}: {node['triangles']} triangles, Blender {tris}")
            if not (close(node["bbox_min"], lo) and close(node["bbox_max"], hi)):
                problems.append(f"{node['name']}: bbox {node['bbox_min']}..{node['bbox_max']}, Blender {lo}..{hi}")
        for light in ours["lights"]:
            if light["name"] not in lights:
                problems.append(f"light {light['name']}: not in Blender ({sorted(lights)})")
                continue
            kind, pos, power = lights[light["name"]]
            if kind != light["kind"] or not close(light["position"], pos):
                problems.append(f"light {light['name']}: {light['kind']} at {light['position']}, Blender {kind} at {pos}")
            if not math.isclose(power, light["power_w"], rel_tol=TOL):
                problems.append(f"light {light['name']}: {light['power_w']} W, Blender {power} W")
        cam = ours["camera"]
        if cam and cameras:
            pos, fwd = next(iter(cameras.values()))
            if not (close(cam["position"], pos) and close(cam["forward"], fwd)):
                problems.append(f"camera: at {cam['position']} looking {cam['forward']}, Blender at {pos} looking {fwd}")
        print(f"{path}: {'OK' if not problems else 'DIFFERS'}")
        for p in problems:
            print("   ", p)
        failed |= bool(problems)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
