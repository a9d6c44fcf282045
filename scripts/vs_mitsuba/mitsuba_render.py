"""One Mitsuba 3 render of a seed scene, as its own process (so its wall time includes
Python start-up, the import, scene conversion and load, the JIT and the render).

    python mitsuba_render.py SCENE.obj --spp 16 --out img.exr [--bg-spp N] [--threads 2]

Renders the light pass (stock `path` integrator, unbounded depth, Russian roulette from
depth 5 — how the references were made) and the backdrop pass (see seed_to_mitsuba.py),
adds them, writes a float32 RGB EXR and prints one JSON line of timings.
"""

import argparse
import json
import os
import sys
import time

T0 = time.perf_counter()

import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, required=True)
    ap.add_argument("--bg-spp", type=int, default=None, help="backdrop pass samples (default: min(spp, 16))")
    ap.add_argument("--size", type=int, nargs=2, default=(500, 500))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--out", required=True)
    ap.add_argument("--work", default=None, help="where the converted meshes go (default: next to --out)")
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi

    mi.set_variant(a.variant)
    dr.set_thread_count(a.threads)
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from seed_to_mitsuba import MitsubaScene, SeedScene, exr_write

    t_import = time.perf_counter()
    seed = SeedScene(a.scene)
    conv = MitsubaScene(seed, a.work or os.path.splitext(a.out)[0] + "_meshes", *a.size)
    bg_spp = a.bg_spp if a.bg_spp is not None else min(a.spp, 16)
    light = mi.load_dict(conv.scene_dict(a.spp, backdrop=False))
    backdrop = mi.load_dict(conv.scene_dict(bg_spp, backdrop=True)) if bg_spp > 0 else None
    t_load = time.perf_counter()
    img = mi.render(light, spp=a.spp, seed=a.seed)
    img = np.array(img)[..., :3]
    t_light = time.perf_counter()
    if backdrop is not None:
        bg = np.array(mi.render(backdrop, spp=bg_spp, seed=a.seed + 1))[..., :3]
        img = img + bg
    t_bg = time.perf_counter()
    exr_write(a.out, img)
    t_end = time.perf_counter()
    print(json.dumps({
        "renderer": f"mitsuba {mi.__version__} {a.variant} path", "threads": dr.thread_count(),
        "spp": a.spp, "bg_spp": bg_spp, "out": a.out,
        "seconds_startup_import": t_import - T0, "seconds_convert_load": t_load - t_import,
        "seconds_light_pass": t_light - t_load, "seconds_backdrop_pass": t_bg - t_light,
        "seconds_write": t_end - t_bg, "seconds_in_process": t_end - T0,
    }))


if __name__ == "__main__":
    main()
