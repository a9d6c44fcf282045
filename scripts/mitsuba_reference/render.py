"""Renders a Mitsuba 3 scene file with Mitsuba's own path tracer for
`photonlab reference SCENE.xml --mitsuba` (which embeds this file and runs it):

    python render.py SCENE.xml --spp N --size W H --out DIR [-D name=value ...]

The scene is rendered as it is, except what a reference needs: the integrator becomes
`path` with unbounded depth (`max_depth=-1`, Russian roulette from depth 5, Mitsuba's
default), the film is `hdrfilm` W x H with a box filter, and the samples are drawn in
64-spp passes with their own seeds. Even passes are averaged into DIR/half_a.exr, odd
ones into DIR/half_b.exr (two independent halves: photonlab estimates the reference's
noise from their difference and averages them). Prints one JSON line of facts.
"""

import argparse
import json
import os
import sys
import time
import xml.etree.ElementTree as ET

PASS_SPP = 64


def patch(text, width, height):
    """The scene text with the reference's integrator and film (see the module doc)."""
    root = ET.fromstring(text)
    for old in root.findall("integrator"):
        root.remove(old)
    integ = ET.Element("integrator", {"type": "path"})
    ET.SubElement(integ, "integer", {"name": "max_depth", "value": "-1"})
    root.insert(0, integ)
    sensor = root.find("sensor")
    if sensor is None:
        sys.exit("error: the scene's <sensor> must be in the file itself (not in an <include>) for a Mitsuba reference")
    for old in sensor.findall("film") + sensor.findall("sampler"):
        sensor.remove(old)
    film = ET.SubElement(sensor, "film", {"type": "hdrfilm"})
    ET.SubElement(film, "integer", {"name": "width", "value": str(width)})
    ET.SubElement(film, "integer", {"name": "height", "value": str(height)})
    ET.SubElement(film, "string", {"name": "pixel_format", "value": "rgb"})
    ET.SubElement(film, "rfilter", {"type": "box"})
    sampler = ET.SubElement(sensor, "sampler", {"type": "independent"})
    ET.SubElement(sampler, "integer", {"name": "sample_count", "value": str(PASS_SPP)})
    return ET.tostring(root, encoding="unicode")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--spp", type=int, required=True)
    ap.add_argument("--size", type=int, nargs=2, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--variant", default=None, help="default: llvm_ad_rgb when DRJIT_LIBLLVM_PATH is set, else scalar_rgb")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-D", dest="defines", action="append", default=[])
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi
    import numpy as np

    variant = a.variant or ("llvm_ad_rgb" if os.environ.get("DRJIT_LIBLLVM_PATH") else "scalar_rgb")
    mi.set_variant(variant)
    if a.threads > 0:
        dr.set_thread_count(a.threads)
    defines = dict(d.split("=", 1) for d in a.defines)
    scene_dir = os.path.dirname(os.path.abspath(a.scene))
    (mi.file_resolver() if hasattr(mi, "file_resolver") else mi.Thread.thread().file_resolver()).prepend(scene_dir)
    with open(a.scene, encoding="utf-8") as f:
        text = patch(f.read(), *a.size)
    t0 = time.perf_counter()
    scene = mi.load_string(text, **defines)
    t_load = time.perf_counter()
    passes = max(2, -(-a.spp // PASS_SPP))
    passes += passes % 2
    halves = [np.zeros((a.size[1], a.size[0], 3)), np.zeros((a.size[1], a.size[0], 3))]
    for i in range(passes):
        img = np.array(mi.render(scene, spp=PASS_SPP, seed=a.seed + i), dtype=np.float64)[..., :3]
        halves[i % 2] += img / (passes // 2)
        print(f"pass {i + 1}/{passes}", file=sys.stderr, flush=True)
    t_end = time.perf_counter()
    os.makedirs(a.out, exist_ok=True)
    for name, h in zip(["half_a", "half_b"], halves):
        mi.Bitmap(h.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(os.path.join(a.out, name + ".exr"))
    print(json.dumps({
        "renderer": f"mitsuba {mi.__version__} {variant}",
        "integrator": "path max_depth=-1 rr_depth=5",
        "threads": dr.thread_count(),
        "spp": passes * PASS_SPP,
        "passes": passes,
        "seeds": [a.seed, a.seed + passes - 1],
        "seconds_load": t_load - t0,
        "seconds_render": t_end - t_load,
    }))


if __name__ == "__main__":
    main()
