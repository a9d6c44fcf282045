"""Pins Mitsuba 3's `envmap` lookup as a fixture for the tests in src/material/environment/tests.rs (which cannot
run Mitsuba: CI has none). Run after changing the map or the cases:

    python scripts/mitsuba_fixtures/environment.py   # Mitsuba 3.9.1, scalar_rgb

Writes in tests/fixtures/environment/: sky.exr (16 x 8 linear RGB: a gradient in both
image axes, a bright 3-texel "sun" and a dark texel, so that a flipped row order, a
shifted or mirrored u, or a different filter all change the values) and radiance.json
(for each case of envmap.xml's parameters: the radiance `emitter.eval` returns for rays
leaving the scene along directions `d`: axes, the poles, both sides of the u = 0 seam,
texel centres and random directions).
"""

import json
import os

import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "fixtures", "environment")
W, H = 16, 8

CASES = [
    {"ax": 0.0, "ay": 1.0, "az": 0.0, "angle": 0.0, "scale": 1.0},
    {"ax": 0.0, "ay": 1.0, "az": 0.0, "angle": 90.0, "scale": 1.0},
    {"ax": 0.48, "ay": 0.6, "az": -0.64, "angle": 70.0, "scale": 2.5},  # a unit axis: Mitsuba does not normalise it
]


def sky():
    img = np.zeros((H, W, 3), np.float32)
    for y in range(H):  # y = 0 is the file's first (top) row
        for x in range(W):
            img[y, x] = [0.1 + x / W, 0.2 + 0.5 * y / H, 0.05 + ((3 * x + 5 * y) % 7) / 7.0]
    img[2, 11] = [40.0, 30.0, 20.0]
    img[2, 12] = [20.0, 15.0, 10.0]
    img[3, 11] = [10.0, 8.0, 6.0]
    img[5, 3] = [0.0, 0.0, 0.0]
    mi.Bitmap(img).write(os.path.join(HERE, "sky.exr"))


def directions():
    ds = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    ds += [(1e-3, 0.2, -1), (-1e-3, 0.2, -1), (0.0, -0.3, -1), (0.01, 0.9999, 0.0), (0.0, -0.9999, 0.01)]
    for x in range(W):  # texel centres on two rows
        for y in (1, 5):
            phi = 2 * np.pi * (x + 0.5) / W
            theta = np.pi * y / (H - 1)
            ds.append((np.sin(phi) * np.sin(theta), np.cos(theta), -np.cos(phi) * np.sin(theta)))
    rng = np.random.default_rng(7)
    ds += [tuple(v) for v in rng.normal(size=(60, 3))]
    return [np.array(d, np.float64) / np.linalg.norm(d) for d in ds]


def main():
    sky()
    cases = []
    for c in CASES:
        params = {k: str(v) for k, v in c.items()}
        scene = mi.load_file(os.path.join(HERE, "envmap.xml"), **params)
        em = scene.emitters()[0]
        rows = []
        for d in directions():
            d32 = mi.ScalarVector3f(d)  # the f32 direction Mitsuba evaluates
            si = mi.SurfaceInteraction3f()
            si.wi = -d32
            L = em.eval(si)
            rows.append({"d": [float(d32[0]), float(d32[1]), float(d32[2])], "L": [float(L[0]), float(L[1]), float(L[2])]})
        cases.append({"params": c, "eval": rows})
    with open(os.path.join(HERE, "radiance.json"), "w") as f:
        json.dump({"mitsuba": mi.__version__, "variant": "scalar_rgb", "data": cases}, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
