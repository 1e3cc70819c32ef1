"""Routing benchmark on point sets: batch scaling over seeds and random sets vs OR-Tools.

Batch scaling: wall time of ``solve_minmax`` (and of the SOM alone) for 1, 16, 64, 256 seeds on
a seeded random set of --n points (default 300, m = 4), warm (compile timed separately).
Random 200 / 400 point sets: improved best-of---seeds vs OR-Tools' MinMax model at the same
wall time, with the number of robots each actually uses. Map batch scaling: the same on a
real map's guards (``--map``, default ``office_a.png`` at 0.05 m, range 2.3 m: about 280
guards, m = 4) with geodesic distances (graph-mode SOM), plus the compilations that a second
placement seed (another guard count, same bucket) costs.

    python bench/routing.py                 # a few minutes
    python bench/routing.py --seed-counts 1 16 --sizes 200 --skip-random
    python bench/routing.py --only-map --seed-counts 1 16 64
"""
from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from gridplan.routing import RoutingParams, SOMParams, solve_minmax
from gridplan.routing.som_batch import bucket_size, som_batch, som_routes
from mtsp import euclidean, ortools_minmax


def _wall(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


HEADER = ("| seeds | SOM s | x one seed (SOM) | solve_minmax s | x one seed (solve) | first call s |\n"
          "|---|---|---|---|---|---|")


def _row(s, som_s, total, first, one):
    return (f"| {s} | {som_s:.2f} | {som_s / one[0]:.1f} | {total:.2f} | {total / one[1]:.1f} | "
            f"{first:.2f} |")


def batch_scaling(n: int, m: int, seed_counts, params: RoutingParams, repeats: int) -> None:
    xy = np.random.default_rng(0).random((n, 2)) * 100
    print(f"\n### Batch scaling: {n} random points, m = {m}\n")
    print(HEADER)
    one = None
    for s in seed_counts:
        first = _wall(lambda: solve_minmax(xy, m=m, seeds=s, params=params))
        reps = repeats if s <= 16 else 1
        som_s = _median_wall(lambda: som_routes(xy, None, depot=0, m=m, seeds=range(s),
                                                params=params.som), reps)
        total = _median_wall(lambda: solve_minmax(xy, m=m, seeds=s, params=params), reps)
        one = one or (som_s, total)
        print(_row(s, som_s, total, first, one), flush=True)


def _median_wall(fn, repeats: int) -> float:
    return float(np.median([_wall(fn) for _ in range(repeats)]))


def map_scaling(map_path: str, resolution_m: float, range_m: float, m: int, seed_counts,
                repeats: int, routing: RoutingParams) -> None:
    from gridplan.params import MapParams, PlanParams
    from gridplan.plan import place_guards, prepare

    params = PlanParams(range_m=range_m, robots=m, map=MapParams(resolution_m=resolution_m))
    _, ws = prepare(map_path, params)
    placed = [place_guards(ws, params, seed) for seed in (0, 1)]
    xy, dist = placed[0].points_xy, placed[0].lengths_m
    n = len(xy) - 1
    print(f"\n### Batch scaling on a map: {map_path} ({resolution_m} m/px), range {range_m} m, "
          f"{n} guards (bucket {bucket_size(n)}), m = {m}, geodesic distances\n")
    print(HEADER)
    one = None
    for s in seed_counts:
        first = _wall(lambda: solve_minmax(xy, m=m, seeds=s, distances=dist, params=routing))
        reps = repeats if s <= 16 else 1
        som_s = _median_wall(lambda: som_routes(xy, dist, depot=0, m=m, seeds=range(s),
                                                params=routing.som), reps)
        total = _median_wall(lambda: solve_minmax(xy, m=m, seeds=s, distances=dist,
                                                  params=routing), reps)
        one = one or (som_s, total)
        print(_row(s, som_s, total, first, one), flush=True)
    xy1, dist1 = placed[1].points_xy, placed[1].lengths_m
    before = som_batch._cache_size()
    wall = _wall(lambda: solve_minmax(xy1, m=m, seeds=seed_counts[-1], distances=dist1,
                                      params=routing))
    print(f"- placement seed 1: {len(xy1) - 1} guards (bucket {bucket_size(len(xy1) - 1)}), "
          f"{som_batch._cache_size() - before} new SOM compilation(s), {wall:.2f} s for "
          f"{seed_counts[-1]} seeds")


def som_params(gain0: str | None) -> SOMParams:
    """``--gain0``: None -> the default, 'somhom' -> Somhom's rule, else a number."""
    if gain0 is None:
        return SOMParams()
    return SOMParams(gain0=None if gain0 == "somhom" else float(gain0))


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
    ap.add_argument("--map", default="/work/shared/maps/ipa/office_a.png")
    ap.add_argument("--resolution", type=float, default=0.05)
    ap.add_argument("--range", type=float, default=2.3)
    ap.add_argument("--repeats", type=int, default=3, help="median of this many (<= 16 seeds)")
    ap.add_argument("--only-map", action="store_true")
    ap.add_argument("--skip-random", action="store_true")
    ap.add_argument("--gain0", default=None, help="SOM initial gain: a number, or 'somhom' for "
                    "12.41 n + 0.06 (default: SOMParams' default)")
    args = ap.parse_args(argv)
    routing = RoutingParams(som=som_params(args.gain0))
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f}; SOM gain0 {routing.som.gain0}")
    if not args.only_map:
        batch_scaling(args.n, args.m, args.seed_counts, routing, args.repeats)
    map_scaling(args.map, args.resolution, args.range, args.m, args.seed_counts, args.repeats,
                routing)
    if not (args.only_map or args.skip_random):
        random_vs_ortools(args.sizes, args.random_m, args.random_seeds)


if __name__ == "__main__":
    main()
