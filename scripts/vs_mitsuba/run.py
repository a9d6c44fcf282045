"""photonlab vs Mitsuba 3 at equal error. Run through run.sh, which
makes the venv, finds libLLVM and builds photonlab; see docs/vs_mitsuba.md.

For each scene, back to back so both renderers share the machine's conditions:
  1. Mitsuba 3 (`llvm_ad_rgb`, stock `path`, --threads threads, 500x500) at each --spp,
     each render its own process; with --cold (default) first with an empty Dr.Jit
     kernel cache (JIT compile included), then again with the cache it filled (warm).
  2. photonlab, every run of experiments/vs_mitsuba.ron that belongs to the scene, each
     its own process (`photonlab run vs_mitsuba.ron --task I`), so the time includes
     start-up, scene load and BVH build.
Both images are measured against the same reference with photonlab's RMSE
(src/metrics/error.rs; Mitsuba's images through `photonlab compare`). Times are wall
seconds of the whole process, plus its CPU seconds (user + sys, from wait4), which moves
less when other jobs share the cores.

The table: for each target error (Mitsuba's RMSE at --targets spp), Mitsuba's time,
photonlab's time to reach that error (the cheapest photonlab setting whose RMSE is at or
below it, and a log-log interpolation along photonlab's error-vs-time front), and the
ratios.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
SCENES = {
    "cornell_mirror": ("scenes/cornell_box_reflective_sphere.obj", "refs/cornell_box_reflective_sphere_ref.exr"),
    "ring": ("scenes/reflective_ring.obj", "refs/reflective_ring_photonlab_path.exr"),
}


def timed(cmd, env=None, log=None):
    """Runs cmd, returns (wall seconds, stdout). Raises with the output on failure."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, cwd=ROOT, text=True)
    out, _ = p.communicate()
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"command failed ({p.returncode}): {' '.join(cmd)}\n{out}")
    if log:
        with open(log, "a") as f:
            f.write(f"$ {' '.join(cmd)}\n{out}\n")
    return wall, out


def children_cpu():
    r = os.times()
    return r.children_user + r.children_system


def run_cpu(cmd, env=None, log=None):
    """timed() plus the child's CPU seconds (user + sys): os.times() counts reaped children."""
    c0 = children_cpu()
    wall, out = timed(cmd, env, log)
    return wall, children_cpu() - c0, out


