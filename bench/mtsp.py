"""mTSPLib MinMax benchmark: SOM + 2-opt ("paper"), + MinMax moves, and the final routes vs OR-Tools.

For eil51, berlin52, eil76, rat99 (depot = node 1, exact Euclidean distances) at m = 2, 3, 5, 7:
the longest route at best of 1, 16, 64, 256 seeds (read from one 256-seed run: seed k's result
does not depend on the batch), the wall time of a warm best-of-64 run (median of --repeats),
the gap to the best known value, and OR-Tools' MinMax model (global span cost, guided local
search) at the same wall time and at --ortools-long-s, in the same run.

    python bench/mtsp.py                      # default: a few minutes
    python bench/mtsp.py --full               # OR-Tools at 30 s, 3 timing repeats
"""
from __future__ import annotations

import argparse
import csv
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from gridplan.routing import RoutingParams, SOMParams, solve_minmax

MTSP = Path(__file__).resolve().parents[2] / "shared" / "mtsp"
INSTANCES = ("eil51", "berlin52", "eil76", "rat99")
ROBOTS = (2, 3, 5, 7)
SEED_COUNTS = (1, 16, 64, 256)


def load_tsplib(path: Path) -> np.ndarray:
    """EUC_2D node coordinates of a TSPLIB file, in node order (node 1 first)."""
    xy, in_coords = [], False
    for line in path.read_text().splitlines():
        line = line.strip()
        if line.startswith("NODE_COORD_SECTION"):
            in_coords = True
        elif line.startswith("EOF"):
            break
        elif in_coords and line:
            xy.append([float(v) for v in line.split()[1:3]])
    return np.array(xy)


def best_known(path: Path = MTSP / "best_known_minmax.csv") -> dict[tuple[str, int], float]:
    with open(path) as f:
        return {(r["instance"], int(r["m"])): float(r["best_known_minmax"]) for r in csv.DictReader(f)}


