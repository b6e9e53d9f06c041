#!/usr/bin/env python3
"""Reference values of Mitsuba 3's `roughdielectric` and `roughconductor` for icefall's BSDF tests.

Writes tests/fixtures/mitsuba_roughdielectric.json and tests/fixtures/mitsuba_roughconductor.json:
for a grid of (distribution, alpha, eta, wo, wi) the values of Mitsuba's `bsdf.eval` and
`bsdf.pdf` (scalar_rgb variant, radiance transport). Run from the repository root (needs
`pip install mitsuba==3.9.1`):

    python3 tools/mitsuba_bsdf_reference.py

Conventions, translated to icefall's: Mitsuba's `si.wi` points towards the viewer, which is
icefall's `wo`; Mitsuba's `wo` argument is icefall's `wi` (towards the light). Mitsuba's eval
includes the cosine factor |cos theta| of that direction, so icefall's f = eval / |wi.z|. Both use
eta = IOR inside / IOR outside with the outside where z > 0, and both scale transmitted
radiance by 1/eta'^2. Numbers are float32 (what scalar_rgb computes with), shortest text.
Mitsuba's conductor is one-sided, so its grid only has directions above the surface.
"""

import json
import math
import os

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")

FIXTURES = os.path.join("tests", "fixtures")
GOLD_ETA = [0.143, 0.374, 1.442]
GOLD_K = [3.983, 2.385, 1.603]


def f32(x):
    """x rounded to float32, printed with the shortest text that reads back as the same f32."""
    return str(np.float32(x))


def direction(theta_deg, phi_deg):
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return [f32(c) for c in (math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t))]


def evaluate(bsdf, wo, wi):
    """Mitsuba's (eval, pdf) for icefall's (wo, wi)."""
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(*map(float, wo))
    wi_m = mi.Vector3f(*map(float, wi))
    ctx = mi.BSDFContext()
    return bsdf.eval(ctx, si, wi_m), bsdf.pdf(ctx, si, wi_m)


def write(name, columns, rows):
    source = f"Mitsuba {mi.__version__} scalar_rgb, tools/mitsuba_bsdf_reference.py"
    text = ('{"source":' + json.dumps(source) + ',"columns":' + json.dumps(columns)
            + ',"rows":[\n' + ",\n".join("[" + ",".join(r) + "]" for r in rows) + "\n]}\n")
    json.loads(text)
    path = os.path.join(FIXTURES, name)
    os.makedirs(FIXTURES, exist_ok=True)
    with open(path + ".tmp", "w") as f:
        f.write(text)
    os.replace(path + ".tmp", path)
    print(f"wrote {len(rows)} rows to {path}")


def roughdielectric():
    rows = []
    for distribution in ("beckmann", "ggx"):
        for alpha in (0.05, 0.3, 0.7):
            for eta in (1.31, 1.0 / 1.31):
                bsdf = mi.load_dict({
                    "type": "roughdielectric",
                    "distribution": distribution,
                    "alpha": alpha,
                    "int_ior": eta,
                    "ext_ior": 1.0,
                })
                for theta_o in (10.0, 50.0, 80.0, 140.0):
                    wo = direction(theta_o, 20.0)
                    for theta_i in (5.0, 35.0, 65.0, 100.0, 130.0, 160.0, 175.0):
                        for dphi in (180.0, 120.0):
                            wi = direction(theta_i, 20.0 + dphi)
                            value, pdf = evaluate(bsdf, wo, wi)
                            rows.append([f'"{distribution}"', str(alpha), f32(eta), *wo, *wi,
                                         f32(value[0]), f32(pdf)])
    write("mitsuba_roughdielectric.json",
          ["distribution", "alpha", "eta", "wo_x", "wo_y", "wo_z", "wi_x", "wi_y", "wi_z",
           "eval_cos", "pdf"], rows)


def roughconductor():
    rows = []
    for distribution in ("beckmann", "ggx"):
        for alpha in (0.1, 0.5):
            bsdf = mi.load_dict({
                "type": "roughconductor",
                "distribution": distribution,
                "alpha": alpha,
                "eta": {"type": "rgb", "value": GOLD_ETA},
                "k": {"type": "rgb", "value": GOLD_K},
            })
            for theta_o in (0.0, 45.0, 75.0):
                wo = direction(theta_o, 20.0)
                for theta_i in (10.0, 40.0, 60.0, 85.0):
                    for dphi in (180.0, 150.0):
                        wi = direction(theta_i, 20.0 + dphi)
                        value, pdf = evaluate(bsdf, wo, wi)
                        rows.append([f'"{distribution}"', str(alpha), *wo, *wi,
                                     *(f32(value[c]) for c in range(3)), f32(pdf)])
    write("mitsuba_roughconductor.json",
          ["distribution", "alpha", "wo_x", "wo_y", "wo_z", "wi_x", "wi_y", "wi_z",
           "eval_cos_r", "eval_cos_g", "eval_cos_b", "pdf"], rows)


if __name__ == "__main__":
    roughdielectric()
    roughconductor()
