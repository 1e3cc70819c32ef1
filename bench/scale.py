"""Scale benchmark (issue 8) and memory (issue 7): time per stage and peak memory vs map size.

Each case runs in its own subprocess (``--worker``), which prints one JSON line per finished
stage (so a case cut off by ``--timeout`` still reports the stages it finished) and its peak
RSS (``ru_maxrss``). Cases:

- ``office50``, ``office100``, ``office200``: generated offices of 50, 100, 200 m on a side at
  0.05 m/px (1000^2, 2000^2, 4000^2 cells), range 5 m, 8 robots, BP, 64 routing seeds; at the
  map's resolution (``/full``) and at a 0.1 m planning cell (``/cell0.1``, which is also the
  automatic choice at 200 m: 16 M cells > ``max_cells``).
- ``houseexpo-<name>``: the HouseExpo renders in ../shared/maps/houseexpo (0.01 m/px), range
  3 m, 4 robots, automatic planning cell.

    python bench/scale.py                       # all cases, table on stdout, JSON in bench/scale.json
    python bench/scale.py --cases office50/full office50/auto --routings 64 --timeout 900
    python bench/scale.py --write               # also replace the Scale section of bench/RESULTS.md

Stages: map (generate or load + workspace + planning grid), placement (method on the
planning grid), certificate (exact certificate and repair at the map's resolution),
distances, routing, paths. The growth exponent of each stage is the slope of log(time)
against log(free area) over the office sizes.
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from _results import Capture, add_write_flag  # bench/ helper; the script's folder is on sys.path

ROOT = Path(__file__).resolve().parents[1]
HOUSEEXPO = ROOT.parent / "shared" / "maps" / "houseexpo"
STAGES = ("map", "placement", "certificate", "distances", "routing", "paths")


def office(size_m: float):
    from gridplan.mapgen import OfficeSpec, generate_office

    units = max(1, round(size_m / 16))
    spec = OfficeSpec(width_m=size_m, height_m=size_m, layout="RCR" * units,
                      n_cross_corridors=max(1, round(size_m / 25)))
    return generate_office(spec, seed=0)


def case_names() -> list[str]:
    names = [f"office{s}/{mode}" for s in (50, 100, 200) for mode in ("full", "cell0.1")]
    names += [f"houseexpo-{p.stem[:8]}/auto" for p in sorted(HOUSEEXPO.glob("*.png"))]
    return names


def _emit(**record):
    record["rss_gib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2
    print(json.dumps(record), flush=True)


def worker(name: str, routings: int) -> None:
    from gridplan.maps import load_map
    from gridplan.params import PlanParams

    P = importlib.import_module("gridplan.plan")
    kind, mode = name.split("/")
    t0 = time.perf_counter()
    if kind.startswith("office"):
        grid = office(float(kind[len("office"):]))
        params = PlanParams(range_m=5.0, robots=8, method="bp", routings=routings)
    else:
        path = next(p for p in sorted(HOUSEEXPO.glob("*.png")) if p.stem.startswith(kind.split("-", 1)[1]))
        grid = load_map(path, resolution_m=0.01)
        params = PlanParams(range_m=3.0, robots=4, method="bp", routings=routings)
    if mode == "full":
        params = params.replace(max_cells=None)
    elif mode.startswith("cell"):
        params = params.replace(cell_m=float(mode[len("cell"):]))
    _, ws = P.prepare(grid, params)
    planning = P.planning_grid(ws, params)
    _emit(stage="map", s=time.perf_counter() - t0, shape=list(grid.shape), free_cells=int(ws.n_reachable),
          cell_m=planning.cell_m if planning else grid.resolution_m)
    placed = P.place_guards(ws, params, params.seed, planning)
    phases = placed.placement.phase_s
    cert_s = phases.get("certify", 0.0) + phases.get("repair", 0.0)
    _emit(stage="placement", s=placed.placement_s - cert_s, phases={k: round(v, 3) for k, v in phases.items()})
    _emit(stage="certificate", s=cert_s, guards=placed.placement.n_guards,
          repair_guards=placed.placement.n_repair_guards, coverage=placed.placement.coverage_fraction)
    _emit(stage="distances", s=placed.distances_s, corners=int(placed.geodesic.n_corners))
    t0 = time.perf_counter()
    result = P.route_guards(placed, params.robots, range(params.seed, params.seed + routings), params)
    _emit(stage="routing", s=time.perf_counter() - t0, longest_m=float(result.longest))
    t0 = time.perf_counter()
    longest = 0.0
    for route in result.routes:
        poly = P._route_path(placed.geodesic, [0, *route, 0])
        longest = max(longest, P.polyline_length(poly) * grid.resolution_m)
    _emit(stage="paths", s=time.perf_counter() - t0, longest_path_m=longest)


def run_case(name: str, routings: int, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--worker", name, "--routings", str(routings)]
    start = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
        out, err, timed_out = proc.stdout, proc.stderr, False
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        err, timed_out = "", True
    records = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    row = {"case": name, "wall_s": time.perf_counter() - start, "timed_out": timed_out,
           "stages": {r["stage"]: r for r in records},
           "rss_gib": max([r["rss_gib"] for r in records], default=float("nan"))}
    if not timed_out and len(records) < len(STAGES):
        row["error"] = err.strip().splitlines()[-1] if err.strip() else "no output"
    return row


def growth(rows: list[dict], mode: str) -> dict:
    """Slope of log(stage seconds) and log(peak RSS) against log(free cells), offices only."""
    sel = [r for r in rows if r["case"].startswith("office") and r["case"].endswith(mode)]
    out = {}
    for stage in STAGES + ("rss",):
        pts = [(r["stages"]["map"]["free_cells"], r["rss_gib"] if stage == "rss" else r["stages"][stage]["s"])
               for r in sel if "map" in r["stages"] and (stage == "rss" or stage in r["stages"])]
        pts = [(a, b) for a, b in pts if b > 0]
        if len(pts) >= 2:
            x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
            out[stage] = float(np.polyfit(x, y, 1)[0])
    return out


def table(rows: list[dict]) -> str:
    head = "| case | cells | plan cell m | guards (repair) | " + " | ".join(f"{s} s" for s in STAGES) + \
        " | total s | peak GiB | longest m | coverage |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        st = r["stages"]
        m, c = st.get("map", {}), st.get("certificate", {})
        cells = "x".join(str(v) for v in m.get("shape", [])) or "?"
        times = [f"{st[s]['s']:.1f}" if s in st else ("cut" if r["timed_out"] else "-") for s in STAGES]
        total = sum(st[s]["s"] for s in STAGES if s in st)
        total_s = f"{total:.1f}" + (f" (> {r['wall_s']:.0f} wall, cut)" if r["timed_out"] else "")
        guards = f"{c['guards']} ({c['repair_guards']})" if c else "-"
        longest = f"{st['paths']['longest_path_m']:.1f}" if "paths" in st else "-"
        cov = f"{c['coverage']:.4f}" if c else "-"
        lines.append(f"| {r['case']} | {cells} | {m.get('cell_m', float('nan')):g} | {guards} | " + " | ".join(times)
                     + f" | {total_s} | {r['rss_gib']:.2f} | {longest} | {cov} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--cases", nargs="*", default=None, help=f"default: {' '.join(case_names())}")
    ap.add_argument("--routings", type=int, default=64)
    ap.add_argument("--timeout", type=float, default=1200.0, help="seconds per case")
    ap.add_argument("--json", type=Path, default=ROOT / "bench" / "scale.json")
    add_write_flag(ap)
    args = ap.parse_args(argv)
    if args.worker:
        worker(args.worker, args.routings)
        return
    out = Capture(args.write)
    rows = []
    previous = json.loads(args.json.read_text()) if args.json.exists() else []
    for name in args.cases or case_names():
        row = run_case(name, args.routings, args.timeout)
        print(json.dumps(row), file=sys.stderr, flush=True)
        rows.append(row)
        keep = [r for r in previous if r["case"] not in {x["case"] for x in rows}]
        args.json.write_text(json.dumps(keep + rows, indent=1))
    rows = keep + rows if previous else rows
    rows.sort(key=lambda r: case_names().index(r["case"]) if r["case"] in case_names() else 99)
    print(table(rows))
    for mode in ("full", "cell0.1"):
        g = growth(rows, mode)
        if g:
            print(f"growth exponents vs free area ({mode}): " + ", ".join(f"{k} {v:.2f}" for k, v in g.items()))
    out.done("Scale")


if __name__ == "__main__":
    main()