def rmse_of(photonlab, img, ref, out_dir, name):
    subprocess.run([photonlab, "compare", img, ref, "--out", out_dir, "--name", name],
                   check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    with open(os.path.join(out_dir, name, "metrics.json")) as f:
        m = json.load(f)
    return m["rmse"] if "rmse" in m else m["metrics"]["rmse"]


def mitsuba_runs(a, scene_key, out):
    scene, ref = SCENES[scene_key]
    rows = []
    for spp in a.spp:
        home = os.path.join(out, "drjit-home", f"{scene_key}-{spp}")
        shutil.rmtree(home, ignore_errors=True)
        os.makedirs(home)
        env = dict(os.environ, HOME=home)
        for mode in (["cold", "warm"] if a.cold else ["warm"]):
            img = os.path.join(out, f"mitsuba-{scene_key}-{spp}spp-{mode}.exr")
            cmd = [sys.executable, os.path.join(HERE, "mitsuba_render.py"), scene, "--spp", str(spp),
                   "--threads", str(a.threads), "--out", img, "--work", os.path.join(out, f"meshes-{scene_key}")]
            if a.bg_spp is not None:
                cmd += ["--bg-spp", str(a.bg_spp)]
            wall, cpu, text = run_cpu(cmd, env, os.path.join(out, "log.txt"))
            inner = json.loads(text.strip().splitlines()[-1])
            err = rmse_of(a.photonlab, img, ref, out, f"cmp-mitsuba-{scene_key}-{spp}-{mode}")
            rows.append({"renderer": "mitsuba", "scene": scene_key, "setting": f"path {spp} spp", "spp": spp,
                         "jit": mode, "wall": wall, "cpu": cpu, "rmse": err, "inner": inner})
            print(f"  mitsuba {scene_key:14s} {spp:4d} spp {mode}: {wall:7.2f} s wall {cpu:7.2f} s cpu  RMSE {err:.5f}"
                  f"  (light pass {inner['seconds_light_pass']:.2f} s, backdrop {inner['seconds_backdrop_pass']:.2f} s)",
                  flush=True)
    return rows


def photonlab_runs(a, scene_key, out, plan):
    rows = []
    for run in plan:
        if run["scene_key"] != scene_key:
            continue
        name = f"photonlab-{scene_key}"
        cmd = [a.photonlab, "run", a.experiment, "--task", str(run["index"]), "--out", out, "--name", name,
               "--threads", str(a.threads), "--no-trace"]
        wall, cpu, _ = run_cpu(cmd, None, os.path.join(out, "log.txt"))
        d = os.path.join(out, name)
        with open(os.path.join(d, run["dir"], "report.json")) as f:
            rep = json.load(f)
        err = rep["error"]["rmse"]
        rows.append({"renderer": "photonlab", "scene": scene_key, "setting": run["name"], "wall": wall, "cpu": cpu,
                     "rmse": err, "inner": {"total_seconds": rep["total_seconds"],
                                            "load_seconds": rep.get("load_seconds")}})
        print(f"  photonlab {scene_key:13s} {run['name']:28s}: {wall:7.2f} s wall {cpu:7.2f} s cpu  RMSE {err:.5f}",
              flush=True)
    return rows


def sweep_plan(a, out):
    """The runs of the experiment (index, name, scene). photonlab writes the plan
    (sweep.json) when it runs any task, so task 0 is run once at 8x8 into plan/."""
    subprocess.run([a.photonlab, "run", a.experiment, "--task", "0", "--out", out, "--name", "plan",
                    "--size", "8", "8", "--no-trace"], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "plan", "sweep.json")) as f:
        sweep = json.load(f)
    plan = []
    for r in sweep["runs"]:
        sets = " ".join(r.get("set", []))
        key = "ring" if "reflective_ring" in sets else "cornell_mirror"
        plan.append({"index": r["index"], "dir": r["name"], "name": r["name"].split("-", 1)[-1], "scene_key": key})
    return plan


def front(rows, key):
    """Pareto front (time ascending, error strictly falling) of photonlab's runs."""
    pts = sorted((r[key], r["rmse"], r["setting"]) for r in rows)
    out, best = [], math.inf
    for t, e, s in pts:
        if e < best:
            out.append((t, e, s))
            best = e
    return out


def time_to_error(rows, key, target):
    """(cheapest setting reaching target, its time), and the log-log interpolated time."""
    f = front(rows, key)
    reach = [p for p in f if p[1] <= target]
    if not reach:
        return None, None, None
    pick = reach[0]
    interp = pick[0]
    i = f.index(pick)
    if i > 0:
        (t0, e0, _), (t1, e1, _) = f[i - 1], f[i]
        u = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
        interp = math.exp(math.log(t0) + u * (math.log(t1) - math.log(t0)))
    return pick[2], pick[0], interp


