#!/usr/bin/env python3
"""The seed-comparison settings of experiments/vs_seed.ron: whole-process wall time of
each, and its error against the converged reference beside the seed's ambient floor.

The seed's program is not in the repository, so this script does not time it and prints
no speed-up over it: a ratio to the seed's times means something only when both programs
ran side by side on one machine (docs/vs_seed.md quotes such a measurement). What can be
measured here is a floor under the seed's error: the seed added an ambient term 0.1*k_d
at every shading point, and the converged reference plus that term alone has RMSE
`ambient floor` (the `albedo` debug picture's note, src/viz/albedo.rs). The seed's image
has that error plus its noise and its hard shadows.

    scripts/vs_seed/run.sh [--runs 5] [--only ring_sppm_1,...] [--out DIR]
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time


def sweep_runs(root):
    """(name, scene key, [--set ...]) for every run in experiments/vs_seed.ron."""
    text = open(os.path.join(root, "experiments", "vs_seed.ron")).read()
    runs = []
    for m in re.finditer(r'\(name:\s*"([^"]+)",\s*set:\s*\[(.*?)\]\s*\)', text, re.S):
        name, sets = m.group(1), re.findall(r'"((?:[^"\\]|\\.)*)"', m.group(2))
        scene = "ring" if name.startswith("ring") else "cornell"
        runs.append((name, scene, sets))
    return runs


def run(photonlab, args, cwd):
    t0 = time.perf_counter()
    p = subprocess.run([photonlab] + args, capture_output=True, text=True, cwd=cwd)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"error: photonlab {' '.join(args)}\n{p.stderr}")
    return wall


def report_in(directory, prefix=""):
    for d in sorted(os.listdir(directory)):
        if d.startswith(prefix) and os.path.isfile(os.path.join(directory, d, "report.json")):
            return json.load(open(os.path.join(directory, d, "report.json")))
    sys.exit(f"error: no report.json under {directory}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--photonlab", required=True)
    ap.add_argument("--runs", type=int, default=5, help="timed runs per setting (median reported)")
    ap.add_argument("--only", default="", help="comma-separated run names")
    ap.add_argument("--out", default="", help="a new vs_seed-* directory is made under DIR for the runs (default: under the system's temporary directory)")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    experiment = os.path.join(root, "experiments", "vs_seed.ron")
    # A fresh directory every time, also under --out: `--task` skips a run whose report
    # exists, so reusing an earlier directory would time processes that do nothing.
    if a.out:
        os.makedirs(a.out, exist_ok=True)
    out = tempfile.mkdtemp(prefix="vs_seed-", dir=os.path.abspath(a.out) if a.out else None)
    os.makedirs(out, exist_ok=True)
    only = set(filter(None, a.only.split(",")))
    all_runs = sweep_runs(root)
    runs = [r for r in all_runs if not only or r[0] in only]

    # The seed's ambient floor per scene: one run with the albedo picture.
    floor = {}
    for scene, exp in (("ring", "ring.ron"), ("cornell", "cornell_mirror.ron")):
        d = os.path.join(out, f"floor_{scene}")
        run(a.photonlab, ["run", exp, "--out", d, "--set", "shade=direct(shadow_samples: 1)", "--set", "output.debug=albedo", "--quiet"], os.path.join(root, "experiments"))
        note = next(n for n in report_in(d)["notes"] if "debug picture `albedo`" in n)
        floor[scene] = float(note.rsplit("RMSE", 1)[1])

    print(f"uptime: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (1- and 5-min load)")
    print(f"{'run':24s} {'wall s (median, min-max)':>26s} {'stages s':>9s} {'RMSE':>7s} {'floor':>7s}")
    for name, scene, sets in runs:
        walls, stages, rmse = [], [], None
        index = [r[0] for r in all_runs].index(name)
        for i in range(a.runs):
            d = os.path.join(out, f"rep{i}")
            # One run of the sweep, as its own process (`--task`).
            walls.append(run(a.photonlab, ["run", experiment, "--task", str(index), "--out", d, "--name", "vs_seed", "--quiet"], root))
            rep = report_in(os.path.join(d, "vs_seed"), f"{index:03d}-")
            stages.append(rep["total_seconds"])
            rmse = rep["error"]["rmse"] if rep.get("error") else float("nan")
        w = statistics.median(walls)
        below = "<" if rmse < floor[scene] else ">="
        print(f"{name:24s} {w:8.3f} ({min(walls):.3f}-{max(walls):.3f}) {statistics.median(stages):9.3f} {rmse:7.4f} {below}{floor[scene]:.4f}")
    print("floor: the RMSE the seed's 0.1*k_d ambient term alone adds to the reference; an image below it")
    print("is below the seed's error whatever the seed's noise")
    print(f"runs in {out}")


if __name__ == "__main__":
    main()
