#!/usr/bin/env python3
"""Writes the scene of tools/make_same_scene_dae.py with real Blender 5.2 as glTF, two ways:

    /path/to/bpy5-venv/bin/python tools/make_same_scene_gltf.py tests/fixtures/same_scene

- glass_box_b5.glb: the area light replaced by an emissive panel of the same radiance (what the
  README recommends), and no materials file: the glass comes from the file itself.
- glass_box_b5_sidecar.glb: the area light kept in Blender; the exporter drops it and leaves an
  empty named `Area`, which glass_box_b5_sidecar.materials.toml turns back into the light.

Needs `pip install bpy==5.2.3` (Python 3.13). tests/same_render.rs renders them against the
COLLADA file.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
import bpy  # noqa: E402

assert bpy.app.version[:2] == (5, 2), f"needs Blender 5.2, this is {bpy.app.version_string}"


def export(path):
    bpy.context.view_layer.update()
    result = bpy.ops.export_scene.gltf(
        filepath=str(path), export_format="GLB", export_cameras=True, export_lights=True, export_apply=True
    )
    assert result == {"FINISHED"}, result


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    bs.same_scene(area_light=False)
    export(out / "glass_box_b5.glb")
    bs.same_scene(area_light=True)
    export(out / "glass_box_b5_sidecar.glb")
    (out / "glass_box_b5_sidecar.materials.toml").write_text(
        "# Blender's glTF exporter drops the area light `Area`: give it back.\n"
        "[lights.Area]\n"
        f"power = {bs.SAME_AREA_POWER_W}\n"
        'shape = "square"\n'
        f"size = {bs.SAME_AREA_SIZE}\n"
    )
    print(f"wrote {out / 'glass_box_b5.glb'} and {out / 'glass_box_b5_sidecar.glb'}")


if __name__ == "__main__":
    main()
