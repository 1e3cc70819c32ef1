"""Routing benchmark on point sets: batch scaling over seeds and random sets vs OR-Tools.

Batch scaling: wall time of ``solve_minmax`` (and of the SOM alone) for 1, 16, 64, 256 seeds on
a seeded random set of --n points (default 300, m = 4), warm (compile timed separately).
Random 200 / 400 point sets: improved best-of---seeds vs OR-Tools' MinMax model at the same
wall time, with the number of robots each actually uses. (The real-map part is added with
the geodesic distances.)

    python bench/routing.py                 # a few minutes
    python bench/routing.py --seed-counts 1 16 --sizes 200
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from gridplan.routing import solve_minmax
from gridplan.routing.som_batch import som_routes
from mtsp import euclidean, ortools_minmax


def _wall(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def batch_scaling(n: int, m: int, seed_counts) -> None:
    xy = np.random.default_rng(0).random((n, 2)) * 100
    print(f"\n### Batch scaling: {n} random points, m = {m}\n")
    print("| seeds | SOM s | solve_minmax s | x one seed (solve) | first call s |\n|---|---|---|---|---|")
    one = None
    for s in seed_counts:
        first = _wall(lambda: solve_minmax(xy, m=m, seeds=s))
        som_s = _wall(lambda: som_routes(xy, None, depot=0, m=m, seeds=range(s)))
        total = _wall(lambda: solve_minmax(xy, m=m, seeds=s))
        one = one or total
        print(f"| {s} | {som_s:.2f} | {total:.2f} | {total / one:.1f} | {first:.2f} |", flush=True)


def random_vs_ortools(sizes, m: int, seeds: int) -> None:
    print(f"\n### Random point sets vs OR-Tools (m = {m}, improved best of {seeds}, equal wall time)\n")
    print("| n | improved | robots used | wall s | OR-Tools equal time | robots used |\n"
          "|---|---|---|---|---|---|")
    for n in sizes:
        xy = np.random.default_rng(n).random((n, 2)) * 100
        solve_minmax(xy, m=m, seeds=seeds)                          # compile
        t = time.perf_counter()
        res = solve_minmax(xy, m=m, seeds=seeds)
        wall = time.perf_counter() - t
        ort, used = ortools_minmax(euclidean(xy), m, 0, wall)
        print(f"| {n} | {res.longest:.1f} | {m - res.idle_robots} | {wall:.2f} | {ort:.1f} | {used} |",
              flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--m", type=int, default=4)
    ap.add_argument("--seed-counts", nargs="+", type=int, default=[1, 16, 64, 256])
    ap.add_argument("--sizes", nargs="+", type=int, default=[200, 400])
    ap.add_argument("--random-m", type=int, default=8)
    ap.add_argument("--random-seeds", type=int, default=16)
    args = ap.parse_args(argv)
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs")
    batch_scaling(args.n, args.m, args.seed_counts)
    random_vs_ortools(args.sizes, args.random_m, args.random_seeds)


if __name__ == "__main__":
    main()
