"""Planner benchmark (issue 5): wall time of ``gridplan plan`` as a process, and of a second plan.

Case (the issue's): ``../shared/maps/ros/willow-full-0.05.pgm`` at 0.05 m/px, range 5 m,
4 robots, BP, 1 placement x 64 routing seeds. Measured in one run:

- ``process, cold cache``: ``gridplan plan ...`` in a fresh process with JAX's persistent
  compilation cache switched off (``GRIDPLAN_CACHE_DIR=off``): imports + every JIT compile +
  the plan + writing the outputs;
- ``process, warm cache``: the same command again with the project's compilation cache, after
  one run has filled it (a user's second command);
- ``second plan in-process``: ``gridplan.plan`` twice in one Python process (placement seed
  ``s`` then ``s + 1``); the second one's wall time, nothing written.

Each process figure is the median of ``--repeats`` runs; targets are printed next to them as
ratios (measured / target). The per-stage split comes from ``Plan.timings_s``.

    python bench/plan.py                      # the issue's case
    python bench/plan.py --map maps/A.yaml --routings 16 --repeats 1
    python bench/plan.py --write              # also replace the Plan section of bench/RESULTS.md
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _results import Capture, add_write_flag  # bench/ helper; the script's folder is on sys.path

ROOT = Path(__file__).resolve().parents[1]
WILLOW = ROOT.parent / "shared" / "maps" / "ros" / "willow-full-0.05.pgm"
TARGET_PROCESS_S = 10.0
TARGET_SECOND_S = 3.0


def cli_args(a) -> list[str]:
    """The ``gridplan plan`` arguments of the case."""
    return [str(a.map), "--resolution", str(a.resolution), "--range", str(a.range), "--robots",
            str(a.robots), "--method", a.method, "--placements", "1", "--routings", str(a.routings),
            "--seed", str(a.seed), "--quiet"]


def time_process(a, cache_dir: str | None) -> float:
    """Wall seconds of one ``gridplan plan`` process (``cache_dir='off'``: no compile cache)."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["GRIDPLAN_CACHE_DIR"] = cache_dir
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "gridplan.cli", "plan", *cli_args(a), "--out", out]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"gridplan plan failed ({done.returncode}): {done.stderr.strip()}")
    return wall


IN_PROCESS = """
import json, sys, time
import gridplan
from gridplan.params import MapParams, PlanParams
a = json.loads(sys.argv[1])
params = PlanParams(range_m=a["range"], robots=a["robots"], method=a["method"], placements=1,
                    routings=a["routings"], seed=a["seed"], map=MapParams(resolution_m=a["resolution"]))
first_t0 = time.perf_counter()
first = gridplan.plan(a["map"], params)
first_s = time.perf_counter() - first_t0
second_t0 = time.perf_counter()
second = gridplan.plan(a["map"], params.replace(seed=a["seed"] + 1))
second_s = time.perf_counter() - second_t0
print(json.dumps({"first_s": first_s, "second_s": second_s, "guards": len(second.guards_rc),
                  "longest_m": second.longest_m, "stages": second.timings_s,
                  "first_stages": first.timings_s}))
"""


def time_in_process(a) -> dict:
    """First and second ``gridplan.plan`` in one fresh process (the compile cache as configured)."""
    case = {"map": str(a.map), "resolution": a.resolution, "range": a.range, "robots": a.robots,
            "method": a.method, "routings": a.routings, "seed": a.seed}
    done = subprocess.run([sys.executable, "-c", IN_PROCESS, json.dumps(case)], capture_output=True,
                          text=True)
    if done.returncode != 0:
        sys.exit(f"in-process plan failed: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=WILLOW)
    ap.add_argument("--resolution", type=float, default=0.05)
    ap.add_argument("--range", type=float, default=5.0)
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--method", default="bp")
    ap.add_argument("--routings", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    add_write_flag(ap)
    a = ap.parse_args(argv)
    out = Capture(a.write)

    cold = [time_process(a, "off") for _ in range(a.repeats)]
    time_process(a, None)                       # fill the persistent compilation cache
    warm = [time_process(a, None) for _ in range(a.repeats)]
    inproc = [time_in_process(a) for _ in range(a.repeats)]
    second = statistics.median(r["second_s"] for r in inproc)
    last = inproc[-1]

    print(f"case: {a.map.name} @ {a.resolution} m/px, range {a.range} m, {a.robots} robots, "
          f"{a.method}, 1 x {a.routings} seeds; {last['guards']} guards, longest {last['longest_m']:.1f} m")
    print(f"load average at end: {os.getloadavg()[0]:.1f}")
    print("| measurement | median s | runs | target s | median / target |")
    print("|---|---|---|---|---|")
    for name, runs, target in (("process, cold compile cache", cold, TARGET_PROCESS_S),
                               ("process, warm compile cache", warm, TARGET_PROCESS_S),
                               ("second plan in-process", [r["second_s"] for r in inproc], TARGET_SECOND_S)):
        med = statistics.median(runs)
        print(f"| {name} | {med:.2f} | {', '.join(f'{r:.1f}' for r in runs)} | {target:g} | {med / target:.2f} |")
    print(f"second plan in-process, stages: {json.dumps(last['stages'])}")
    print(f"first plan in-process, stages: {json.dumps(last['first_stages'])}")
    print(f"second / first plan in one process: {second / statistics.median(r['first_s'] for r in inproc):.2f}")
    out.done("Plan")


if __name__ == "__main__":
    main()
