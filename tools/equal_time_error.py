#!/usr/bin/env python3
"""Error at equal time: icefall against Mitsuba 3 (llvm variant) on several scenes, in one run.

    export DRJIT_LIBLLVM_PATH=$(dpkg -L libllvm19 | grep 'libLLVM.so.19' | head -1)
    python3 tools/equal_time_error.py [--spp 64] [--seeds 3] [--ref-spp 4096] [--scenes NAME ...]
                                      [--cache DIR] [--maps DIR]

Scenes (320x180, max depth 16, Russian roulette from depth 5 in both):
- `ice8_glass`, `ice8_rough`, `ice12_glass`, `ice12_rough`: Blender-written Cornell boxes with an
  8- and a 12-piece cracked ice cube (tools/make_equal_time_scenes.py, tools/equal_time/), the
  cracks opened to 1.5 mm air gaps; ice as smooth glass of IOR 1.31 or rough glass (Beckmann,
  alpha 0.1). Neither renderer was tuned on them.
- `ice8_diffuse`: the 8-piece scene with the ice as a white diffuse surface: no glass at all.
- `bench_glass`: the benchmark scene (benches/scenes/bench_cornell_ice.dae, smooth glass 1.31).

Reference: where the two renderers converge to the same image (the open cracks, the diffuse
scene), both are measured against one common reference, Mitsuba's at --ref-spp, so icefall's
error includes any difference from Mitsuba, not its noise alone. The bench scene's cracks have
coincident faces, which Mitsuba does not render as two interfaces (docs/mitsuba-agreement.md):
there each renderer is measured against its own reference at --ref-spp. A reference is rendered
in two halves with different seeds; its own share of the error, estimated per pixel as
(A - B)^2 / 4, is subtracted.

relMSE = mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01). Both renderers render
each scene at the same --spp, once per seed, interleaved (icefall, Mitsuba, icefall, ...), so both
run under the same load. For an unbiased renderer relMSE x time is independent of the sample count:
it is the error at equal time up to a constant, and the ratio icefall / Mitsuba of it is the figure
the table ends with (below 1: icefall has less error in the same time). Times are render times only:
icefall's own printed render time (scene loading and BVH builds excluded) and Mitsuba's mi.render
after a warm-up render at the same settings that pays its JIT compilation.

--cache DIR keeps the references (as .npy) and reuses them: a re-timing then takes minutes, not an
hour (a change to what icefall converges to needs no new references: they are Mitsuba's, except
the bench scene's own icefall reference, which --cache reuses too: delete it after such a change).
--maps DIR writes, per scene and renderer, the per-pixel relative squared error averaged over the
seeds (.npy, H x W), for finding where the error is.
"""
import argparse
import atexit
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mitsuba_compare as mc  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ET = ROOT / "tools/equal_time"
W, H, MAX_DEPTH = 320, 180, 16

# name: (scene, materials, common reference)
SCENES = {
    "ice8_glass": (ET / "cornell_ice8.dae", ET / "glass.toml", True),
    "ice8_rough": (ET / "cornell_ice8.dae", ET / "rough.toml", True),
    "ice12_glass": (ET / "cornell_ice12.dae", ET / "glass.toml", True),
    "ice12_rough": (ET / "cornell_ice12.dae", ET / "rough.toml", True),
    "ice8_diffuse": (ET / "cornell_ice8.dae", ET / "diffuse.toml", True),
    "bench_glass": (ROOT / "benches/scenes/bench_cornell_ice.dae", ROOT / "benches/scenes/bench_cornell_ice_glass.toml", False),
}


class Icefall:
    def __init__(self, exe, scene, materials, name="icefall"):
        self.exe, self.scene, self.materials, self.name = exe, scene, materials, name
        self.tmp = tempfile.mkdtemp()
        atexit.register(shutil.rmtree, self.tmp, ignore_errors=True)

    def render(self, spp, seed):
        import mitsuba as mi
        out = os.path.join(self.tmp, f"{spp}_{seed}.exr")
        res = subprocess.run([self.exe, "render", str(self.scene), "--materials", str(self.materials), "-o", out,
                              "--spp", str(spp), "--size", f"{W}x{H}", "--max-depth", str(MAX_DEPTH),
                              "--seed", str(seed)], check=True, capture_output=True, text=True)
        seconds = float(re.search(r"spp in ([0-9.]+) s", res.stdout).group(1))
        return np.array(mi.Bitmap(out))[..., :3].astype(np.float64), seconds


