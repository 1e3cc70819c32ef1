"""Placement benchmark: guard counts (avg, std over seeds, like the paper's Table 1) and time
per placement for RDS and BP; a plain greedy set cover over all cspace cells for reference on
the small maps.

    python bench/placement.py [--seeds 20] [--ranges 2 3 4 5] [--maps willow office_a ...]
                              [--greedy-maps lse_arena room-64-64-8] [--faithful] [--write]

Time per placement is the median over seeds of ``Placement.total_s`` (method, pruning, exact
certificate and repair); the first placement of each (map, range) and method is a warm-up that
compiles the kernel and is not counted; the seeds alternate between the methods (same machine
load for both). Greedy: every cspace cell is a candidate (kernel windows,
completed exactly at shadow edges like the placements), lazy greedy by gain, then the same
certificate check. ``--faithful``: the methods as published (no redundant-guard pruning, BP's
crumbs by its own rules); the "pruned" columns give the mean guards pruning dropped.
"""
from __future__ import annotations

import argparse
import heapq
import logging
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from gridplan.certify import certify
from gridplan.maps import load_map
from gridplan.placement import BPParams, RDSParams, place
from gridplan.placement._exact import complete_window, pad_free
from gridplan.visibility import VisibilityKernel
from gridplan.workspace import make_workspace

from _results import Capture, add_write_flag  # noqa: E402  (bench/ helper; the script's folder is on sys.path)

SHARED = Path(__file__).resolve().parents[2] / "shared" / "maps"
PROJECT = Path(__file__).resolve().parents[1] / "maps"
MAPS = {  # name: (path, resolution_m or None for the file's own)
    "willow": (SHARED / "ros/willow-full-0.05.pgm", 0.05),
    "office_a": (SHARED / "ipa/office_a.png", 0.05),
    "lab_ipa": (SHARED / "ipa/lab_ipa.png", 0.05),
    "brsu-c069": (SHARED / "ros/brsu-c069/map.yaml", None),
    "A": (PROJECT / "A.yaml", None),
    "B": (PROJECT / "B.yaml", None),
    "C": (PROJECT / "C.yaml", None),
    "lse_arena": (SHARED / "ros/lse_arena.yaml", None),
    "room-64-64-8": (SHARED / "movingai/room-64-64-8.map", 0.1),
}
log = logging.getLogger("bench.placement")


def greedy_cover(workspace, range_px: float) -> int:
    """Guards of a lazy greedy set cover with every cspace cell as a candidate."""
    free = workspace.grid.free
    kernel = VisibilityKernel(free, range_px)
    R = kernel.radius_px
    padded = pad_free(free, range_px)
    cand = np.argwhere(workspace.cspace)
    H, W = free.shape
    sets = []
    for start in range(0, len(cand), 256):
        batch = cand[start : start + 256]
        for rc, window in zip(batch, kernel.windows(batch)):
            window = complete_window(padded, rc, window, range_px)
            cells = np.argwhere(window) + rc - R
            sets.append(cells[:, 0] * W + cells[:, 1])
    uncovered = workspace.reachable.ravel().copy()
    heap = [(-len(s), i) for i, s in enumerate(sets)]
    heapq.heapify(heap)
    guards = []
    while uncovered.any() and heap:
        neg, i = heapq.heappop(heap)
        gain = int(uncovered[sets[i]].sum())
        if gain == 0:
            continue
        if heap and gain < -heap[0][0]:
            heapq.heappush(heap, (-gain, i))
            continue
        uncovered[sets[i]] = False
        guards.append(cand[i])
    guards = np.array(guards)
    cert = certify(free, workspace.reachable, guards, range_px)
    log.info("greedy: %d guards, exact fraction %.5f", len(guards), cert.fraction)
    return len(guards)


def method_params(faithful: bool) -> dict:
    """Params per method: the defaults, or the paper's methods as published."""
    if faithful:
        return {"rds": RDSParams(prune=False), "bp": BPParams(prune=False, crumb_cells=0)}
    return {"rds": RDSParams(), "bp": BPParams()}


def bench_map(name: str, ranges, seeds: int, greedy: bool, params: dict) -> list[dict]:
    path, resolution_m = MAPS[name]
    grid = load_map(path, resolution_m=resolution_m)
    workspace = make_workspace(grid)
    rows = []
    for range_m in ranges:
        row = {"map": name, "range_m": range_m}
        methods = ("rds", "bp")
        for method in methods:  # warm-up (compiles)
            place(workspace, range_m=range_m, method=method, seed=10_000, params=params[method])
        results = {method: [] for method in methods}
        for s in range(seeds):  # the methods alternate, so both see the same machine load
            for method in methods:
                results[method].append(place(workspace, range_m=range_m, method=method, seed=s, params=params[method]))
        for method, runs in results.items():
            assert all(r.coverage_fraction == 1.0 for r in runs)
            counts = [r.n_guards for r in runs]
            row[method] = (
                statistics.mean(counts),
                statistics.stdev(counts) if len(counts) > 1 else 0.0,
                statistics.median(r.total_s for r in runs),
                statistics.mean(r.n_pruned_guards for r in runs),
            )
            log.info("%s %g m %s: %s", name, range_m, method, row[method])
        row["greedy"] = greedy_cover(workspace, range_m / grid.resolution_m) if greedy else None
        rows.append(row)
        print(_format(row), flush=True)
    return rows


def _format(row) -> str:
    rds, bp = row["rds"], row["bp"]
    greedy = "" if row["greedy"] is None else str(row["greedy"])
    return (
        f"| {row['map']} | {row['range_m']:g} | {rds[0]:.1f} ± {rds[1]:.1f} | {bp[0]:.1f} ± {bp[1]:.1f} "
        f"| {100 * (bp[0] / rds[0] - 1):+.1f} % | {greedy} | {rds[2]:.2f} | {bp[2]:.2f} | {bp[2] / rds[2]:.2f} "
        f"| {rds[3]:.1f} | {bp[3]:.1f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--ranges", type=float, nargs="+", default=[2.0, 3.0, 4.0, 5.0])
    ap.add_argument("--maps", nargs="+", default=["willow", "office_a", "lab_ipa", "brsu-c069", "A", "B", "C"],
                    choices=sorted(MAPS))
    ap.add_argument("--greedy-maps", nargs="*", default=["lse_arena", "room-64-64-8", "brsu-c069"],
                    choices=sorted(MAPS), help="maps on which the greedy set cover also runs")
    ap.add_argument("--faithful", action="store_true", help="no pruning, BP crumbs by its own rules")
    add_write_flag(ap)
    args = ap.parse_args()
    out = Capture(args.write)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    for noisy in ("gridplan", "jax"):
        logging.getLogger(noisy).setLevel(logging.WARNING)
    params = method_params(args.faithful)
    print(f"# {platform.machine()} {platform.processor() or ''}, {args.seeds} seeds, {time.strftime('%Y-%m-%d')}, "
          f"params {params}")
    print("| map | range m | RDS guards | BP guards | BP vs RDS | greedy | RDS s | BP s | BP s / RDS s "
          "| RDS pruned | BP pruned |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    maps = list(dict.fromkeys(args.maps + list(args.greedy_maps)))
    for name in maps:
        bench_map(name, args.ranges, args.seeds, greedy=name in args.greedy_maps, params=params)
    out.done("Placement, as published" if args.faithful else "Placement")


if __name__ == "__main__":
    main()
