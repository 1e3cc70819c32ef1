"""Planner benchmark (issues 5 and 18): where the wall time of a ``gridplan plan`` process goes.

Per case, ``gridplan plan ... --quiet`` runs as a fresh process (through ``gridplan.cli.main``,
with stamps around the planner and the outputs), split into:

- ``start-up``: from launching the process to ``gridplan.cli`` and the planner imported
  (interpreter, imports: JAX among them);
- ``compile``: the plan's ``timings_s["compile_s"]`` (JAX tracing, lowering, compiling or
  reading the persistent cache; ``jax.monitoring`` events, inside the stages);
- ``plan``: reading the arguments and the map and planning, less ``compile``;
- ``outputs``: rendering and writing every file (``plan.png`` and ``plan.svg`` among them);
- ``exit``: the rest (the command's last steps, its forked child ending; the harness's parent,
  which imported the planner to stamp it, leaves by ``os._exit`` as the script's light parent would).

``cold``: a fresh, empty compile cache folder (``GRIDPLAN_CACHE_DIR``; a user's first run;
numba's own cache stays warm); ``warm``: the same folder again. ``api``: a process running
``gridplan.plan(...)`` then ``Plan.save`` with the warm cache (the library user's second run).
``first`` (``--first``): numba's kernel cache empty too (a fresh ``NUMBA_CACHE_DIR``; the first run
after an install: numba compiles every kernel, in ``plan``, not ``compile``).
Each figure is the median of ``--repeats`` runs; the targets of issue 18 are printed beside them.
``--second`` also times a second ``gridplan.plan`` in one process (issue 5).

    python bench/plan.py                              # map A
    python bench/plan.py --cases A houseexpo --repeats 3 --write
    python bench/plan.py --cases houseexpo --first
    python bench/plan.py --large --repeats 1          # issue 25: office200, willow, houseexpo, Plan.save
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
SHARED = ROOT.parent / "shared" / "maps"
CASES = {  # name: (map, resolution, range, robots, routings, target s warm, cold)
    "A": (ROOT / "maps" / "A.yaml", None, 3.0, 3, 16, None, None),
    "houseexpo": (SHARED / "houseexpo" / "1eb932a28c3b80449c06b59a35fbf549.png", 0.01, 3.0, 4, 16, 25.0, 35.0),
    "willow": (SHARED / "ros" / "willow-full-0.05.pgm", 0.05, 5.0, 4, 64, 10.0, 10.0),
}

CLI_CHILD = """
import json, os, resource, sys, time
import gridplan.cli, gridplan.outputs, importlib
P = importlib.import_module("gridplan.plan")
stamps = {"imported": time.time()}
real_plan, real_render, real_write = P.plan, gridplan.outputs.render_files, gridplan.outputs.atomic_write
def plan(*a, **k):
    result = real_plan(*a, **k)
    stamps["planned"] = time.time()
    stamps["timings"] = result.timings_s
    stamps["guards"] = len(result.guards_rc)
    stamps["longest_m"] = max((r.length_m for r in result.robots), default=0.0)
    return result
def render(*a, **k):
    stamps["render"] = time.time()
    return real_render(*a, **k)
