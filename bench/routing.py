"""Routing benchmark on point sets: batch scaling over seeds and random sets vs OR-Tools.

Batch scaling: wall time of ``solve_minmax`` (and of the SOM alone) for 1, 16, 64, 256 seeds on
a seeded random set of --n points (default 300, m = 4), warm (compile timed separately).
Random 200 / 400 point sets: improved best-of---seeds vs OR-Tools' MinMax model at the same
wall time, with the number of robots each actually uses. Map batch scaling: the same on a
real map's guards (``--map``, default ``office_a.png`` at 0.05 m, range 2.3 m: about 280
guards, m = 4) with geodesic distances (graph-mode SOM), plus the compilations that a second
placement seed (another guard count, same bucket) costs.

    python bench/routing.py                 # a few minutes
    python bench/routing.py --scaling 250 500 1000 2000 --peers    # issue 14's rows (long)
    python bench/routing.py --willow --peers                     # cleaned willow, 945 points
    python bench/routing.py --mils --time-limit 10               # MILS Set II, gap and wall per case
    python bench/routing.py --missions     # time objective vs metres; 4 docks vs OR-Tools
    python bench/routing.py --seed-counts 1 16 --sizes 200 --skip-random
    python bench/routing.py --only-map --seed-counts 1 16 64
"""
from __future__ import annotations

import argparse
import dataclasses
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


LKH_SCRIPT = r"""
import sys, json, numpy as np
from elkai import _elkai
d = np.load(sys.argv[1]); m = int(sys.argv[2]); t = float(sys.argv[3])
n = len(d)
w = np.rint(d * 1000).astype(np.int64)
problem = ("TYPE : TSP\nDIMENSION : %d\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\n"
           "EDGE_WEIGHT_SECTION\n" % n) + "\n".join(" ".join(map(str, row)) for row in w) + "\nEOF\n"
params = ("PROBLEM_FILE = :stdin:\nRUNS = 1\nSALESMEN = %d\nMTSP_OBJECTIVE = MINMAX\nDEPOT = 1\n"
          "TIME_LIMIT = %g\nSEED = 1\n" % (m, t))
tour = _elkai.solve_problem(params, problem)
print(json.dumps([int(i) - 1 for i in tour]))
"""


def lkh_minmax(dist: np.ndarray, m: int, time_s: float) -> tuple[float, float]:
    """LKH-3 (elkai's bundled LKH-3.0.8) in MINMAX mode, depot = point 0, ``TIME_LIMIT`` =
    ``time_s``, one run, in a subprocess (a second call in one process crashed);
    returns (longest, wall s). Bench-only: elkai is an optional extra (research licence)."""
    import json
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "d.npy")
        np.save(path, dist)
        t = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", LKH_SCRIPT, path, str(m), str(time_s)],
                             capture_output=True, text=True, timeout=time_s * 4 + 300)
        wall = time.perf_counter() - t
    if out.returncode != 0:
        return float("nan"), wall
    tour = json.loads(out.stdout.strip().splitlines()[-1])
    n = len(dist)
    nodes = [0 if i >= n else i for i in tour]           # depot copies are numbered above n
    k = nodes.index(0)
    nodes = nodes[k:] + nodes[:k] + [0]
    routes, cur = [], []
    for i in nodes[1:]:
        if i == 0:
            routes.append(cur)
            cur = []
        else:
            cur.append(i)
    lengths = [float(dist[[0, *r], [*r, 0]].sum()) for r in routes if r]
    return max(lengths), wall