def euclidean(xy: np.ndarray) -> np.ndarray:
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def ortools_minmax(dist: np.ndarray, m: int, depot, time_s: float, ends=None) -> tuple[float, int]:
    """OR-Tools MinMax routing (span cost on a distance dimension, GLS); (longest, robots used).
    ``depot``: one node, or one start (= end) node per vehicle (OR-Tools' multi-depot model);
    ``ends``: one end node per vehicle for open routes (None: each ends at its start)."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    scaled = np.rint(dist * 1000).astype(np.int64)
    docks = [int(depot)] * m if np.ndim(depot) == 0 else [int(d) for d in depot]
    ends = docks if ends is None else [int(e) for e in ends]
    manager = pywrapcp.RoutingIndexManager(len(dist), m, docks, ends)
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitCallback(
        lambda i, j: int(scaled[manager.IndexToNode(i), manager.IndexToNode(j)]))
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    routing.AddDimension(cb, 0, int(scaled.sum()), True, "Distance")
    routing.GetDimensionOrDie("Distance").SetGlobalSpanCostCoefficient(100)
    search = pywrapcp.DefaultRoutingSearchParameters()
    search.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    search.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    search.time_limit.FromMilliseconds(max(1, int(time_s * 1000)))
    solution = routing.SolveWithParameters(search)
    lengths = []
    for v in range(m):
        i, tour = routing.Start(v), []
        while not routing.IsEnd(i):
            tour.append(manager.IndexToNode(i))
            i = solution.Value(routing.NextVar(i))
        tour.append(ends[v])
        lengths.append(float(dist[tour[:-1], tour[1:]].sum()))
    return max(lengths), sum(1 for x in lengths if x > 0)


def timed(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, statistics.median(times)


def run(instances, robots, repeats: int, long_s: float, params: RoutingParams) -> list[dict]:
    known = best_known()
    rows = []
    for name in instances:
        xy = load_tsplib(MTSP / f"{name}.tsp")
        dist = euclidean(xy)
        for m in robots:
            t = time.perf_counter()
            solve_minmax(xy, m=m, seeds=64, params=params)             # compile
            compile_s = time.perf_counter() - t
            res64, wall64 = timed(lambda: solve_minmax(xy, m=m, seeds=64, params=params), repeats)
            res256, wall256 = timed(lambda: solve_minmax(xy, m=m, seeds=256, params=params), 1)
            row = dict(instance=name, m=m, best_known=known.get((name, m)), wall64_s=wall64,
                       wall256_s=wall256, first_call64_s=compile_s, lower_bound=res64.lower_bound)
            for k in SEED_COUNTS:
                row[f"paper{k}"] = float(res256.paper.per_seed_longest[:k].min())
                row[f"improved{k}"] = float(res256.improved.per_seed_longest[:k].min())
            # the plan's routes: the better of the polished SOM best and the route-first routes
            row["final64"], row["kept"] = float(res64.longest), res64.constructor
            row["lower_bound_kind"] = res64.lower_bound_kind
            row["ortools_eq"], row["ortools_eq_used"] = ortools_minmax(dist, m, 0, wall64)
            row["ortools_long"], row["ortools_long_used"] = ortools_minmax(dist, m, 0, long_s)
            rows.append(row)
            print(format_row(row), flush=True)
    return rows


def gap(value, ref):
    return "" if ref is None else f"{100 * (value / ref - 1):+.2f}%"


HEADER = ("| instance | m | best known | paper best of 1/16/64/256 | SOM + moves best of 1/16/64/256 "
          "| final (64 seeds) | final gap | kept | lower bound | warm 64 seeds s | OR-Tools equal time | "
          "OR-Tools long | final <= OR-Tools equal |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def format_row(r) -> str:
    paper = " / ".join(f"{r[f'paper{k}']:.1f}" for k in SEED_COUNTS)
    improved = " / ".join(f"{r[f'improved{k}']:.1f}" for k in SEED_COUNTS)
    bk = "" if r["best_known"] is None else f"{r['best_known']:.1f}"
    better = "yes" if r["final64"] <= r["ortools_eq"] + 1e-6 else "no"
    return (f"| {r['instance']} | {r['m']} | {bk} | {paper} | {improved} | {r['final64']:.1f} | "
            f"{gap(r['final64'], r['best_known'])} | {r['kept']} | {r['lower_bound']:.1f} "
            f"({r['lower_bound_kind']}) | {r['wall64_s']:.2f} | "
            f"{r['ortools_eq']:.1f} ({r['ortools_eq_used']} used) | "
            f"{r['ortools_long']:.1f} ({r['ortools_long_used']} used) | {better} |")


def summary(rows, long_s) -> str:
    gaps = [100 * (r["final64"] / r["best_known"] - 1) for r in rows
            if r["best_known"] is not None and r["instance"] in ("eil51", "berlin52")]
    seed_gaps = [100 * (r["improved64"] / r["best_known"] - 1) for r in rows
                 if r["best_known"] is not None and r["instance"] in ("eil51", "berlin52")]
    wins = sum(r["final64"] <= r["ortools_eq"] + 1e-6 for r in rows)
    wins_long = sum(r["final64"] <= r["ortools_long"] + 1e-6 for r in rows)
    bound_ok = all(r["lower_bound"] <= r["best_known"] + 1e-4 for r in rows if r["best_known"] is not None)
    lines = [f"- final (64 seeds) vs OR-Tools at equal wall time: not worse on {wins} of {len(rows)}",
             f"- final (64 seeds) vs OR-Tools at {long_s:g} s: not worse on {wins_long} of {len(rows)}",
             f"- lower bound <= best known on every pair that has one: {bound_ok}",
             f"- warm best-of-64 wall time: median {statistics.median(r['wall64_s'] for r in rows):.2f} s, "
             f"max {max(r['wall64_s'] for r in rows):.2f} s (first call incl. compile: max "
             f"{max(r['first_call64_s'] for r in rows):.2f} s)"]
    if gaps:
        lines.insert(0, f"- final (64 seeds) gap to best known, mean over eil51/berlin52: "
                        f"{statistics.mean(gaps):+.2f}% ({len(gaps)} pairs); SOM + moves best of 64 "
                        f"alone {statistics.mean(seed_gaps):+.2f}%")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", nargs="+", default=list(INSTANCES))
    ap.add_argument("--m", nargs="+", type=int, default=list(ROBOTS))
    ap.add_argument("--repeats", type=int, default=1, help="timing repeats of the 64-seed run")
    ap.add_argument("--ortools-long-s", type=float, default=5.0)
    ap.add_argument("--full", action="store_true", help="OR-Tools long runs at 30 s, 3 repeats")
    ap.add_argument("--gain0", default=None, help="SOM initial gain: a number, or 'somhom' for "
                    "12.41 n + 0.06 (default: SOMParams' default)")
    args = ap.parse_args(argv)
    gain0 = SOMParams().gain0 if args.gain0 is None else (
        None if args.gain0 == "somhom" else float(args.gain0))
    params = RoutingParams(som=SOMParams(gain0=gain0))
    long_s = 30.0 if args.full else args.ortools_long_s
    repeats = max(args.repeats, 3) if args.full else args.repeats
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
          f"{__import__('os').cpu_count()} CPUs; repeats {repeats}; OR-Tools long {long_s:g} s; "
          f"SOM gain0 {gain0}")
    print(HEADER, flush=True)
    rows = run(args.instances, args.m, repeats, long_s, params)
    print(summary(rows, long_s))


if __name__ == "__main__":
    main()
