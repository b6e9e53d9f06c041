#!/usr/bin/env python3
"""Imports icefall's `sim --export-gltf` file into real Blender 5 and checks, at every frame,
that every piece is where icefall's `--export-dae` frame of the same run puts it.

    icefall sim SCENE --frames N --no-render --export-gltf OUT.glb --export-dae FRAMES
    V/bin/python tools/check_gltf_roundtrip.py OUT.glb FRAMES [FPS]

Needs Blender 5 as a Python module (Python 3.13: `V/bin/pip install bpy==5.2.3`). FPS is the
simulation's frame rate (default 24): Blender's importer puts a key at time t on frame t·fps.
The per-frame .dae files are read here with the COLLADA spec's rules (row-major
`<matrix sid="transform">`, world = parent · local), not by icefall and not by Blender (which has
no COLLADA importer any more). For each piece and frame, the error is the largest distance
between a vertex of the piece placed by Blender's imported animation and the same vertex placed
by the .dae frame. Prints the worst error and exits 1 when it is 1 mm or more.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import bpy
from mathutils import Matrix, Vector

NS = {"c": "http://www.collada.org/2005/11/COLLADASchema"}


def dae_worlds(path):
    """{node name: world matrix} of every node that instances a geometry."""
    root = ET.parse(path).getroot()
    out = {}

    def walk(node, parent):
        local = Matrix.Identity(4)
        m = node.find("c:matrix", NS)
        if m is not None:
            v = [float(x) for x in m.text.split()]
            local = Matrix([v[0:4], v[4:8], v[8:12], v[12:16]])
        world = parent @ local
        if node.find("c:instance_geometry", NS) is not None:
            out[node.get("name")] = world
        for child in node.findall("c:node", NS):
            walk(child, world)

    for vs in root.iter("{%s}visual_scene" % NS["c"]):
        for node in vs.findall("c:node", NS):
            walk(node, Matrix.Identity(4))
    return out


def main():
    if len(sys.argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    glb, frames_dir = Path(sys.argv[1]), Path(sys.argv[2])
    fps = float(sys.argv[3]) if len(sys.argv) == 4 else 24.0
    frames = sorted(frames_dir.glob("frame_*.dae"))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = round(fps)
    scene.render.fps_base = round(fps) / fps
    assert bpy.ops.import_scene.gltf(filepath=str(glb)) == {"FINISHED"}
    worst = (0.0, None, None)
    checked = 0
    for k, path in enumerate(frames):
        assert path.name == f"frame_{k:04d}.dae", path
        poses = dae_worlds(path)
        scene.frame_set(k)
        bpy.context.view_layer.update()
        for name, m_dae in poses.items():
            ob = bpy.data.objects.get(name)
            if ob is None:
                print(f"{name}: not in the imported glTF", file=sys.stderr)
                return 1
            m_b = ob.matrix_world
            err = max(((m_b @ v.co) - (m_dae @ v.co)).length for v in ob.data.vertices)
            checked += 1
            if err > worst[0]:
                worst = (err, name, k)
    print(f"{len(frames)} frames, {checked} piece poses checked; worst vertex error "
          f"{worst[0] * 1000:.4f} mm ({worst[1]}, frame {worst[2]})")
    return 0 if worst[0] < 1e-3 else 1


if __name__ == "__main__":
    sys.exit(main())
