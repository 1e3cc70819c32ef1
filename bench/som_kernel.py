"""The SOM kernels side by side: JAX (``kernels/som.py``) against numba (``kernels/som_numba.py``).

In one run, on one core each (one slice of seeds, no threads): the cost per seed and
presentation (wall / (seeds x guards x epochs)) of the JAX kernel and of the numba kernel on
the cleaned willow instance (945 points, geodesic distances, graph mode, m = 4) and on 1000
random points (Euclidean, m = 4), their ratio, and whether the two gave the same winners.
Both warm (JAX compiled for the timed seed count, numba from its cache); the median of
--repeats.

    python bench/som_kernel.py                  # ~1-2 minutes on 2 cores
    python bench/som_kernel.py --seeds 16 --repeats 3
"""
from __future__ import annotations

import argparse
import os
import time

import jax
import jax.numpy as jnp
import numpy as np

from gridplan.kernels.som import host_problem, make_problem
from gridplan.kernels.som_params import SOMParams
from gridplan.routing.som_batch import bucket_size, som_batch, som_numba_parallel


def _median_wall(fn, repeats: int):
    walls, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t)
    return float(np.median(walls)), out


def willow_instance():
    """xy (m) and geodesic lengths (m) of ``../shared/mtsp/willow_cleaned_945.json``, as
    ``bench/routing.py --willow`` builds them."""
    import json

    from gridplan.cleanup import open_free
    from gridplan.geodesic import distance_matrix
    from gridplan.maps import load_map

    from mtsp import MTSP
    spec = json.loads((MTSP / "willow_cleaned_945.json").read_text())
    grid = load_map(MTSP / spec["map"], resolution_m=spec["resolution_m"])
    free = open_free(grid.free, spec["opening"]["kernel"][0])
    rc = np.array(spec["points_rc"])
    return rc[:, ::-1] * spec["resolution_m"], distance_matrix(free, rc).lengths_px * spec["resolution_m"]


def compare(name: str, xy, dist, mode: str, m: int, seeds: int, repeats: int) -> None:
    params = SOMParams()
    n = len(xy) - 1
    keys = jax.vmap(jax.random.key)(jnp.arange(seeds, dtype=jnp.uint32))
    prob_j = make_problem(xy, dist, depot=0, pad_to=bucket_size(n))
    prob_n = host_problem(xy, dist, depot=0)
    run_j = lambda: jax.block_until_ready(som_batch(keys, prob_j, m=m, params=params, mode=mode))
    run_n = lambda: som_numba_parallel(keys, prob_n, m=m, params=params, mode=mode, workers=1)
    t = time.perf_counter()
    run_j()
    compile_j = time.perf_counter() - t
    run_n()
    wall_j, out_j = _median_wall(run_j, repeats)
    wall_n, (winner_n, epochs_n, _) = _median_wall(run_n, repeats)
    # the JAX batch runs every seed to the batch's last epoch (vmapped while loop)
    us_j = 1e6 * wall_j / (seeds * n * int(np.max(out_j.epochs)))
    us_n = 1e6 * wall_n / (n * int(np.sum(epochs_n)))
    M_pad, M = params.neurons_per_ring(bucket_size(n), m), params.neurons_per_ring(n, m)
    w_j = np.asarray(out_j.winner)[:, :n]
    same = int(((w_j // M_pad * M + w_j % M_pad) == winner_n).all(axis=1).sum())
    print(f"| {name} | {mode} | {n} | {m} | {seeds} | {us_j:.2f} | {us_n:.2f} | {us_j / us_n:.1f} | "
          f"{same} / {seeds} | {np.mean(out_j.epochs):.1f} / {np.mean(epochs_n):.1f} | "
          f"{wall_j:.2f} / {wall_n:.2f} | {compile_j:.1f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--m", type=int, default=4)
    ap.add_argument("--skip-willow", action="store_true")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.1f}")
    print("\n| instance | mode | guards | m | seeds | JAX us / seed / presentation | numba us | ratio | "
          "same winners | epochs JAX / numba | wall s JAX / numba | JAX first call s |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|")
    if not args.skip_willow:
        xy, dist = willow_instance()
        compare("willow 945", xy, dist, "graph", args.m, args.seeds, args.repeats)
    xy = np.random.default_rng(0).random((1000, 2)) * 100     # bench/routing.py's 1000 points
    compare("1000 random", xy, None, "euclidean", args.m, args.seeds, args.repeats)
    print(f"\nload average after: {os.getloadavg()[0]:.1f} (one core per kernel)")


if __name__ == "__main__":
    main()
