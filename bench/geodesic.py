"""Benchmark: all-pairs geodesic distances on real scan maps, against scikit-image's MCP.

    python bench/geodesic.py                 # timings: 100/300/1000 points, two maps
    python bench/geodesic.py --accuracy      # radius-limited graph against the exact one
    python bench/geodesic.py --accuracy --accuracy-maps willow-full-0.05 --accuracy-points 100 \
        --reference-radius 256               # against a 256 px radius (exact is too costly)
    python bench/geodesic.py --write         # also replace the Geodesic section of bench/RESULTS.md

Maps come from ../shared/maps (free = pixel > 250, the largest 8-connected free component);
points are random free cells (seed 0). The peer is ``skimage.graph.MCP_Geometric`` (one
8-connected geometric Dijkstra per source), timed on a few sources and scaled to all of them,
in the same run; its lengths are compared with ours on those sources.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import cv2
import numpy as np
from skimage.graph import MCP_Geometric

from gridplan.geodesic import distance_matrix

from _results import Capture, add_write_flag  # noqa: E402  (bench/ helper; the script's folder is on sys.path)

MAPS = Path(__file__).resolve().parents[2] / "shared" / "maps"
NAMED = {"willow-full-0.05": "ros/willow-full-0.05.pgm", "willow-full-0.1": "ros/willow-full.pgm",
         "Freiburg79_scan": "ipa/Freiburg79_scan.png"}


def load_cspace(name: str) -> np.ndarray:
    """The largest 8-connected component of pixels > 250."""
    image = cv2.imread(str(MAPS / NAMED[name]), cv2.IMREAD_GRAYSCALE)
    n, labels, stats, _ = cv2.connectedComponentsWithStats((image > 250).astype(np.uint8),
                                                           connectivity=8)
    return labels == 1 + np.argmax(stats[1:, cv2.CC_STAT_AREA])


def random_points(cspace: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    cells = np.argwhere(cspace)
    return cells[np.random.default_rng(seed).choice(len(cells), n, replace=False)]


def mcp_lengths(cspace, pts, sources):
    """Per-source 8-connected geometric Dijkstra lengths (cells) to all points, and s/source."""
    cost = np.where(cspace, 1.0, np.inf)
    out, t0 = [], time.perf_counter()
    for s in sources:
        mcp = MCP_Geometric(cost, fully_connected=True)
        cum, _ = mcp.find_costs([tuple(pts[s])])
        out.append(cum[pts[:, 0], pts[:, 1]])
    return np.array(out), (time.perf_counter() - t0) / len(sources)


def timings(names, sizes, repeats, peer_sources):
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus")
    print("| map | points | corners | ours median s | MCP s (scaled) | MCP / ours | "
          "ours / MCP length (median, min) |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        cspace = load_cspace(name)
        for n in sizes:
            pts = random_points(cspace, n)
            runs = []
            for _ in range(repeats if n <= 300 else 1):
                t0 = time.perf_counter()
                res = distance_matrix(cspace, pts)
                runs.append(time.perf_counter() - t0)
            ours = statistics.median(runs)
            peer, per_source = mcp_lengths(cspace, pts, range(peer_sources))
            ratio = res.lengths_px[:peer_sources] / np.where(peer > 0, peer, np.nan)
            ratio = ratio[np.isfinite(ratio)]
            print(f"| {name} | {n} | {res.n_corners} | {ours:.2f} | {per_source * n:.1f} | "
                  f"{per_source * n / ours:.1f} | {np.median(ratio):.4f}, {ratio.min():.4f} |")


def accuracy(n, names, reference_radius_px):
    """Default (radius-limited) lengths against the exact graph (every corner pair), or against
    the same method with a larger radius where the exact graph is too costly."""
    print("| map | points | corners | reference | pairs | median excess | p99 | max | "
          "reference s | default s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        cspace = load_cspace(name)
        pts = random_points(cspace, n)
        t0 = time.perf_counter()
        ref = distance_matrix(cspace, pts, corner_radius_px=reference_radius_px)
        t1 = time.perf_counter()
        fast = distance_matrix(cspace, pts, corner_radius_px=64.0)
        t2 = time.perf_counter()
        iu = np.triu_indices(n, 1)
        ok = np.isfinite(ref.lengths_px[iu]) & (ref.lengths_px[iu] > 0)
        excess = fast.lengths_px[iu][ok] / ref.lengths_px[iu][ok] - 1
        label = "exact" if ref.exact else f"radius {reference_radius_px:g}"
        print(f"| {name} | {n} | {ref.n_corners} | {label} | {ok.sum()} | "
              f"{np.median(excess):.2e} | {np.quantile(excess, 0.99):.2e} | {excess.max():.2e} | "
              f"{t1 - t0:.1f} | {t2 - t1:.1f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", nargs="+", default=["willow-full-0.05", "Freiburg79_scan"],
                    choices=sorted(NAMED))
    ap.add_argument("--sizes", nargs="+", type=int, default=[100, 300, 1000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--peer-sources", type=int, default=5)
    ap.add_argument("--accuracy", action="store_true")
    ap.add_argument("--accuracy-points", type=int, default=200)
    ap.add_argument("--accuracy-maps", nargs="+", default=["Freiburg79_scan", "willow-full-0.1"],
                    choices=sorted(NAMED))
    ap.add_argument("--reference-radius", type=float, default=np.inf,
                    help="corner radius of the reference (default: exact, every corner pair)")
    add_write_flag(ap)
    args = ap.parse_args()
    out = Capture(args.write)
    if args.accuracy:
        accuracy(args.accuracy_points, args.accuracy_maps, args.reference_radius)
    else:
        timings(args.maps, args.sizes, args.repeats, args.peer_sources)
    out.done("Geodesic, accuracy" if args.accuracy else "Geodesic")


if __name__ == "__main__":
    main()
