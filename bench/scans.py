"""Scan clean-up benchmark: guards, certified and raw coverage and placement time on the SLAM
scans with the defaults (clean-up on) against the raw map (``clean_m = speck_m2 = 0``), and
the drawn plans' guard counts with and without the clean-up (it must leave them alone).

    python bench/scans.py [--seeds 3] [--scans willow brsu-c069 lab_ipa] [--drawn A B C office_a]
                          [--coverage 0.99] [--skip-raw] [--write]

Per (map, range, method, setting): median over seeds of guards, of ``raw_fraction`` (exact, the
uncleaned map's reachable free cells seen on the uncleaned map) and of the placement seconds
(``Placement.total_s``, wall: method, pruning or selection, certificate, repair, raw
certificate) and its process CPU seconds;
the first placement of each (map, range) is a warm-up (kernel compilation) and not counted.
The seeds alternate between the methods and settings (same machine load for each).
"""
from __future__ import annotations

import argparse
import logging
import statistics
import time
from pathlib import Path

from gridplan.params import MapParams, PlanParams
from gridplan.placement import place
from gridplan.plan import prepare

from _results import Capture, add_write_flag  # noqa: E402  (bench/ helper; the script's folder is on sys.path)

SHARED = Path(__file__).resolve().parents[2] / "shared" / "maps"
PROJECT = Path(__file__).resolve().parents[1] / "maps"
SCANS = {  # name: (path, resolution_m or None for the file's own, ranges)
    "willow": (SHARED / "ros/willow-full-0.05.pgm", 0.05, (5.0,)),
    "brsu-c069": (SHARED / "ros/brsu-c069/map.yaml", None, (3.0, 5.0)),
    "lab_ipa": (SHARED / "ipa/lab_ipa.png", 0.05, (3.0, 5.0)),
}
DRAWN = {
    "A": (PROJECT / "A.yaml", None, (3.0,)),
    "B": (PROJECT / "B.yaml", None, (3.0,)),
    "C": (PROJECT / "C.yaml", None, (3.0,)),
    "office_a": (SHARED / "ipa/office_a.png", 0.05, (3.0,)),
}
RAW = {"clean_m": 0.0, "speck_m2": 0.0}


def _run(path, resolution_m, range_m, methods, settings, seeds):
    """{(method, setting name): [(guards, fraction, raw_fraction, seconds, CPU seconds), ...]} and the
    workspaces."""
    spaces = {}
    for name, (map_kw, coverage) in settings.items():
        params = PlanParams(range_m=range_m, map=MapParams(resolution_m=resolution_m, **map_kw))
        spaces[name] = (prepare(path, params)[1], params, coverage)
    out = {(m, s): [] for m in methods for s in settings}
    ws, params, _ = next(iter(spaces.values()))
    place(ws, range_m=range_m, method=methods[0], seed=10_000, params=params.replace(method=methods[0]).placement_params)
    for seed in range(seeds):
        for method in methods:
            for name, (ws, params, coverage) in spaces.items():
                cpu = time.process_time()
                p = place(ws, range_m=range_m, method=method, seed=seed,
                          params=params.replace(method=method).placement_params, coverage=coverage)
                cpu = time.process_time() - cpu
                out[method, name].append((p.n_guards, p.coverage_fraction, p.raw_fraction, p.total_s, cpu))
    return out, spaces


def _median(rows, i):
    return statistics.median(r[i] for r in rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--scans", nargs="*", default=list(SCANS))
    parser.add_argument("--drawn", nargs="*", default=list(DRAWN))
    parser.add_argument("--methods", nargs="*", default=["bp", "rds"])
    parser.add_argument("--coverage", type=float, default=0.99, help="the coverage target also run on willow")
    parser.add_argument("--skip-raw", action="store_true", help="scans: the defaults only, not the raw map")
    add_write_flag(parser)
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    out = Capture(args.write)
    started = time.perf_counter()
    print(f"Medians over {args.seeds} placement seeds. Defaults: clean_m 0.15 m, speck_m2 0.02 m^2; raw: both 0 "
          f"(the uncleaned map). Raw coverage: exact fraction of the raw map's reachable free cells seen there.")
    print()
    print(f"| map | range m | method | guards defaults | guards coverage {args.coverage:g} | guards raw | raw coverage "
          f"defaults / {args.coverage:g} | placement s defaults / raw | CPU s defaults | dropped targets | specks |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.scans:
        path, res, ranges = SCANS[name]
        for range_m in ranges:
            settings = {"defaults": ({}, 1.0)}
            if name == "willow" and args.coverage < 1:
                settings["coverage"] = ({}, args.coverage)
            if not args.skip_raw:
                settings["raw"] = (RAW, 1.0)
            rows, spaces = _run(path, res, range_m, args.methods, settings, args.seeds)
            ws = spaces["defaults"][0]
            for method in args.methods:
                got = {k: rows[method, k] for k in settings}
                part = got.get("coverage")
                raw = got.get("raw")
                cells = [name, f"{range_m:g}", method, f"{_median(got['defaults'], 0):g}",
                         f"{_median(part, 0):g}" if part else "-", f"{_median(raw, 0):g}" if raw else "-",
                         f"{_median(got['defaults'], 2):.4f}" + (f" / {_median(part, 2):.4f}" if part else ""),
                         f"{_median(got['defaults'], 3):.1f}" + (f" / {_median(raw, 3):.1f}" if raw else ""),
                         f"{_median(got['defaults'], 4):.1f}",
                         str(ws.n_dropped_targets), str(ws.cleanup.n_specks if ws.cleanup is not None else 0)]
                print("| " + " | ".join(cells) + " |", flush=True)
    if args.drawn:
        print()
        print("Drawn plans, guards with the defaults against the raw map (target: within 2 %):")
        print()
        print("| drawn map | range m | method | guards defaults | guards raw | ratio |")
        print("|---|---|---|---|---|---|")
    for name in args.drawn:
        path, res, ranges = DRAWN[name]
        for range_m in ranges:
            rows, _ = _run(path, res, range_m, args.methods, {"defaults": ({}, 1.0), "raw": (RAW, 1.0)}, args.seeds)
            for method in args.methods:
                a, b = _median(rows[method, "defaults"], 0), _median(rows[method, "raw"], 0)
                print(f"| {name} | {range_m:g} | {method} | {a:g} | {b:g} | {a / b:.3f} |", flush=True)
    print()
    print(f"wall {time.perf_counter() - started:.0f} s")
    out.done("Scans: clean-up and coverage target")


if __name__ == "__main__":
    main()
