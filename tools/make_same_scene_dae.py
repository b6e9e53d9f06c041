#!/usr/bin/env python3
"""Writes tests/fixtures/same_scene/glass_box_b4.dae with real Blender 4.5 (COLLADA), and the
materials file that says what COLLADA loses (the glass), from the same Blender material values.

    /path/to/bpy4-venv/bin/python tools/make_same_scene_dae.py tests/fixtures/same_scene

Needs `pip install bpy==4.5.15` (Python 3.11). The scene is tools/blender_scenes.same_scene()
with Blender's square area light; tools/make_same_scene_gltf.py writes the same scene with
Blender 5.2 as glTF, and tests/same_render.rs checks that icefall renders the two alike.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import blender_scenes as bs  # noqa: E402
import bpy  # noqa: E402

assert bpy.app.version[:2] == (4, 5), f"needs Blender 4.5, this is {bpy.app.version_string}"


def glass_table(m):
    # Blender's Principled BSDF: roughness r is the GGX alpha r².
    kind = "glass" if m["roughness"] == 0 else "rough-glass"
    lines = [f"[{m['name']}]", f'kind = "{kind}"', f"ior = {m['ior']}",
             "color = [{}]".format(", ".join(str(v) for v in m["color"]))]
    if kind == "rough-glass":
        lines += [f"alpha = {m['roughness'] ** 2:.6g}", 'distribution = "ggx"']
    return "\n".join(lines) + "\n"


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    bs.same_scene(area_light=True)
    bs.export(out / "glass_box_b4.dae")
    toml = "# Written by tools/make_same_scene_dae.py from the Blender materials.\n\n"
    toml += "\n".join(glass_table(m) for m in (bs.SAME_GLASS, bs.SAME_CLEAR))
    (out / "glass_box_b4.materials.toml").write_text(toml)
    print(f"wrote {out / 'glass_box_b4.dae'} and its materials file")


if __name__ == "__main__":
    main()
