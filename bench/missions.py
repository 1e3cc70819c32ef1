"""Missions in seconds and from several docks (issue 15), on the project's maps.

Time objective: on map B (range 3 m, 4 robots, 0.5 m/s, 5 s per stop), for each placement seed
the same guards are routed twice, minimising the longest route (metres, the paper's objective)
and the longest mission time; both plans' longest mission times come from their real paths.

Several docks: map C with 4 robots at (10, 10), (70, 10), (10, 46), (70, 46); gridplan's routing
(16 seeds, warm) against OR-Tools' multi-depot model (each vehicle's start = end its dock,
global span cost on the distance dimension, guided local search) given the same wall time, on
the same geodesic matrix; longest route in metres.

    python bench/routing.py --missions            # both tables, about 5 minutes
"""
from __future__ import annotations

import time

import numpy as np

from gridplan.params import PlanParams
from gridplan.plan import place_guards, planning_grid, plan, prepare, route_guards
from mtsp import ortools_minmax

MAPS = "maps"
DOCKS_C = ((10.0, 10.0), (70.0, 10.0), (10.0, 46.0), (70.0, 46.0))


def time_vs_metres(seeds=range(5), speed_mps: float = 0.5, dwell_s: float = 5.0) -> list[dict]:
    """One row per placement seed: the longest mission (s) of the metre-optimal and of the
    time-optimal plan on the same guards."""
    rows = []
    for seed in seeds:
        base = PlanParams(range_m=3.0, robots=4, seed=seed)
        metres = plan(f"{MAPS}/B.yaml", base)
        timed = plan(f"{MAPS}/B.yaml", base.replace(speed_mps=speed_mps, dwell_s=dwell_s))
        assert np.array_equal(metres.guards_rc, timed.guards_rc)
        metre_plan_s = max(r.length_m / speed_mps + dwell_s * len(r.guards) for r in metres.robots)
        rows.append({"seed": seed, "guards": len(metres.guards_xy), "metre_plan_s": metre_plan_s,
                     "time_plan_s": timed.longest_s, "shorter": 1 - timed.longest_s / metre_plan_s,
                     "metre_plan_m": metres.longest_m, "time_plan_m": timed.longest_m,
                     "stops_metre": [len(r.guards) for r in metres.robots],
                     "stops_time": [len(r.guards) for r in timed.robots]})
    return rows


def docks_vs_ortools(seeds=range(5), long_s: float = 30.0) -> list[dict]:
    """One row per placement seed: gridplan's longest route from 4 docks and OR-Tools' in the
    same wall time (gridplan's routing, warm but for a new size bucket's compilation) and in
    ``long_s`` seconds."""
    rows = []
    for seed in seeds:
        params = PlanParams(range_m=3.0, robots=4, seed=seed, start_xy=DOCKS_C)
        grid, ws = prepare(f"{MAPS}/C.yaml", params)
        placed = place_guards(ws, params, seed, planning_grid(ws, params))
        seeds_r = tuple(range(seed, seed + params.routings))
        if not rows:
            route_guards(placed, params.robots, seeds_r, params)      # compile
        t0 = time.perf_counter()
        result = route_guards(placed, params.robots, seeds_r, params)
        wall = time.perf_counter() - t0
        docks = [placed.robot_dock[r] for r in range(params.robots)]
        ort, used = ortools_minmax(placed.lengths_m, params.robots, docks, wall)
        long_ort, long_used = ortools_minmax(placed.lengths_m, params.robots, docks, long_s)
        rows.append({"seed": seed, "guards": placed.placement.n_guards, "wall_s": wall,
                     "gridplan_m": result.longest, "ortools_m": ort, "ortools_robots": used,
                     "ortools_long_m": long_ort, "ortools_long_robots": long_used,
                     "lower_bound_m": result.lower_bound})
    return rows


def main() -> None:
    print("time objective, map B, range 3 m, 4 robots, 0.5 m/s, 5 s per stop")
    print("| seed | guards | metre plan: longest mission s (m) | time plan: longest mission s (m) | shorter | stops (metre plan / time plan) |")
    print("|---|---|---|---|---|---|")
    for r in time_vs_metres():
        print(f"| {r['seed']} | {r['guards']} | {r['metre_plan_s']:.1f} ({r['metre_plan_m']:.1f}) | "
              f"{r['time_plan_s']:.1f} ({r['time_plan_m']:.1f}) | {r['shorter']:.1%} | "
              f"{r['stops_metre']} / {r['stops_time']} |")
    print("\nseveral docks, map C, range 3 m, 4 robots at " + ", ".join(f"({x:g}, {y:g})" for x, y in DOCKS_C))
    print("| seed | guards | gridplan wall s | gridplan longest m | OR-Tools same time: longest m (robots used) | "
          "OR-Tools 30 s | lower bound m | better at equal time |")
    print("|---|---|---|---|---|---|---|---|")
    wins = 0
    for r in docks_vs_ortools():
        better = r["gridplan_m"] < r["ortools_m"] - 1e-6
        wins += better
        print(f"| {r['seed']} | {r['guards']} | {r['wall_s']:.1f} | {r['gridplan_m']:.1f} | {r['ortools_m']:.1f} "
              f"({r['ortools_robots']}) | {r['ortools_long_m']:.1f} ({r['ortools_long_robots']}) | "
              f"{r['lower_bound_m']:.1f} | {'yes' if better else 'no'} |")
    print(f"gridplan better on {wins} of 5")


if __name__ == "__main__":
    main()
