#!/usr/bin/env python3
"""Two photonlab binaries side by side: alternating whole-process runs of the same command.

    python3 scripts/ab/run.py BIN_A BIN_B ROUNDS -- run experiments/vs_seed.ron --task 3 --quiet --no-trace

Each round runs A then B (B then A on odd rounds, so neither always runs first), each as
its own process with its own `--out` directory, and reads the run's report.json. Prints
each binary's median wall time and per-stage medians, and the median of the per-round
ratios B/A. A shared machine's speed drifts by more than most changes (docs/performance.md),
so the per-round ratio is the figure to read, not either median. Build the two binaries
first, e.g. `cargo build --release && cp target/release/photonlab /tmp/photonlab.a`.
"""
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def report_of(d):
    for root, _, files in os.walk(d):
        if "report.json" in files:
            return json.load(open(os.path.join(root, "report.json")))
    sys.exit(f"no report.json under {d}")


def main():
    if len(sys.argv) < 5 or sys.argv[4] != "--":
        sys.exit(__doc__)
    a, b, rounds, args = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[5:]
    bins = [a, b]
    wall = [[], []]
    stages = [[], []]
    for i in range(rounds):
        for k in (0, 1) if i % 2 == 0 else (1, 0):
            d = tempfile.mkdtemp(prefix="ab-")
            t = time.perf_counter()
            subprocess.run([bins[k]] + args + ["--out", d, "--name", "x"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            wall[k].append(time.perf_counter() - t)
            stages[k].append({s["stage"]: s["seconds"] for s in report_of(d)["stages"]})
            shutil.rmtree(d)
    for k, label in ((0, "A"), (1, "B")):
        med = {n: statistics.median(s[n] for s in stages[k]) for n in stages[k][0]}
        print(f"{label} {bins[k]}: wall median {statistics.median(wall[k]):.4f} s (min {min(wall[k]):.4f}); "
              + " ".join(f"{n}={v:.4f}" for n, v in med.items()))
    ratios = [y / x for x, y in zip(wall[0], wall[1])]
    print(f"B/A, median of {rounds} per-round ratios: {statistics.median(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f})")


if __name__ == "__main__":
    main()