def write(*a, **k):  # the last file written is the end of the command's work
    real_write(*a, **k)
    stamps["done"] = time.time()
    stamps["rss_gib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2
    open(STAMPS, "w").write(json.dumps(stamps))
P.plan, gridplan.outputs.render_files, gridplan.outputs.atomic_write = plan, render, write
STAMPS = sys.argv.pop(1)
status = gridplan.cli.main()   # argv None: the program as the gridplan script runs it
sys.stdout.flush(); sys.stderr.flush()
os._exit(status)   # the script's parent imports no planner: no JAX tear-down at its exit (0.5-0.9 s)
"""

API_CHILD = """
import importlib, json, resource, sys, time
import gridplan
from gridplan.params import MapParams, PlanParams
importlib.import_module("gridplan.plan")   # what gridplan.plan(...) imports first, as start-up
imported = time.time()
a = json.loads(sys.argv[2])
params = PlanParams(range_m=a["range"], robots=a["robots"], map=MapParams(resolution_m=a["resolution"]),
                    **({"routings": a["routings"]} if a.get("routings") else {}))
plan = gridplan.plan(a["map"], params)
planned = time.time()
plan.save(a["out"])
done = time.time()
open(sys.argv[1], "w").write(json.dumps({
    "imported": imported, "planned": planned, "render": planned, "done": done, "timings": plan.timings_s,
    "guards": len(plan.guards_rc), "longest_m": max((r.length_m for r in plan.robots), default=0.0),
    "rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2}))
"""

IN_PROCESS = """
import json, sys, time
import gridplan
from gridplan.params import MapParams, PlanParams
a = json.loads(sys.argv[1])
params = PlanParams(range_m=a["range"], robots=a["robots"], routings=a["routings"],
                    map=MapParams(resolution_m=a["resolution"]))
gridplan.plan(a["map"], params)
t0 = time.perf_counter()
second = gridplan.plan(a["map"], params.replace(seed=1))
print(json.dumps({"second_s": time.perf_counter() - t0, "stages": second.timings_s}))
"""


def _case(name: str) -> dict:
    path, res, rng, robots, routings, warm_target, cold_target = CASES[name]
    return {"name": name, "map": str(path), "resolution": res, "range": rng, "robots": robots,
            "routings": routings, "warm_target": warm_target, "cold_target": cold_target}


def _cli_args(case: dict, out: str) -> list[str]:
    args = ["plan", case["map"], "--range", str(case["range"]), "--robots", str(case["robots"]),
            "--quiet", "--out", out]
    args += ["--routings", str(case["routings"])] if case.get("routings") else []
    return args + (["--resolution", str(case["resolution"])] if case["resolution"] else [])


def run_process(case: dict, cache_dir: str, api: bool = False, numba_dir: str | None = None) -> dict:
    """One fresh process; its wall seconds split into start-up, compile, plan, outputs, exit.
    ``numba_dir``: numba's cache folder (default: its own, beside the kernels)."""
    env = dict(os.environ, GRIDPLAN_CACHE_DIR=cache_dir, **({"NUMBA_CACHE_DIR": numba_dir} if numba_dir else {}))
    env.pop("GRIDPLAN_COMPILE_CACHE", None)
    with tempfile.TemporaryDirectory() as out, tempfile.NamedTemporaryFile(suffix=".json") as stamps_file:
        if api:
            cmd = [sys.executable, "-c", API_CHILD, stamps_file.name, json.dumps(case | {"out": out})]
        else:
            cmd = [sys.executable, "-c", CLI_CHILD, stamps_file.name, *_cli_args(case, out)]
        launched = time.time()
        done = subprocess.run(cmd, env=env, capture_output=True, text=True)
        ended = time.time()
        if done.returncode != 0:
            sys.exit(f"{case['name']} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
        s = json.loads(Path(stamps_file.name).read_text())
    compile_s = s["timings"].get("compile_s", 0.0)
    return {"wall": ended - launched, "start-up": s["imported"] - launched, "compile": compile_s,
            "plan": s["planned"] - s["imported"] - compile_s, "outputs": s["done"] - s["render"],
            "exit": ended - s["done"], "plan total_s": s["timings"]["total_s"], "stages": s["timings"],
            "guards": s["guards"], "longest_m": s["longest_m"], "rss_gib": s["rss_gib"]}


def second_plan(case: dict) -> dict:
    done = subprocess.run([sys.executable, "-c", IN_PROCESS, json.dumps(case)], capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"in-process plan failed: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


# issue 25's rows: (map or None for the generated 200 m office, resolution, range, robots,
# main at c79fd0c (the figures: wall s, or Plan.save s), target s)
LARGE = {
    "office200": (None, None, 5.0, 8, 97.7, 30.0),
    "willow": (SHARED / "ros" / "willow-full-0.05.pgm", 0.05, 5.0, 4, 32.0, 15.0),
    "houseexpo": (SHARED / "houseexpo" / "1eb932a28c3b80449c06b59a35fbf549.png", 0.01, 3.0, 4, 24.4, 12.0),
}
SAVE_TODAY_S, SAVE_TARGET_S = 2.72, 1.5


def office200_map(folder: str) -> str:
    """The generated 200 x 200 m office of ``bench/scale.py`` (4000^2 at 0.05 m) as a ROS map."""
    from scale import office   # bench/ helper

    from gridplan.maps import save_map

    return str(save_map(office(200.0), Path(folder) / "office200.yaml"))


def large_floors(repeats: int) -> None:
    """Issue 25's four rows: each map planned by a ``gridplan plan --quiet`` process (the user's
    own, warm compile cache), stage times, peak memory, guards, longest route; HouseExpo's
    ``Plan.save`` from a library process."""
    cache = os.environ.get("GRIDPLAN_CACHE_DIR") or str(Path.home() / ".cache" / "gridplan-bench")
    print("Large floors (issue 25): one `gridplan plan --quiet` process each, warm compile cache; medians of "
          f"{repeats}; today: main at c79fd0c, from the issue.")
    print("| case | wall s | today s | target s (ratio) | map | placement | distances | routing | outputs | "
          "peak GiB | guards | longest m |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for name, (path, res, rng, robots, today, target) in LARGE.items():
            case = {"name": name, "map": str(path) if path else office200_map(folder), "resolution": res,
                    "range": rng, "robots": robots, "routings": None}
            run_process(case, cache)       # fills the cache (and numba's) for this map's shapes
            runs = [run_process(case, cache) for _ in range(repeats)]
            med = {c: statistics.median(r[c] for r in runs) for c in ("wall", "outputs", "rss_gib", "longest_m")}
            st = {k: statistics.median(r["stages"][f"{k}_s"] for r in runs)
                  for k in ("map", "placement", "distances", "routing")}
            print(f"| {name} | {med['wall']:.1f} | {today:g} | {target:g} ({med['wall'] / target:.2f}) | "
                  + " | ".join(f"{st[k]:.1f}" for k in st)
                  + f" | {med['outputs']:.1f} | {med['rss_gib']:.2f} | {runs[0]['guards']} | {med['longest_m']:.1f} |")
            if name == "houseexpo":
                saves = [run_process(case, cache, api=True)["outputs"] for _ in range(repeats)]
                save_s = statistics.median(saves)
    print(f"| houseexpo Plan.save | {save_s:.2f} | {SAVE_TODAY_S:g} | {SAVE_TARGET_S:g} "
          f"({save_s / SAVE_TARGET_S:.2f}) | | | | | | | | |")


COLUMNS = ("wall", "start-up", "compile", "plan", "outputs", "exit")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["A"], choices=sorted(CASES))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--second", action="store_true", help="also time a second plan in one process")
    ap.add_argument("--first", action="store_true", help="also time first runs (numba's cache empty too)")
    ap.add_argument("--large", action="store_true", help="issue 25's large floors (office200, willow, houseexpo)")
    add_write_flag(ap)
    a = ap.parse_args(argv)
    out = Capture(a.write)
    if a.large:
        large_floors(a.repeats)
        print(f"load average at end: {os.getloadavg()[0]:.1f}")
        out.done("Large floors")
        return

    rows, notes = [], []
    for name in a.cases:
        case = _case(name)
        kinds = {"first": [], "cold": [], "warm": [], "api": []}
        with tempfile.TemporaryDirectory() as caches:
            for k in range(a.repeats if a.first else 0):  # each: its own empty JAX and numba caches
                kinds["first"].append(run_process(case, str(Path(caches) / f"first{k}"),
                                                  numba_dir=str(Path(caches) / f"numba{k}")))
            for k in range(a.repeats):                   # each cold run: its own empty cache
                kinds["cold"].append(run_process(case, str(Path(caches) / f"cold{k}")))
            warm_dir = str(Path(caches) / "cold0")       # filled by the first cold run
            for _ in range(a.repeats):                   # CLI and API alternate on the same cache
                kinds["warm"].append(run_process(case, warm_dir))
                kinds["api"].append(run_process(case, warm_dir, api=True))
        for kind, runs in kinds.items():
            if not runs:
                continue
            med = {c: statistics.median(r[c] for r in runs) for c in COLUMNS}
            target = {"first": case["cold_target"], "cold": case["cold_target"],
                      "warm": case["warm_target"]}.get(kind)
            rows.append(f"| {name} | {kind} | " + " | ".join(f"{med[c]:.2f}" for c in COLUMNS)
                        + " | " + ", ".join(f"{r['wall']:.1f}" for r in runs) + " | "
                        + (f"{target:g} ({med['wall'] / target:.2f})" if target else "-") + " |")
        api_warm = statistics.median(r["wall"] for r in kinds["api"]) / statistics.median(
            r["wall"] for r in kinds["warm"])
        notes.append(f"{name}: library API / CLI process, warm: {api_warm:.2f} (target <= 1.1); "
                     f"outputs median {statistics.median(r['outputs'] for r in kinds['warm']):.2f} s")
        if a.second:
            sec = [second_plan(case) for _ in range(a.repeats)]
            notes.append(f"{name}: second plan in one process {statistics.median(r['second_s'] for r in sec):.2f} s "
                         f"(stages {json.dumps(sec[-1]['stages'])})")

    print("Wall seconds of one process, split (medians); cold: an empty compile cache, warm: filled "
          "by a cold run; api: gridplan.plan + Plan.save in a process, warm cache"
          + ("; first: numba's kernel cache empty too." if a.first else "."))
    print("| case | cache | wall | start-up | compile | plan | outputs | exit | walls | target wall (ratio) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print(row)
    for note in notes:
        print(note)
    print(f"load average at end: {os.getloadavg()[0]:.1f}")
    out.done("Plan")


if __name__ == "__main__":
    main()
