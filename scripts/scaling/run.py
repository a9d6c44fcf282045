#!/usr/bin/env python3
"""Per-stage scaling from 1 to 2 threads: each stage's speed-up on two threads.

Runs one experiment alternately with --threads 1 and --threads 2, N rounds, each run its
own process, and prints each stage's median seconds per thread count, the ratio of the
medians, and the median (min-max) of the per-round ratios: each round's 1-thread run and
2-thread run follow each other, so a round's ratio compares runs made seconds apart, which
a shared machine's slow spells (the same binary's 1-thread time moved 1.5-2.1 s within a
minute) disturb less than they disturb the medians. The spread is printed so that noise
can be read off.

    scripts/scaling/run.sh [--rounds 5] [EXPERIMENT] [--set PATH=VALUE ...]
Default: the ring with 2M global + 1M caustic photons, photon_direct_vis at 1 spp with 4
shadow samples, no cache: every stage long enough to time.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

DEFAULT_SETS = [
    "photons=standard(count: 2000000, caustic_count: 1000000)",
    "cache=off()",
    "shade=photon_direct_vis(spp: 1, shadow_samples: 4)",
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--photonlab", required=True)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("experiment", nargs="?", default="experiments/ring.ron")
    ap.add_argument("--set", action="append", default=None, help="override (repeatable; replaces the default overrides)")
    a = ap.parse_args()
    sets = a.set if a.set is not None else (DEFAULT_SETS if a.experiment == "experiments/ring.ron" else [])
    out = tempfile.mkdtemp(prefix="scaling-")
    times = {1: {}, 2: {}}
    walls = {1: [], 2: []}
    for r in range(a.rounds):
        for t in (1, 2):
            name = f"t{t}_r{r}"
            args = [a.photonlab, "run", a.experiment, "--threads", str(t), "--out", out, "--name", name, "--quiet", "--no-trace"]
            for s in sets:
                args += ["--set", s]
            p = subprocess.run(args, capture_output=True, text=True)
            if p.returncode != 0:
                sys.exit(f"error: {' '.join(args)}\n{p.stderr}")
            rep = json.load(open(os.path.join(out, name, "report.json")))
            for s in rep["stages"]:
                times[t].setdefault(s["stage"], []).append(s["seconds"])
            walls[t].append(rep["total_seconds"])
    print(f"{a.experiment} {' '.join('--set ' + s for s in sets)}")
    print(f"load average now: {os.getloadavg()[0]:.2f}; {a.rounds} alternating rounds")
    print(f"{'stage':14s} {'1 thread s (min-max)':>24s} {'2 threads s (min-max)':>24s} {'speed-up':>9s} {'per round (min-max)':>22s}")
    rows = [(st, times[1][st], times[2].get(st, [])) for st in times[1]] + [("all stages", walls[1], walls[2])]
    for st, one, two in rows:
        if not two:
            continue
        m1, m2 = statistics.median(one), statistics.median(two)
        ratio = m1 / m2 if m2 > 0 else float("nan")
        rounds = [x / y for x, y in zip(one, two) if y > 0]
        per = f"{statistics.median(rounds):.2f}x ({min(rounds):.2f}-{max(rounds):.2f})" if rounds else "-"
        print(f"{st:14s} {m1:9.3f} ({min(one):.3f}-{max(one):.3f}) {m2:9.3f} ({min(two):.3f}-{max(two):.3f}) {ratio:8.2f}x {per:>22s}")


if __name__ == "__main__":
    main()