def scaling(sizes, robots, seeds: int, peers: bool, params: RoutingParams) -> list[tuple]:
    """Issue 14's rows: uniform random points (``default_rng(n).uniform(0, 100, (n, 2))``,
    depot 0), warm ``solve_minmax`` with ``seeds`` seeds, its parts, and the peers at the same
    wall time."""
    print(f"\n### Scaling: uniform random points, {seeds} seeds (warm)\n")
    print("| n | m | wall s | paper (SOM + 2-opt) | SOM + moves best | route-first | final | "
          "total | kept | lower bound (kind) | gap | LKH-3 equal time | OR-Tools equal time |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for n, m in zip(sizes, robots):
        xy = np.random.default_rng(n).uniform(0, 100, (n, 2))
        solve_minmax(xy, m=m, seeds=seeds, params=params)    # compile this bucket and slice size
        t = time.perf_counter()
        res = solve_minmax(xy, m=m, seeds=seeds, params=params)
        wall = time.perf_counter() - t
        lkh = ort = ""
        if peers:
            d = euclidean(xy)
            v, w = lkh_minmax(d, m, wall)
            lkh = f"{v:.1f} ({w:.0f} s)"
            ort = f"{ortools_minmax(d, m, 0, wall)[0]:.1f}"
        gap = res.longest / res.lower_bound - 1
        print(f"| {n} | {m} | {wall:.1f} | {res.paper.longest:.1f} | {res.per_seed_longest.min():.1f} | "
              f"{res.route_first_longest:.1f} | {res.longest:.1f} | {res.lengths.sum():.1f} | "
              f"{res.constructor} | {res.lower_bound:.1f} ({res.lower_bound_kind}) | {100 * gap:.1f} % | "
              f"{lkh} | {ort} |", flush=True)
        rows.append((n, m, wall))
    same_m = [(n, w) for n, m, w in rows if m == robots[0]]
    if len(same_m) >= 2:
        ln, lw = np.log([r[0] for r in same_m]), np.log([r[1] for r in same_m])
        print(f"- growth exponent of wall time over n = {same_m[0][0]} -> {same_m[-1][0]} "
              f"(m = {robots[0]}): {np.polyfit(ln, lw, 1)[0]:.2f}")
    return rows


def willow(seeds: int, peers: bool, params: RoutingParams, m: int = 4) -> None:
    """``../shared/mtsp/willow_cleaned_945.json`` with the project's geodesic distances on the
    opened map, m = 4; xy = (col, row) x resolution."""
    import json

    from gridplan.cleanup import open_free
    from gridplan.geodesic import distance_matrix
    from gridplan.maps import load_map

    from mtsp import MTSP
    spec = json.loads((MTSP / "willow_cleaned_945.json").read_text())
    grid = load_map(MTSP / spec["map"], resolution_m=spec["resolution_m"])
    free = open_free(grid.free, spec["opening"]["kernel"][0])
    rc = np.array(spec["points_rc"])
    dist = distance_matrix(free, rc).lengths_px * spec["resolution_m"]
    xy = rc[:, ::-1] * spec["resolution_m"]
    solve_minmax(xy, m=m, seeds=seeds, distances=dist, params=params)   # compile (same slice size)
    t = time.perf_counter()
    res = solve_minmax(xy, m=m, seeds=seeds, distances=dist, params=params)
    wall = time.perf_counter() - t
    ref = spec["reference_longest_m"]
    print(f"\n### Cleaned willow, {len(xy)} points, m = {m}, geodesic, {seeds} seeds (warm)\n")
    print(f"- wall {wall:.1f} s; paper {res.paper.longest:.1f} m; SOM + moves best "
          f"{res.per_seed_longest.min():.1f} m; route-first {res.route_first_longest:.1f} m; final "
          f"{res.longest:.1f} m ({res.constructor}), total {res.lengths.sum():.1f} m; lower bound "
          f"{res.lower_bound:.1f} m ({res.lower_bound_kind}), gap {100 * (res.longest / res.lower_bound - 1):.1f} %")
    print(f"- references: LKH tour split optimally {ref['lkh_tour_split_optimally']} m, gridplan "
          f"f9f4787 {ref['gridplan_f9f4787_solve_minmax_64_seeds']} m, TSP / m {ref['tsp_length_over_m']} m")
    if peers:
        v, w = lkh_minmax(dist, m, wall)
        print(f"- LKH-3 MINMAX at equal time: {v:.1f} m ({w:.0f} s wall); OR-Tools at equal time: "
              f"{ortools_minmax(dist, m, 0, wall)[0]:.1f} m")


MILS_CASES = (("kroa200", 3), ("kroa200", 5), ("lin318", 3), ("lin318", 5), ("nrw1379", 3), ("nrw1379", 5))


def load_mils(name: str) -> np.ndarray:
    """``../shared/mtsp/mils/<name>.txt``: a header line, then ``id x y`` (city 1 the depot)."""
    from mtsp import MTSP
    rows = [line.split() for line in (MTSP / "mils" / f"{name}.txt").read_text().splitlines()[1:] if line.strip()]
    return np.array([[float(r[1]), float(r[2])] for r in rows])


def mils(seeds: int, params: RoutingParams, cases=MILS_CASES) -> list[float]:
    """Set II (``../shared/mtsp/mils/``, unrounded Euclidean) at ``params.time_limit_s``: gap
    to the best known and wall per case, warm (a first call with a 0.1 s limit compiles)."""
    import csv

    from mtsp import MTSP
    with open(MTSP / "mils" / "best_known.csv") as f:
        known = {(r["instance"], int(r["m"])): float(r["best_known_minmax"]) for r in csv.DictReader(f)}
    print(f"\n### MILS Set II, time_limit_s = {params.time_limit_s}, {seeds} SOM seeds (warm)\n")
    print("| instance | m | best known | gridplan | gap | wall s | stopped by | iterations | "
          "som / construct / search s |\n|---|---|---|---|---|---|---|---|---|")
    gaps = []
    for name, m in cases:
        xy = load_mils(name)
        solve_minmax(xy, m=m, seeds=seeds, params=dataclasses.replace(params, time_limit_s=0.1))
        t = time.perf_counter()
        res = solve_minmax(xy, m=m, seeds=seeds, params=params)
        wall = time.perf_counter() - t
        ref = known[(name, m)]
        gaps.append(100 * (res.longest / ref - 1))
        ts = res.timings_s
        print(f"| {name} | {m} | {ref:g} | {res.longest:.1f} | {gaps[-1]:+.2f} % | {wall:.2f} | {res.stopped_by} | "
              f"{res.search_iterations} | {ts.get('som', 0):.2f} / {ts.get('construct', 0):.2f} / "
              f"{ts.get('search', 0):.2f} |", flush=True)
    print(f"- mean gap {np.mean(gaps):+.2f} %, largest {np.max(gaps):+.2f} %")
    return gaps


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
    ap.add_argument("--scaling", nargs="+", type=int, default=None,
                    help="issue 14's uniform random rows for these n (then only these)")
    ap.add_argument("--scaling-m", nargs="+", type=int, default=None,
                    help="robots per --scaling row (default 4 each, plus 2000 x 8 when 2000 is asked)")
    ap.add_argument("--seeds", type=int, default=None, help="SOM seeds (default 64; 1 with --mils)")
    ap.add_argument("--time-limit", dest="time_limit_s", type=float, default=10.0,
                    help="RoutingParams.time_limit_s (default 10; 0: none)")
    ap.add_argument("--mils", action="store_true", help="MILS Set II (kroa200, lin318, nrw1379; m = 3, 5)")
    ap.add_argument("--peers", action="store_true", help="LKH-3 (elkai) and OR-Tools at equal time")
    ap.add_argument("--willow", action="store_true", help="the cleaned willow instance only")
    ap.add_argument("--missions", action="store_true",
                    help="time objective vs metres on map B; 4 docks on map C vs OR-Tools (bench/missions.py)")
    args = ap.parse_args(argv)
    if args.missions:
        import missions

        print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, "
              f"load average {os.getloadavg()[0]:.1f}")
        missions.main()
        return
    routing = RoutingParams(som=som_params(args.gain0), time_limit_s=args.time_limit_s or None)
    if args.mils:
        print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, "
              f"load average {os.getloadavg()[0]:.1f}")
        mils(args.seeds or 1, routing)
        return
    args.seeds = args.seeds or 64
    if args.scaling or args.willow:
        print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, "
              f"load average {os.getloadavg()[0]:.1f}")
        if args.scaling:
            sizes, ms = list(args.scaling), args.scaling_m or [4] * len(args.scaling)
            if args.scaling_m is None and 2000 in sizes:
                sizes, ms = sizes + [2000], ms + [8]
            scaling(sizes, ms, args.seeds, args.peers, routing)
        if args.willow:
            willow(args.seeds, args.peers, routing)
        return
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
