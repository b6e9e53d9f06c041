#!/usr/bin/env python3
"""Renders the Mitsuba 3 references that tests/render_reference.rs compares icefall with.

    export DRJIT_LIBLLVM_PATH=$(dpkg -L libllvm19 | grep 'libLLVM.so.19' | head -1)
    python3 tools/mitsuba_reference.py tests/fixtures/reference [--only NAME] [--variant llvm_ad_rgb]

For every [[scene]] of DIR/scenes.toml: converts the COLLADA scene and its material overrides for
Mitsuba as tools/mitsuba_compare.py does (`path` integrator with the same max depth and Russian
roulette from depth 5, box filter, independent sampler), renders it in BATCHES renders of
reference_spp / BATCHES samples per pixel with different seeds, and writes

- DIR/NAME.exr: the mean of the batches (linear RGB, f32), the reference image;
- DIR/NAME.stderr.exr: one pixel per 16x16 block (6x4 for a 96x64 film), the standard error of
  that block's mean, from the per-pixel spread of the batches: var(block mean) =
  sum over its pixels of s_p^2 / BATCHES, / 256^2 (s_p^2: the sample variance of pixel p over the
  batches). Summing per-pixel variances keeps the estimate good with few batches.

Needs Mitsuba 3 (`pip install mitsuba`, 3.9.1 was used) and numpy; nothing in the Rust build or
tests needs either.
"""
import argparse
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mitsuba_compare as mc  # noqa: E402

BATCHES = 16
BLOCK = 16


def block_stderr(batches):
    """Per-block standard error of the mean image, from per-pixel sample variances."""
    k = batches.shape[0]
    var_of_mean = batches.var(axis=0, ddof=1) / k  # per pixel and channel
    h, w = var_of_mean.shape[0] // BLOCK, var_of_mean.shape[1] // BLOCK
    v = var_of_mean[: h * BLOCK, : w * BLOCK].reshape(h, BLOCK, w, BLOCK, 3).sum(axis=(1, 3))
    return np.sqrt(v) / BLOCK**2


def render(mi, folder, entry, seed_base=1000):
    scene_file = folder / entry.get("mitsuba_scene", entry["scene"])
    overrides = tomllib.load(open(folder / entry["materials"], "rb"))
    d = mc.mitsuba_scene(mc.read_dae(scene_file), entry["width"], entry["height"], entry["max_depth"], overrides)
    scene = mc.load_scene(d)
    spp = entry["reference_spp"] // BATCHES
    start = time.perf_counter()
    batches = np.stack([np.array(mi.render(scene, spp=spp, seed=seed_base + i))[..., :3].astype(np.float64)
                        for i in range(BATCHES)])
    seconds = time.perf_counter() - start
    mean = batches.mean(axis=0)
    err = block_stderr(batches)
    name = entry["name"]
    mi.Bitmap(mean.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(str(folder / f"{name}.exr"))
    mi.Bitmap(err.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(str(folder / f"{name}.stderr.exr"))
    assert np.isfinite(mean).all() and (mean >= 0).all(), f"{name}: NaN or negative pixel in Mitsuba's image"
    blocks = mc.block_means(mean).mean(axis=2)
    rel = err.mean(axis=2) / np.maximum(blocks, 1e-9)
    print(f"{name}: {entry['width']}x{entry['height']}, {BATCHES} x {spp} spp in {seconds:.1f} s; "
          f"block relative stderr median {np.median(rel):.4f}, max {rel.max():.4f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--only", help="render only this scene")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    a = ap.parse_args()
    if "llvm" in a.variant and "DRJIT_LIBLLVM_PATH" not in os.environ:
        print("warning: DRJIT_LIBLLVM_PATH is not set (see the usage above)", file=sys.stderr)
    import mitsuba as mi

    mi.set_variant(a.variant)
    manifest = tomllib.load(open(a.folder / "scenes.toml", "rb"))
    for entry in manifest["scene"]:
        if a.only in (None, entry["name"]):
            render(mi, a.folder, entry)
    return 0


if __name__ == "__main__":
    sys.exit(main())
