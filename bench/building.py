"""Buildings (issue 27): the joint plan over floors against the best split of robots by floor,
and the time of three floors of map C's size against one, as processes.

    python bench/building.py              # the split comparison (two generated buildings)
    python bench/building.py --scale      # + three floors of C's size vs one, `gridplan plan` processes

The split: every integer split of the robots over the floors (each floor at least one) is
tried, each floor planned alone with its robots starting at the first lift (its guards the
joint plan's: the same placement seed), a floor's mission the floor's route plus the ride
there and back; the best split's longest mission is compared with the joint plan's.
"""
from __future__ import annotations

import argparse
import itertools
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gridplan.building import Building, building_of, robot_starts, save_building
from gridplan.building_plan import _prepare_floor, plan_building
from gridplan.mapgen import BuildingSpec, OfficeSpec, generate_building
from gridplan.params import PlanParams
from gridplan.plan import place_guards
from gridplan.routing import mission_costs, solve_minmax
from gridplan.routing.params import RoutingParams

FLOOR = OfficeSpec(width_m=40.0, height_m=20.0, layout="RCR", n_cross_corridors=0, resolution_m=0.1)
BUILDINGS = {
    # floor 0 small rooms (about twice the guards of the others), floors 1, 2 open halls
    "unbalanced": BuildingSpec(floor=FLOOR, floors=3, interiors=({"room_width_m": (1.8, 2.2)}, {"layout": "OCO"},
                                                                 {"layout": "OCO"})),
    "balanced": BuildingSpec(floor=FLOOR, floors=3),
}
PARAMS = PlanParams(range_m=4.0, robots=6, routings=8, speed_mps=0.5, dwell_s=5.0)


def floor_alone_s(b, params, k_floor: int, robots: int, cache: dict) -> float:
    """Floor ``k_floor`` planned alone for ``robots`` robots starting at the first lift there
    (seconds, dwell included), plus the ride from the start floor and back."""
    key = (k_floor, robots)
    if key not in cache:
        floor, placed = cache["placed"][k_floor]
        lift = b.connectors[0].name
        a = floor.labels.index(lift)
        dock = placed.robot_dock[a] if placed.robot_dock is not None else 0
        idx = np.r_[dock, np.arange(placed.n_docks, len(placed.points_xy))]
        costs = mission_costs(placed.lengths_m[np.ix_(idx, idx)], speed_mps=params.speed_mps,
                              dwell_s=params.dwell_s, docks=[0])
        routing = RoutingParams(som=params.som, local_search=params.local_search, route_first=params.route_first)
        res = solve_minmax(placed.points_xy[idx], depot=0, m=robots, seeds=params.routings, distances=costs,
                           params=routing)
        ride = 2 * b.ride_s(lift, b.starts[0][0], b.names[k_floor])
        cache[key] = float(res.longest) + ride
    return cache[key]


def compare(name: str, spec: BuildingSpec, params: PlanParams) -> dict:
    b = building_of(generate_building(spec, seed=1))
    t0 = time.perf_counter()
    joint = plan_building(b, params)
    joint_s = time.perf_counter() - t0
    starts = robot_starts(params, b)
    floors = [_prepare_floor(b, k, params, starts) for k in range(len(b.floors))]
    cache = {"placed": [(f, place_guards(f.workspace, f.params, params.seed, f.planning)) for f in floors]}
    n_f = len(floors)
    best = None
    for split in itertools.product(range(1, params.robots + 1), repeat=n_f):
        if sum(split) != params.robots:
            continue
        longest = max(floor_alone_s(b, params, k, m, cache) for k, m in enumerate(split))
        if best is None or longest < best[0]:
            best = (longest, split)
    guards = [len(f.guards_xy) for f in joint.floors]
    return {"building": name, "guards": guards, "joint_s": joint.longest_s, "split_s": best[0],
            "split": best[1], "gain": 1 - joint.longest_s / best[0], "plan_wall_s": joint_s,
            "certified": all(f.certificate["fraction"] == 1.0 for f in joint.floors)}


def scale(repeats: int) -> dict:
    """`gridplan plan` on one floor of map C's size (80 x 56 m at 0.05 m) and on three, as
    processes; medians of ``repeats`` runs each."""
    spec = BuildingSpec(floor=OfficeSpec(width_m=80.0, height_m=56.0, layout="RCRRCRRCR", n_cross_corridors=2),
                        floors=3)
    gen = generate_building(spec, seed=3)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        b = building_of(gen)
        three = save_building(b, tmp / "three.yaml")
        one = save_building(Building(b.floors[:1], (), b.starts, "one floor"), tmp / "one.yaml")
        out = {}
        for label, path in (("one", one), ("three", three)):
            walls = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "gridplan.cli", "plan", str(path), "--speed", "0.5",
                                "--robots", "6", "--out", str(tmp / label), "--quiet"], check=True)
                walls.append(time.perf_counter() - t0)
            out[label] = statistics.median(walls)
    out["ratio"] = out["three"] / out["one"]
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", action="store_true", help="also time three floors of C's size against one")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    for name, spec in BUILDINGS.items():
        r = compare(name, spec, PARAMS)
        print(f"{name:<11} guards {r['guards']}  joint {r['joint_s'] / 60:.2f} min  best split {r['split']} "
              f"{r['split_s'] / 60:.2f} min  joint shorter by {r['gain']:.1%}  certified {r['certified']}  "
              f"(plan {r['plan_wall_s']:.1f} s)")
    if args.scale:
        s = scale(args.repeats)
        print(f"scale       one floor of C's size {s['one']:.1f} s, three {s['three']:.1f} s: {s['ratio']:.2f}x "
              f"(processes, medians of {args.repeats})")


if __name__ == "__main__":
    main()
