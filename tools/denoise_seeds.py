#!/usr/bin/env python3
"""Per-seed figures of the denoiser from `examples/denoise_dump`'s output (needs numpy).

    cargo run --release --example denoise_dump -- SCENE MATERIALS WxH SPP SEEDS HI_SPP OUT [REF.exr]
    python3 tools/denoise_seeds.py OUT WxH SPP [ref|hi]

For each seed: relMSE of the noisy and the denoised film against the reference (OUT_ref.bin, a
Mitsuba EXR's pixels, or OUT_hi.bin, icefall's own HI_SPP render), their ratio, the 90th
percentile of the 16x16 block-mean errors and the whole image's, as tests/denoise.rs computes
them (blocks whose reference is black are left out here); then the median and worst over seeds.
"""
import sys

import numpy as np


def relmse(x, r):
    return float(np.mean((x - r) ** 2 / (r ** 2 + 0.01)))


def blocks(x, r, b=16):
    h, w = r.shape[:2]
    hb, wb = h // b, w // b
    m = lambda a: a.mean(axis=2)[: hb * b, : wb * b].reshape(hb, b, wb, b).sum(axis=(1, 3))
    bx, br = m(x), m(r)
    ok = br > 1e-9
    e = np.sort(np.abs(bx - br)[ok] / br[ok])
    p90 = e[int(np.ceil(0.9 * e.size)) - 1]
    return float(p90), float(abs(x.mean() - r.mean()) / r.mean())


def main():
    out, size, spp = sys.argv[1], sys.argv[2], sys.argv[3]
    which = sys.argv[4] if len(sys.argv) > 4 else "ref"
    w, h = map(int, size.split("x"))
    n = w * h
    ref = np.fromfile(f"{out}_{which}.bin", dtype="<f4").reshape(h, w, 3).astype(np.float64)
    raw = np.fromfile(f"{out}_{spp}.bin", dtype="<f4").astype(np.float64)
    per = n * 16  # film, albedo, normal (3 each), distance (1), variance, denoised (3 each)
    rows = []
    for s in range(raw.size // per):
        run = raw[s * per : (s + 1) * per]
        film = run[: 3 * n].reshape(h, w, 3)
        den = run[13 * n :].reshape(h, w, 3)
        noisy, denoised = relmse(film, ref), relmse(den, ref)
        rows.append((noisy, denoised, denoised / noisy, *blocks(den, ref), *blocks(film, ref)))
        print(
            "seed %2d: relMSE %.4f -> %.4f (ratio %.3f); blocks p90 %.2f %% (noisy %.2f %%), overall %.2f %% (noisy %.2f %%)"
            % (s + 1, noisy, denoised, denoised / noisy, 100 * rows[-1][3], 100 * rows[-1][5], 100 * rows[-1][4], 100 * rows[-1][6])
        )
    a = np.array(rows)
    for name, f in (("median", np.median), ("worst", np.max)):
        print(
            "%s over %d seeds: ratio %.3f; blocks p90 %.2f %% (noisy %.2f %%), overall %.2f %% (noisy %.2f %%)"
            % (name, len(a), f(a[:, 2]), 100 * f(a[:, 3]), 100 * f(a[:, 5]), 100 * f(a[:, 4]), 100 * f(a[:, 6]))
        )


if __name__ == "__main__":
    main()
