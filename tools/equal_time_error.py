#!/usr/bin/env python3
"""Error at equal time: icefall against Mitsuba 3 (llvm variant) on the benchmark scene.

    export DRJIT_LIBLLVM_PATH=$(dpkg -L libllvm19 | grep 'libLLVM.so.19' | head -1)
    python3 tools/equal_time_error.py [--ref-spp 4096] [--seconds 1 4] [--lock FILE] [--cache DIR]

Scene: benches/scenes/bench_cornell_ice.dae at 320x180, max depth 16, ice as smooth glass of IOR
1.31 (benches/scenes/bench_cornell_ice_glass.toml; Mitsuba gets the same through
tools/mitsuba_compare.py's conversion). The ice cube is cracked with coincident faces, which
Mitsuba does not render as two interfaces (docs/mitsuba-agreement.md), so each renderer is
measured against its own high-spp reference (two halves with different seeds): the error is
then its noise only. The difference between the two references is printed as well.

For each renderer: a calibration render gives the time per sample; then for every target time
it renders at the sample count that takes about that long and measures, against its reference,

- relMSE: mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01), minus the reference's
  own share (estimated from its two halves: mean((A - B)^2) / 4 per pixel);
- RMSE: the same without the normalisation.

For an unbiased renderer relMSE x spp is the per-sample variance v (flat in spp), and the error
at equal time T is v x (time per sample) / (T / pixels): the table prints both factors so the
result can be re-derived after a speed-up. Times are render times only: icefall's own printed
render time (scene loading and BVH builds excluded) and Mitsuba's mi.render after a warm-up
render that pays its JIT compilation. With --lock, the timed renders hold that file's lock
(flock), so they never overlap other timed runs. With --cache, the references are kept in DIR
(as .npy) and reused: re-timing after a speed-up then takes seconds, not minutes (a speed-up
that changes what icefall converges to must not reuse them).
"""
import argparse
import atexit
import contextlib
import fcntl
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
SCENE = ROOT / "benches/scenes/bench_cornell_ice.dae"
MATERIALS = ROOT / "benches/scenes/bench_cornell_ice_glass.toml"
W, H, MAX_DEPTH = 320, 180, 16


@contextlib.contextmanager
def locked(path):
    if not path:
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


class Icefall:
    name = "icefall"

    def __init__(self, exe):
        self.exe, self.tmp = exe, tempfile.mkdtemp()
        atexit.register(shutil.rmtree, self.tmp, ignore_errors=True)

    def render(self, spp, seed):
        out = os.path.join(self.tmp, f"{spp}_{seed}.exr")
        res = subprocess.run([self.exe, "render", str(SCENE), "--materials", str(MATERIALS), "-o", out,
                              "--spp", str(spp), "--size", f"{W}x{H}", "--max-depth", str(MAX_DEPTH),
                              "--seed", str(seed)], check=True, capture_output=True, text=True)
        seconds = float(re.search(r"spp in ([0-9.]+) s", res.stdout).group(1))
        import mitsuba as mi
        return np.array(mi.Bitmap(out))[..., :3].astype(np.float64), seconds


class Mitsuba:
    def __init__(self, variant):
        import mitsuba as mi
        self.mi, self.name = mi, f"mitsuba {variant}"
        overrides = tomllib.load(open(MATERIALS, "rb"))
        self.scene = mc.load_scene(mc.mitsuba_scene(mc.read_dae(str(SCENE)), W, H, MAX_DEPTH, overrides))
        np.array(mi.render(self.scene, spp=4, seed=0))  # warm-up: JIT compilation

    def render(self, spp, seed):
        start = time.perf_counter()
        img = np.array(self.mi.render(self.scene, spp=spp, seed=seed))[..., :3].astype(np.float64)
        return img, time.perf_counter() - start


def reference(renderer, spp, cache):
    path = cache and Path(cache) / f"{renderer.name.replace(' ', '_')}_{spp}.npy"
    if path and path.exists():
        ref, noise = np.load(path)
        print(f"{renderer.name}: reference {spp} spp from {path}", flush=True)
        return ref, noise
    a, ta = renderer.render(spp // 2, seed=1001)
    b, tb = renderer.render(spp // 2, seed=1002)
    ref = 0.5 * (a + b)
    noise = (a - b) ** 2 / 4.0  # per pixel: the variance of the mean of the two halves
    print(f"{renderer.name}: reference {spp} spp in {ta + tb:.1f} s", flush=True)
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.save(path, np.stack([ref, noise]))
    return ref, noise


def errors(img, ref, noise):
    weight = 1.0 / (ref**2 + 0.01)
    rel_mse = np.mean(((img - ref) ** 2 - noise) * weight)
    mse = np.mean((img - ref) ** 2 - noise)
    return rel_mse, np.sqrt(max(mse, 0.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--seconds", type=float, nargs="+", default=[1.0, 4.0])
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--icefall", default=str(ROOT / "target/release/icefall"))
    ap.add_argument("--lock", help="a file to flock while timing")
    ap.add_argument("--cache", help="a folder to keep the references in and reuse them from")
    a = ap.parse_args()
    import mitsuba as mi
    mi.set_variant(a.variant)
    renderers = [Icefall(a.icefall), Mitsuba(a.variant)]
    refs = {r.name: reference(r, a.ref_spp, a.cache) for r in renderers}
    (ri, _), (rm, _) = refs.values()
    diff = np.abs(mc.block_means(ri) - mc.block_means(rm)).mean(axis=2) / np.maximum(mc.block_means(rm).mean(axis=2), 1e-6)
    print(f"the two references: image means {ri.mean():.4f} / {rm.mean():.4f}; 16x16 blocks differ by median "
          f"{np.median(diff):.4f}, max {diff.max():.4f} (the coincident cracks, docs/mitsuba-agreement.md)")
    load = os.getloadavg()
    print(f"load average before timing: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    rows = []
    with locked(a.lock):
        for r in renderers:
            _, t = r.render(16, seed=7)
            per_sample = t / (W * H * 16)
            for target in a.seconds:
                spp = max(1, round(target / (per_sample * W * H)))
                img, t = r.render(spp, seed=11)
                rel_mse, rmse = errors(img, *refs[r.name])
                tau = t / (W * H * spp)
                rows.append((r.name, target, spp, t, tau, rel_mse, rmse, rel_mse * spp))
    print(f"load average after timing: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("| renderer | target | spp | time s | ns/sample | relMSE | RMSE | relMSE x spp (variance per sample) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, target, spp, t, tau, rel_mse, rmse, v in rows:
        print(f"| {name} | {target:g} s | {spp} | {t:.2f} | {tau * 1e9:.0f} | {rel_mse:.5f} | {rmse:.5f} | {v:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