class Mitsuba:
    def __init__(self, variant, scene, materials, spp):
        import mitsuba as mi
        self.mi, self.name = mi, f"mitsuba {variant}"
        overrides = tomllib.load(open(materials, "rb"))
        self.scene = mc.load_scene(mc.mitsuba_scene(mc.read_dae(str(scene)), W, H, MAX_DEPTH, overrides))
        np.array(mi.render(self.scene, spp=spp, seed=999))  # warm-up: JIT compilation

    def render(self, spp, seed):
        start = time.perf_counter()
        img = np.array(self.mi.render(self.scene, spp=spp, seed=seed))[..., :3].astype(np.float64)
        return img, time.perf_counter() - start


def reference(renderer, scene_name, spp, cache):
    path = cache and Path(cache) / f"{scene_name}_{renderer.name.replace(' ', '_')}_{spp}.npy"
    if path and path.exists():
        ref, noise = np.load(path)
        return ref, noise
    a, ta = renderer.render(spp // 2, seed=1001)
    b, tb = renderer.render(spp // 2, seed=1002)
    ref = 0.5 * (a + b)
    noise = (a - b) ** 2 / 4.0  # per pixel: the variance of the mean of the two halves
    print(f"  {scene_name}: {renderer.name} reference {spp} spp in {ta + tb:.1f} s", flush=True)
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.save(path, np.stack([ref, noise]))
    return ref, noise


def rel_error_map(img, ref, noise):
    """Per pixel: the relative squared error, the reference's own share subtracted, mean over channels."""
    return np.mean(((img - ref) ** 2 - noise) / (ref**2 + 0.01), axis=2)


def span(xs, fmt):
    return fmt.format(min(xs)) if len(xs) == 1 else f"{fmt.format(min(xs))}-{fmt.format(max(xs))}"


def print_rows(name, kind, load, results, products, mitsuba):
    """The scene's table rows: per renderer, the ranges over the seeds, and the ratio of the mean
    relMSE x time to Mitsuba's."""
    for r, v in results.items():
        times, errs = [t for _, t in v], [e for e, _ in v]
        ratio = "" if r == mitsuba else f"**{np.mean(products[r]) / np.mean(products[mitsuba]):.2f}**"
        print(f"| {name} | {kind} | {load} | {r} | {span(times, '{:.2f}')} | {span(errs, '{:.4f}')} | "
              f"{span(products[r], '{:.4f}')} | {ratio} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--icefall", default=str(ROOT / "target/release/icefall"))
    ap.add_argument("--baseline", help="another icefall binary to measure beside (e.g. before a change)")
    ap.add_argument("--cache", help="a folder to keep the references in and reuse them from")
    ap.add_argument("--maps", help="a folder to write per-pixel error maps to")
    a = ap.parse_args()
    import mitsuba as mi
    mi.set_variant(a.variant)
    print(f"{a.spp} spp, {a.seeds} seeds, {W}x{H}, depth {MAX_DEPTH}, reference {a.ref_spp} spp (rows as each scene ends)")
    print("| scene | reference | load | renderer | time s | relMSE | relMSE x time | / Mitsuba's |")
    print("|---|---|---|---|---|---|---|---|", flush=True)
    for name in a.scenes:
        scene, materials, common = SCENES[name]
        ice, mit = Icefall(a.icefall, scene, materials), Mitsuba(a.variant, scene, materials, a.spp)
        ref_m = reference(mit, name, a.ref_spp, a.cache)
        ref_i = ref_m if common else reference(ice, name, a.ref_spp, a.cache)
        timed = [(ice, ref_i), (mit, ref_m)]
        if a.baseline:
            # Measured against the same reference as icefall: a change that moves what icefall
            # converges to (on the bench scene) needs a fresh one.
            timed.insert(1, (Icefall(a.baseline, scene, materials, "icefall baseline"), ref_i))
        load = os.getloadavg()[0]
        results = {r.name: [] for r, _ in timed}
        maps = {r.name: 0.0 for r, _ in timed}
        for seed in range(1, a.seeds + 1):
            for r, ref in timed:
                img, t = r.render(a.spp, seed)
                m = rel_error_map(img, *ref)
                maps[r.name] = maps[r.name] + m / a.seeds
                results[r.name].append((float(np.mean(m)), t))
        if a.maps:
            Path(a.maps).mkdir(parents=True, exist_ok=True)
            for r, m in maps.items():
                np.save(Path(a.maps) / f"{name}_{r.replace(' ', '_')}.npy", m)
        load = f"{load:.1f}-{os.getloadavg()[0]:.1f}"
        products = {r: [e * t for e, t in v] for r, v in results.items()}
        print_rows(name, "common" if common else "own", load, results, products, mit.name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
