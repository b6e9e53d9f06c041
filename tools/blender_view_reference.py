#!/usr/bin/env python3
"""Writes what real Blender's view transforms make of known linear colours, the reference for
src/render/view.rs's tests:

    python3 tools/blender_view_reference.py tests/fixtures/blender/view_transforms.csv

Each row is a linear Rec.709 colour, a view ("Khronos PBR Neutral" or "Standard"), an exposure
in EV, and the display-encoded sRGB colour Blender writes for it (a 16-bit PNG through
`Image.save_render` with the scene's view settings, read back as raw code values / 65535).
Needs `pip install bpy==4.5.15` (Python 3.11).
"""
import csv
import sys
import tempfile
from pathlib import Path

import bpy
import numpy as np

GREYS = [0.0, 0.002, 0.01, 0.05, 0.1, 0.18, 0.3, 0.5, 0.7, 0.76, 0.8, 0.9, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0]
COLOURS = [
    (0.8, 0.1, 0.05), (0.05, 0.6, 0.1), (0.1, 0.2, 0.9), (0.7, 0.7, 0.65),
    (2.0, 0.5, 0.2), (1.2, 1.0, 0.9), (4.0, 3.0, 0.5), (0.3, 1.5, 3.0), (0.95, 0.9, 0.1),
]
VIEWS = ["Khronos PBR Neutral", "Standard"]
EXPOSURES = [0.0, -1.0, 1.5]


def through_blender(colours, view, exposure, folder):
    n = len(colours)
    img = bpy.data.images.new("probe", width=n, height=1, float_buffer=True, alpha=False)
    px = np.ones((1, n, 4), dtype=np.float32)
    px[0, :, :3] = np.array(colours, dtype=np.float32)
    img.pixels.foreach_set(px.ravel())
    scene = bpy.context.scene
    scene.display_settings.display_device = "sRGB"
    scene.view_settings.view_transform = view
    scene.view_settings.look = "None"
    scene.view_settings.exposure = exposure
    scene.view_settings.gamma = 1.0
    scene.render.dither_intensity = 0.0  # no noise added to the code values
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.color_depth = "16"
    path = str(Path(folder) / "probe.png")
    img.save_render(path, scene=scene)
    bpy.data.images.remove(img)
    back = bpy.data.images.load(path)
    back.colorspace_settings.name = "Non-Color"  # the code values as written, no decoding
    out = np.array(back.pixels[:], dtype=np.float64).reshape(-1, 4)[:, :3]
    bpy.data.images.remove(back)
    return out


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    colours = [(g, g, g) for g in GREYS] + COLOURS
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for view in VIEWS:
            for ev in EXPOSURES:
                for c, o in zip(colours, through_blender(colours, view, ev, folder)):
                    rows.append([*c, view, ev, *(round(float(v) * 65535) / 65535 for v in o)])
    with open(sys.argv[1], "w", newline="") as f:
        f.write(f"# Blender {bpy.app.version_string}: tools/blender_view_reference.py\n")
        w = csv.writer(f)
        w.writerow(["r", "g", "b", "view", "exposure_ev", "out_r", "out_g", "out_b"])
        w.writerows(rows)
    print(sys.argv[1], len(rows), "rows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
