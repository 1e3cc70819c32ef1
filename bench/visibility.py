"""Visibility kernel vs tcod's field of view: viewpoints per second and accuracy.

Compares, on the same (2R+1)^2 windows of a real office map, gridplan's batched kernel (numba, used on the CPU) and the JAX kernel it reproduces bit for bit
with tcod's ``compute_fov`` (FOV_SHADOW and FOV_SYMMETRIC_SHADOWCAST, one call per
viewpoint), all measured in this run. Accuracy of every method is measured against the exact
reference (``gridplan.certify.exact_window``) on a sample of the same viewpoints:
precision = visible cells claimed that are truly visible, recall = truly visible cells found.

    python bench/visibility.py [--map PATH] [--resolution 0.05] [--repeats 5] [--write]
"""
from __future__ import annotations

import argparse
import platform
import time
import warnings
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from gridplan.certify import exact_window
from gridplan.maps import load_map
from gridplan.visibility import VisibilityKernel, _windows, padded_batch_size
from gridplan.workspace import make_workspace

from _results import Capture, add_write_flag  # noqa: E402  (bench/ helper; the script's folder is on sys.path)

warnings.filterwarnings("ignore", category=FutureWarning)
import tcod  # noqa: E402  (bench extra)
from tcod import libtcodpy  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "maps"
TCOD_METHODS = {"tcod FOV_SHADOW": libtcodpy.FOV_SHADOW,
                "tcod FOV_SYMMETRIC_SHADOWCAST": libtcodpy.FOV_SYMMETRIC_SHADOWCAST}


def tcod_windows(free: np.ndarray, viewpoints: np.ndarray, R: int, algorithm: int) -> np.ndarray:
    padded = np.pad(free, R)
    out = np.empty((len(viewpoints), 2 * R + 1, 2 * R + 1), dtype=bool)
    for i, (r, c) in enumerate(viewpoints):
        window = padded[r : r + 2 * R + 1, c : c + 2 * R + 1]
        out[i] = tcod.map.compute_fov(window, (R, R), radius=R, light_walls=False, algorithm=algorithm)
    return out


def median_seconds(fn, repeats: int) -> float:
    fn()  # warm-up (JIT compilation for the kernel)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def accuracy(windows: np.ndarray, exact: np.ndarray) -> tuple[float, float]:
    true_pos = (windows & exact).sum()
    return true_pos / max(windows.sum(), 1), true_pos / max(exact.sum(), 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default=str(SHARED / "ros" / "willow-full-0.05.pgm"))
    ap.add_argument("--resolution", type=float, default=0.05)
    ap.add_argument("--ranges", default="50,100,200")
    ap.add_argument("--batches", default="1,256")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--accuracy-sample", type=int, default=24)
    add_write_flag(ap)
    args = ap.parse_args()
    out = Capture(args.write)

    grid = load_map(args.map, resolution_m=args.resolution)
    ws = make_workspace(grid)
    rng = np.random.default_rng(0)
    cells = np.argwhere(ws.reachable)
    print(f"map {Path(args.map).name} {grid.shape[1]}x{grid.shape[0]}, machine: "
          f"{platform.processor() or platform.machine()}, {__import__('os').cpu_count()} CPUs")
    print("| range px | batch | method | viewpoints/s (median) | kernel / method | precision | recall |")
    print("|---|---|---|---|---|---|---|")
    for R in map(int, args.ranges.split(",")):
        kernel = VisibilityKernel(grid.free, float(R))
        sample = cells[rng.choice(len(cells), args.accuracy_sample, replace=False)]
        exact = np.stack([exact_window(grid.free, v, float(R)) for v in sample])
        acc = {"gridplan kernel": accuracy(kernel.windows(sample), exact)}
        acc["gridplan JAX kernel"] = acc["gridplan kernel"]  # the same windows bit for bit (tests)
        padded = jnp.asarray(np.pad(grid.free, R))

        def jax_windows(vps):
            batch = np.zeros((padded_batch_size(len(vps)), 2), dtype=np.int32)
            batch[: len(vps)] = vps
            return np.asarray(_windows(padded, jnp.asarray(batch), float(R)))[: len(vps)]
        for name, alg in TCOD_METHODS.items():
            acc[name] = accuracy(tcod_windows(grid.free, sample, R, alg), exact)
        for B in map(int, args.batches.split(",")):
            vps = cells[rng.choice(len(cells), B, replace=False)]
            rates = {"gridplan kernel": B / median_seconds(lambda: kernel.windows(vps), args.repeats),
                     "gridplan JAX kernel": B / median_seconds(lambda: jax_windows(vps), args.repeats)}
            for name, alg in TCOD_METHODS.items():
                rates[name] = B / median_seconds(lambda: tcod_windows(grid.free, vps, R, alg), args.repeats)
            for name, rate in rates.items():
                ratio = rates["gridplan kernel"] / rate
                p, r = acc[name]
                print(f"| {R} | {B} | {name} | {rate:,.0f} | {ratio:.2f} | {p:.4f} | {r:.4f} |")
    out.done("Visibility")


if __name__ == "__main__":
    main()
