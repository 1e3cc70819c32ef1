"""Re-planning when a robot stops (issue 26): maps B and C, 4 robots, range 3 m.

Scenario: every robot has done a third of its stops (rounded down) when robot 1 stops
(``available: false``); the others re-plan from their last done stop to their docks. Per map:

- the independent check: ``gridplan.certify`` on the done and the re-planned guards gives the
  plan's own certified fraction, and every needed guard is on exactly one route;
- the longest remaining route (m): ``gridplan replan`` (its defaults: insertion, no SOM, 100
  ruin-and-recreate kicks) against a generous reference over the same guards and starts: the
  better of gridplan with ``--reference-seeds`` seeds and ``--reference-kicks`` kicks and
  OR-Tools' open-route model (each vehicle its own start and end, global span cost on the
  distance dimension, guided local search for ``--ortools-s``);
- the naive fix: robot 1's remaining stops appended, in their order, to the route of the robot
  standing nearest to it (geodesic), every other robot finishing its own route;
- the wall time of ``gridplan replan`` as a process, warm (median of the runs after the first).

    python bench/replan.py                          # both maps, about 8 minutes on 2 busy cores
    python bench/replan.py --maps C --plans /tmp/plans --process-runs 0
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from gridplan.certify import certify
from gridplan.geodesic import distance_matrix
from gridplan.params import PlanParams
from gridplan.plan import plan as make_plan
from gridplan.replan import open_problem, replan
from gridplan.result import Plan
from gridplan.routing.open_routes import open_cost
from mtsp import ortools_minmax  # bench/ helper; the script's folder is on sys.path

ROOT = Path(__file__).resolve().parents[1]
FAILED = 0          # robot 1 stops


def plan_dir(plans: Path, name: str) -> Path:
    """The map's 4-robot plan, made once and kept in ``plans``."""
    out = plans / name
    if not (out / "plan.json").exists():
        make_plan(ROOT / "maps" / f"{name}.yaml", PlanParams(range_m=3.0, robots=4)).save(out)
    return out


