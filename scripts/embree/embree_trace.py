"""Trace the BVH bench's rays with Embree (embreex, Embree 4 bindings), one thread.

Called by scripts/embree/run.py with the directory `BVH_DUMP` wrote (torus.f32: 9 f32 per
triangle; coherent.f32 / incoherent.f32: origin + direction, 6 f32 per ray). Prints one
line per ray set: `NAME HITS RAYS M_RAYS_PER_S_WALL M_RAYS_PER_CPU_S` (medians of ROUNDS).
embreex's `run` loops over the rays in C, calling `rtcIntersect1` for each on the calling
thread, so this is Embree's single-ray closest hit on one core (the scene build, on
Embree's own threads, is not timed).
"""
import sys
import time

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

ROUNDS = 7


def main(d: str) -> None:
    tris = np.fromfile(f"{d}/torus.f32", dtype="<f4").reshape(-1, 3, 3)
    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene, tris)
    for name in ["coherent", "incoherent"]:
        r = np.fromfile(f"{d}/{name}.f32", dtype="<f4").reshape(-1, 6)
        o, di = np.ascontiguousarray(r[:, :3]), np.ascontiguousarray(r[:, 3:])
        ids = scene.run(o, di)  # the first call commits (builds) the scene
        wall, cpu = [], []
        for _ in range(ROUNDS):
            t, c = time.perf_counter(), time.process_time()
            reps = 0
            while reps < 1 or time.perf_counter() - t < 0.25:
                ids = scene.run(o, di)
                reps += 1
            wall.append(reps * len(o) / (time.perf_counter() - t) / 1e6)
            cpu.append(reps * len(o) / max(time.process_time() - c, 1e-9) / 1e6)
        print(name, int((ids >= 0).sum()), len(o), sorted(wall)[ROUNDS // 2], sorted(cpu)[ROUNDS // 2], flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