def table(rows, a):
    lines = []
    for scene_key in a.scenes:
        ms = [r for r in rows if r["renderer"] == "mitsuba" and r["scene"] == scene_key]
        ps = [r for r in rows if r["renderer"] == "photonlab" and r["scene"] == scene_key]
        if not ms or not ps:
            continue
        lines.append(f"\n### {scene_key}\n")
        lines.append("| target RMSE (Mitsuba spp) | Mitsuba wall s (warm / cold JIT) | Mitsuba CPU s | photonlab setting reaching it"
                     " | its RMSE | photonlab wall s | interp. wall s | CPU s | ratio wall (warm / cold) | ratio CPU |")
        lines.append("|---|---:|---:|---|---:|---:|---:|---:|---:|---:|")
        for spp in a.targets:
            warm = [r for r in ms if r["spp"] == spp and r["jit"] == "warm"]
            cold = [r for r in ms if r["spp"] == spp and r["jit"] == "cold"]
            if not warm:
                continue
            w = warm[0]
            target = w["rmse"]
            name, t, ti = time_to_error(ps, "wall", target)
            cname, tc, _ = time_to_error(ps, "cpu", target)
            cold_s = f"{cold[0]['wall']:.2f}" if cold else "–"
            if name is None:
                lines.append(f"| {target:.4f} ({spp}) | {w['wall']:.2f} / {cold_s} | {w['cpu']:.2f} | not reached | | | | | | |")
                continue
            prmse = next(r["rmse"] for r in ps if r["setting"] == name)
            pcpu = next(r["cpu"] for r in ps if r["setting"] == name)
            ratio_cold = f"{cold[0]['wall'] / t:.1f}x" if cold else "–"
            lines.append(f"| {target:.4f} ({spp}) | {w['wall']:.2f} / {cold_s} | {w['cpu']:.2f} | {name} | {prmse:.4f} |"
                         f" {t:.2f} | {ti:.2f} | {pcpu:.2f} | {w['wall'] / t:.1f}x / {ratio_cold} |"
                         f" {w['cpu'] / tc:.1f}x |")
        lines.append("\nAll runs:\n")
        lines.append("| renderer | setting | JIT | wall s | CPU s | RMSE | inside the process |")
        lines.append("|---|---|---|---:|---:|---:|---|")
        for r in ms + ps:
            i = r["inner"]
            if r["renderer"] == "mitsuba":
                inner = (f"start-up+import {i['seconds_startup_import']:.2f}, convert+load {i['seconds_convert_load']:.2f},"
                         f" light pass {i['seconds_light_pass']:.2f}, backdrop pass {i['seconds_backdrop_pass']:.2f} s")
            else:
                inner = f"load {i['load_seconds'] or 0:.2f}, stages {i['total_seconds']:.2f} s"
            lines.append(f"| {r['renderer']} | {r['setting']} | {r.get('jit', '')} | {r['wall']:.2f} | {r['cpu']:.2f}"
                         f" | {r['rmse']:.5f} | {inner} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--photonlab", default=os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                                                        "release", "photonlab"))
    ap.add_argument("--experiment", default="experiments/vs_mitsuba.ron")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--spp", type=int, nargs="+", default=[4, 16, 64], help="Mitsuba sample counts")
    ap.add_argument("--targets", type=int, nargs="+", default=[16, 64], help="Mitsuba spp whose RMSE are the targets")
    ap.add_argument("--bg-spp", type=int, default=None, help="Mitsuba backdrop-pass spp (default min(spp, 16))")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--no-cold", dest="cold", action="store_false", help="skip the empty-JIT-cache Mitsuba runs")
    ap.add_argument("--out", default=None, help="default runs/vs_mitsuba-<time>")
    a = ap.parse_args()
    out = os.path.abspath(a.out or os.path.join(ROOT, "runs", time.strftime("vs_mitsuba-%Y%m%d-%H%M%S")))
    if os.path.exists(out) and os.listdir(out):
        sys.exit(f"error: {out} exists and is not empty")
    os.makedirs(out, exist_ok=True)
    plan = sweep_plan(a, out)
    with open("/proc/loadavg") as f:
        load_before = f.read().split()[:3]
    print(f"load average before: {' '.join(load_before)}; writing {out}", flush=True)
    rows = []
    for scene_key in a.scenes:
        rows += mitsuba_runs(a, scene_key, out)
        rows += photonlab_runs(a, scene_key, out, plan)
    with open("/proc/loadavg") as f:
        load_after = f.read().split()[:3]
    text = f"load average before {' '.join(load_before)}, after {' '.join(load_after)}; threads {a.threads}\n" + table(rows, a)
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(rows, f, indent=1)
    with open(os.path.join(out, "table.md"), "w") as f:
        f.write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