def scenario(plan: Plan) -> dict:
    """A third of each robot's stops done; robot 1 unavailable."""
    rows = [{"robot": k + 1, "done": len(r.guards) // 3} for k, r in enumerate(plan.robots)]
    rows[FAILED]["available"] = False
    return {"robots": rows}


def check_coverage(plan: Plan, replanned: Plan, problem) -> tuple[float, bool]:
    """(fraction certified again, every needed guard on exactly one route)."""
    ws = problem.workspace
    guards = replanned.replan["done"] + replanned.replan["remaining"]
    cert = certify(ws.sight_free, ws.targets, plan.guards_rc[guards], plan.certificate["range_px"])
    fraction = cert.n_seen / plan.certificate["observable_cells"]
    routed = sorted(g for r in replanned.robots for g in r.guards)
    return fraction, routed == sorted(problem.keep)


def naive_longest(plan: Plan, progress: dict, problem) -> float:
    """The naive fix's longest remaining route, in the problem's cost unit."""
    n = len(problem.available)
    point = {g: 2 * n + j for j, g in enumerate(problem.keep)}
    done = {k: row["done"] for k, row in ((r["robot"] - 1, r) for r in progress["robots"])}
    rest = {k: [point[g] for g in plan.robots[k].guards[done[k]:] if g in point] for k in range(len(plan.robots))}
    here = plan.guards_rc[plan.robots[FAILED].guards[done[FAILED] - 1]]
    geo = distance_matrix(problem.workspace.cspace, np.vstack([here, np.array(problem.starts_rc)]))
    neighbour = int(np.argmin(geo.lengths_px[0, 1:]))
    routes = [rest[k] + (rest[FAILED] if a == neighbour else []) for a, k in enumerate(problem.available)]
    return max(open_cost(r, problem.costs, a, n + a) for a, r in enumerate(routes))


def ortools_open(problem, time_s: float) -> float:
    """OR-Tools' MinMax open routes (start and end per vehicle) on the problem's costs."""
    n = len(problem.available)
    return ortools_minmax(problem.costs, n, list(range(n)), time_s, ends=range(n, 2 * n))[0]


def process_seconds(folder: Path, progress: Path, runs: int) -> float | None:
    """Median wall time of ``gridplan replan`` as a process, the first run (cold) left out."""
    times = []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(runs + 1):
            t0 = time.perf_counter()
            subprocess.run([str(Path(sys.executable).with_name("gridplan")), "replan", str(folder), "--progress",
                            str(progress), "--out", out, "--quiet"], check=True)
            times.append(time.perf_counter() - t0)
    return statistics.median(times[1:]) if runs else None


def bench_map(name: str, plans: Path, reference_seeds: int, reference_kicks: int, ortools_s: float,
              runs: int) -> dict:
    folder = plan_dir(plans, name)
    plan = Plan.load(folder)
    progress = scenario(plan)
    progress_path = plans / f"{name}-progress.yaml"
    progress_path.write_text(yaml.safe_dump(progress))
    t0 = time.perf_counter()
    replanned = replan(plan, progress)
    replan_s = time.perf_counter() - t0
    problem = open_problem(plan, progress)
    fraction, routed_once = check_coverage(plan, replanned, problem)
    generous = replan(plan, progress, routings=reference_seeds, kicks=reference_kicks)
    ortools = ortools_open(problem, ortools_s)
    reference = min(generous.longest_m, ortools)
    naive = naive_longest(plan, progress, problem)
    return {"map": name, "guards": len(plan.guards_xy), "done": len(replanned.replan["done"]),
            "to_visit": len(replanned.replan["remaining"]), "fraction": fraction,
            "plan_fraction": plan.coverage_fraction, "routed_once": routed_once,
            "replan_m": replanned.longest_m, "generous_m": generous.longest_m, "ortools_m": ortools,
            "over_reference": replanned.longest_m / reference - 1, "naive_m": naive,
            "shorter_than_naive": 1 - replanned.longest_m / naive, "in_process_s": replan_s,
            "process_s": process_seconds(folder, progress_path, runs)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", default="B,C")
    parser.add_argument("--plans", default=str(Path(tempfile.gettempdir()) / "gridplan-bench-replan"),
                        help="folder of the maps' plans (made once)")
    parser.add_argument("--reference-seeds", type=int, default=128)
    parser.add_argument("--reference-kicks", type=int, default=800)
    parser.add_argument("--ortools-s", type=float, default=60.0)
    parser.add_argument("--process-runs", type=int, default=2, help="warm process runs timed (0: none)")
    args = parser.parse_args()
    plans = Path(args.plans)
    plans.mkdir(parents=True, exist_ok=True)
    print("| map | guards | done | to visit | certified again (plan) | once | replan m | gridplan "
          f"{args.reference_seeds} seeds {args.reference_kicks} kicks m | OR-Tools {args.ortools_s:g} s m | over reference | naive m | "
          "shorter than naive | in process s | process s (warm) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.maps.split(","):
        r = bench_map(name, plans, args.reference_seeds, args.reference_kicks, args.ortools_s, args.process_runs)
        process = "-" if r["process_s"] is None else f"{r['process_s']:.2f}"
        print(f"| {r['map']} | {r['guards']} | {r['done']} | {r['to_visit']} | {r['fraction']:.4f} "
              f"({r['plan_fraction']:.4f}) | {r['routed_once']} | {r['replan_m']:.1f} | {r['generous_m']:.1f} | "
              f"{r['ortools_m']:.1f} | {r['over_reference']:+.1%} | {r['naive_m']:.1f} | "
              f"{r['shorter_than_naive']:.1%} | {r['in_process_s']:.2f} | {process} |", flush=True)


if __name__ == "__main__":
    main()
