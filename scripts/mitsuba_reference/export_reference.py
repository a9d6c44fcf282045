"""A converged Mitsuba 3 reference of any scene photonlab reads, rendered from the XML that
`photonlab export-mitsuba` writes for it, in the project's reference format: EXR + PNG +
`_meta.json` with the reference's own noise measured from two independent halves.

    python scripts/mitsuba_reference/export_reference.py scenes/cornell_glass.ron \
        --spp 8192 --size 64 64 --out refs --name cornell_glass_mitsuba_ref \
        --photonlab target/debug/photonlab [--integrator path|ptracer]

`--integrator path` (the default) is Mitsuba's unidirectional path tracer with unbounded
depth (Russian roulette from depth 5, Mitsuba's default). `ptracer` is its light tracer:
it connects light paths to the camera from diffuse and glossy vertices only, so it makes
the reference of a scene lit by a delta light through glass (L S+ D E: a path tracer
cannot sample it) when the camera sees only such surfaces, never a specular one.

The samples are drawn in 64-spp passes, each with its own seed: even passes are averaged
into one half, odd ones into the other, as `photonlab reference --mitsuba` does. The two
halves are two renders with different seeds; `rmse_between_halves` is the RMSE between
them (photonlab's `compare`). With per-pixel variance s2 in each half, the average has
s2/2, so its RMSE against the converged image is about rmse_between_halves / 2
(`est_ref_rmse`) and its relMSE about relmse_between_halves / 4 (`est_ref_relmse`).
Needs the `mitsuba` Python package (3.9.1 was used) and, for the LLVM variant, a libLLVM
>= 19 in DRJIT_LIBLLVM_PATH (scripts/vs_mitsuba/run.sh finds or installs one).
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

PASS_SPP = 64
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))


def passes_for(spp):
    n = max(2, -(-spp // PASS_SPP))
    return n + n % 2


def with_integrator(text, integrator):
    """The exported scene text with the reference's integrator (unbounded depth)."""
    root = ET.fromstring(text)
    for old in root.findall("integrator"):
        root.remove(old)
    integ = ET.Element("integrator", {"type": integrator})
    ET.SubElement(integ, "integer", {"name": "max_depth", "value": "-1"})
    root.insert(0, integ)
    return ET.tostring(root, encoding="unicode")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="any scene photonlab reads (.ron, seed .obj, OBJ, Mitsuba .xml)")
    ap.add_argument("--spp", type=int, required=True, help="samples per pixel (rounded up to an even number of 64-spp passes)")
    ap.add_argument("--size", type=int, nargs=2, default=(64, 64))
    ap.add_argument("--integrator", choices=["path", "ptracer"], default="path")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True, help="directory of the reference")
    ap.add_argument("--name", required=True, help="file stem: NAME.exr, NAME.png, NAME_meta.json")
    ap.add_argument("--photonlab", required=True, help="the photonlab binary (exports the scene; its `compare` measures the halves)")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi
    import numpy as np

    mi.set_variant(a.variant)
    dr.set_thread_count(a.threads)
    work = tempfile.mkdtemp(prefix="export-reference-")
    xml = os.path.join(work, "scene.xml")
    w, h = a.size
    export = subprocess.run([a.photonlab, "export-mitsuba", a.scene, xml, "--size", str(w), str(h), "--spp", str(PASS_SPP)],
                            check=True, capture_output=True, text=True)
    notes = [l[len("note: "):] for l in export.stdout.splitlines() if l.startswith("note: ")]
    with open(xml, encoding="utf-8") as f:
        text = with_integrator(f.read(), a.integrator)
    mi.Thread.thread().file_resolver().prepend(work)
    scene = mi.load_string(text)
    n = passes_for(a.spp)
    halves = [np.zeros((h, w, 3)), np.zeros((h, w, 3))]
    t0 = time.perf_counter()
    for i in range(n):
        img = np.array(mi.render(scene, spp=PASS_SPP, seed=a.seed + i), dtype=np.float64)[..., :3]
        halves[i % 2] += img / (n // 2)
        print(f"pass {i + 1}/{n} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    seconds = time.perf_counter() - t0
    paths = [os.path.join(work, f"half_{k}.exr") for k in "ab"]
    for p, img in zip(paths, halves):
        mi.Bitmap(img.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(p)
    subprocess.run([a.photonlab, "compare", paths[0], paths[1], "--out", work, "--name", "halves"],
                   check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(work, "halves", "metrics.json")) as f:
        m = json.load(f)
    m = m.get("metrics", m)
    avg = (halves[0] + halves[1]) / 2
    os.makedirs(a.out, exist_ok=True)
    mi.Bitmap(avg.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(os.path.join(a.out, a.name + ".exr"))
    # The display PNG: sRGB, 8 bits, clamped (like every reference's; never read as radiance).
    png = mi.Bitmap(avg.astype(np.float32), mi.Bitmap.PixelFormat.RGB)
    png.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True).write(os.path.join(a.out, a.name + ".png"))
    depth = "max_depth=-1 rr_depth=5" if a.integrator == "path" else "max_depth=-1 rr_depth=5 (light tracer)"
    meta = {
        "scene": os.path.relpath(os.path.abspath(a.scene), REPO),
        "hash": "photonlab export-mitsuba",
        "integrator": f"mitsuba {mi.__version__} {a.variant} {a.integrator} {depth}",
        "resolution": [w, h],
        "spp": n * PASS_SPP,
        "seconds": seconds,
        "seeds": [a.seed, a.seed + n - 1],
        "rmse_between_halves": m["rmse"],
        "relmse_between_halves": m["relmse"],
        "est_ref_rmse": m["rmse"] / 2,
        "est_ref_relmse": m["relmse"] / 4,
        "mean_rgb": [float(x) for x in avg.reshape(-1, 3).mean(0)],
        "film": f"{w}x{h} box filter, 64-spp passes: even ones one half, odd ones the other",
        "export_notes": notes,
        "final": True,
        "threads": dr.thread_count(),
        "command": "python scripts/mitsuba_reference/export_reference.py " + " ".join(sys.argv[1:]),
    }
    with open(os.path.join(a.out, a.name + "_meta.json"), "w") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(meta))


if __name__ == "__main__":
    main()
