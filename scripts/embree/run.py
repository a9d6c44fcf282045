"""photonlab's BVH against Embree on the same machine, mesh and rays (docs/bvh.md).

    scripts/embree/run.sh [--rounds 3]

Installs embreex (Embree 4 bindings) into a venv under the cargo target directory, has the
BVH bench write its 100k-triangle torus and its coherent / incoherent ray sets
(`BVH_DUMP`), then alternates, `--rounds` times: the bench's single-ray (`wide8`) and
batch (`stream8`) rows on one thread, and Embree's `rtcIntersect1` on one thread. Both
sides trace two-sided triangles (`BVH_TWO_SIDED=1`: Embree's default build has no
back-face culling), so both find the same hits; the script checks the hit counts agree.
Prints M rays per CPU-second, medians over rounds, and the per-round ratios to Embree.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
VENV = TARGET / "embree-venv"
DUMP = TARGET / "embree-input"
PINS = ["embreex==4.4.0.post1", "numpy"]
ROW = re.compile(r"^\s*(\w+) 1t\s+(\S+):\s+([\d.]+) \|\s+([\d.?]+) M rays/s\s+\((\d+)% hit")


def sh(cmd, env=None):
    return subprocess.run(cmd, cwd=ROOT, env={**os.environ, **(env or {})}, check=True, capture_output=True, text=True).stdout


def ours():
    out = sh(["cargo", "bench", "--bench", "bvh", "--", "nomatch"],
             {"BVH_TWO_SIDED": "1", "BVH_CASES": "coherent/1t,incoherent/1t", "BVH_LAYOUTS": "wide8,stream8"})
    rows = {}
    for line in out.splitlines():
        m = ROW.match(line)
        if m:
            rows[(m[1], m[2])] = (float(m[4]), int(m[5]))
    return rows


def embree(py):
    rows = {}
    for line in sh([str(py), str(ROOT / "scripts/embree/embree_trace.py"), str(DUMP)]).splitlines():
        name, hits, n, _wall, cpu = line.split()
        rows[name] = (float(cpu), round(100 * int(hits) / int(n)))
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    py = VENV / "bin" / "python"
    if not py.exists():
        print(f"== python3 -m venv {VENV}; pip install {' '.join(PINS)}", flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    subprocess.run([str(py), "-m", "pip", "install", "-q", *PINS], check=True)
    print("== cargo bench --bench bvh (BVH_DUMP)", flush=True)
    sh(["cargo", "bench", "--bench", "bvh", "--", "nomatch"], {"BVH_TWO_SIDED": "1", "BVH_DUMP": str(DUMP)})
    ratios, figures = {}, {}
    for k in range(a.rounds):
        o, e = ours(), embree(py)
        for case in ["coherent", "incoherent"]:
            figures.setdefault((case, "embree"), []).append(e[case][0])
            for layout in ["wide8", "stream8"]:
                cpu, hit = o[(case, layout)]
                if abs(hit - e[case][1]) > 1:
                    sys.exit(f"{case}: photonlab hits {hit}% of the rays, Embree {e[case][1]}%: not the same query")
                figures.setdefault((case, layout), []).append(cpu)
                ratios.setdefault((case, layout), []).append(cpu / e[case][0])
        print(f"round {k + 1}: " + ", ".join(f"{c} embree {e[c][0]:.2f} wide8 {o[(c, 'wide8')][0]:.2f} stream8 {o[(c, 'stream8')][0]:.2f}"
                                              for c in ["coherent", "incoherent"]), flush=True)
    print(f"\nM rays per CPU-second, one thread, medians of {a.rounds} alternating rounds (torus, 100 352 two-sided triangles)")
    print(f"{'case':>10} {'Embree rtcIntersect1':>21} {'photonlab closest_hit':>22} {'photonlab closest_hits':>23}")
    for case in ["coherent", "incoherent"]:
        med = lambda l: statistics.median(figures[(case, l)])
        rat = lambda l: statistics.median(ratios[(case, l)])
        print(f"{case:>10} {med('embree'):>21.2f} {med('wide8'):>14.2f} ({rat('wide8'):.2f}x) {med('stream8'):>15.2f} ({rat('stream8'):.2f}x)")


if __name__ == "__main__":
    main()
