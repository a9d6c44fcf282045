"""A converged Mitsuba 3 reference of a seed-dialect scene (.obj with the seed's
extensions), in the project's reference format: EXR + PNG + `_meta.json` with the noise
estimate from two independent halves.

    python seed_reference.py scenes/reflective_ring.obj --spp 2048 --bg-spp 256 \
        --size 128 128 --out refs --name reflective_ring_mitsuba_ref --photonlab target/release/photonlab

The scene goes through scripts/vs_mitsuba/seed_to_mitsuba.py, which gives Mitsuba
exactly photonlab's semantics (one-sided faces, the seed's diffuse + mirror materials,
and the backdrop that does not light, rendered as a second pass). Both passes are drawn
in 64-spp passes with their own seeds; even passes go into one half, odd ones into the
other, as `photonlab reference --mitsuba` does. The halves' difference gives the noise:
with σ² per-pixel variance in each half the average has σ²/2, so its RMSE against the
converged image is ≈ RMSE(a, b)/2 and its relMSE ≈ relMSE(a, b)/4 (photonlab's
`compare` computes the two figures, so they are the metric the runs report).
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

PASS_SPP = 64
HERE = os.path.dirname(os.path.abspath(__file__))


def passes_for(spp):
    n = max(2, -(-spp // PASS_SPP))
    return n + n % 2


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, required=True, help="light-pass samples per pixel (rounded up to an even number of 64-spp passes)")
    ap.add_argument("--bg-spp", type=int, default=256, help="backdrop-pass samples per pixel")
    ap.add_argument("--size", type=int, nargs=2, default=(500, 500))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True, help="directory of the reference")
    ap.add_argument("--name", required=True, help="file stem: NAME.exr, NAME.png, NAME_meta.json")
    ap.add_argument("--photonlab", required=True, help="the photonlab binary (its `compare` measures the halves)")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi
    import numpy as np

    mi.set_variant(a.variant)
    dr.set_thread_count(a.threads)
    sys.path.insert(0, os.path.join(HERE, "..", "vs_mitsuba"))
    from seed_to_mitsuba import MitsubaScene, SeedScene, exr_write

    work = tempfile.mkdtemp(prefix="seed-reference-")
    seed = SeedScene(a.scene)
    conv = MitsubaScene(seed, os.path.join(work, "meshes"), *a.size)
    w, h = a.size
    halves = [np.zeros((h, w, 3)), np.zeros((h, w, 3))]
    t0 = time.perf_counter()
    seconds = {}
    next_seed = a.seed
    for label, spp, backdrop in (("light", a.spp, False), ("backdrop", a.bg_spp, True)):
        if spp <= 0:
            continue
        scene = mi.load_dict(conv.scene_dict(PASS_SPP, backdrop=backdrop))
        n = passes_for(spp)
        t = time.perf_counter()
        for i in range(n):
            img = np.array(mi.render(scene, spp=PASS_SPP, seed=next_seed), dtype=np.float64)[..., :3]
            next_seed += 1
            halves[i % 2] += img / (n // 2)
            print(f"{label} pass {i + 1}/{n}", file=sys.stderr, flush=True)
        seconds[label] = time.perf_counter() - t
        seconds[label + "_spp"] = n * PASS_SPP
    total = time.perf_counter() - t0
    paths = [os.path.join(work, f"half_{k}.exr") for k in "ab"]
    for p, img in zip(paths, halves):
        exr_write(p, img)
    subprocess.run([a.photonlab, "compare", paths[0], paths[1], "--out", work, "--name", "halves"],
                   check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(work, "halves", "metrics.json")) as f:
        m = json.load(f)
    m = m.get("metrics", m)
    avg = (halves[0] + halves[1]) / 2
    os.makedirs(a.out, exist_ok=True)
    exr = os.path.join(a.out, a.name + ".exr")
    exr_write(exr, avg)
    # The display PNG: sRGB, 8 bits, clamped (like every reference's; never read as radiance).
    png = mi.Bitmap(avg.astype(np.float32), mi.Bitmap.PixelFormat.RGB)
    png.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True).write(os.path.join(a.out, a.name + ".png"))
    mean = avg.reshape(-1, 3).mean(0)
    meta = {
        "scene": os.path.relpath(os.path.abspath(a.scene), os.path.abspath(os.path.join(HERE, "..", ".."))),
        "hash": "seed_to_mitsuba",
        "integrator": f"mitsuba {mi.__version__} {a.variant} path max_depth=-1 rr_depth=5 (scripts/vs_mitsuba/seed_to_mitsuba.py: light pass + backdrop pass)",
        "resolution": [w, h],
        "spp": seconds.get("light_spp", 0),
        "bg_spp": seconds.get("backdrop_spp", 0),
        "seconds": total,
        "seconds_light_pass": seconds.get("light", 0.0),
        "seconds_bg_pass": seconds.get("backdrop", 0.0),
        "seeds": [a.seed, next_seed - 1],
        "est_ref_rmse": m["rmse"] / 2,
        "est_ref_relmse": m["relmse"] / 4,
        "mean_rgb": [float(x) for x in mean],
        "film": f"{w}x{h} box filter, 64-spp passes: even ones one half, odd ones the other",
        "final": True,
        "threads": dr.thread_count(),
        "command": "python scripts/mitsuba_reference/seed_reference.py " + " ".join(sys.argv[1:]),
    }
    with open(os.path.join(a.out, a.name + "_meta.json"), "w") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(meta))


if __name__ == "__main__":
    main()
