"""The anytime search after the constructors: ruin and recreate under a clock (ours).

:func:`ruin_recreate` improves a route set with the compiled SISR-style search of
``gridplan.kernels.ruin_recreate`` in chunks of iterations, reading the clock between chunks.
It ends when (a) the longest route has not shrunk for ``patience`` iterations or the work cap
(``iters_per_guard`` x guards, the length of the annealing schedule) is reached:
``stopped_by == "converged"``, the same routes for the same seed; or (b) the work cap would not
fit before the deadline (measured iteration rate): the schedule is then fitted to the time
left and runs to the deadline, patience ignored, ``stopped_by == "budget"``: the routes depend
on the machine's speed, and the result says so.

Example::

    >>> import numpy as np
    >>> from gridplan.routing.params import SearchParams
    >>> xy = np.random.default_rng(0).uniform(0, 100, (40, 2))
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> start = [list(range(1, 20)), list(range(20, 40))]
    >>> out = ruin_recreate(start, d, [0, 0], SearchParams())
    >>> out.stopped_by, sorted(g for r in out.routes for g in r) == list(range(1, 40))
    ('converged', True)
"""
from __future__ import annotations

import dataclasses
import time
from typing import NamedTuple

import numpy as np

from gridplan.numba_cache import compile_seconds as numba_compile_seconds
from gridplan.routing.local_search import nearest_points, route_docks, route_lengths
from gridplan.routing.params import SearchParams

# the first chunk's iterations (then chunks of about CHUNK_S seconds at the measured rate)
FIRST_CHUNK = 200
CHUNK_S = 0.05


class SearchOutcome(NamedTuple):
    """The best routes found, the iterations run, why the search ended, and its seconds."""

    routes: list[list[int]]
    iterations: int
    stopped_by: str          # "converged" | "budget"
    seconds: float
    improvements: int


def ruin_recreate(routes, dist: np.ndarray, depot, params: SearchParams, *,
                  deadline: float | None = None) -> SearchOutcome:
    """Ruin and recreate from ``routes`` (lists of guards; ``depot``: shared or one per
    route) until converged or ``deadline`` (a ``time.perf_counter()`` value; None: none);
    never returns routes worse by (longest, total) than ``routes``."""
    from gridplan.kernels.ruin_recreate import IMPROVED, IT, search_chunk

    t0 = time.perf_counter()
    m = len(routes)
    docks = route_docks(depot, m)
    D = np.ascontiguousarray(dist, np.float64)
    N = D.shape[0]
    guards = np.array(sorted(g for r in routes for g in r), np.int64)
    if len(guards) < 2 or (deadline is not None and t0 >= deadline):
        return SearchOutcome([list(r) for r in routes], 0, "budget" if guards.size >= 2 else "converged",
                             time.perf_counter() - t0, 0)
    near = np.ascontiguousarray(nearest_points(D, docks, params.neighbours), np.int64)
    R = np.zeros((m, N), np.int64)
    size = np.array([len(r) for r in routes], np.int64)
    route_of = np.full(N, -1, np.int64)
    index = np.zeros(N, np.int64)
    for s, r in enumerate(routes):
        R[s, :len(r)] = r
        route_of[np.asarray(r, np.int64)] = s
        index[np.asarray(r, np.int64)] = np.arange(len(r))
    lengths = route_lengths(routes, D, docks).astype(np.float64)
    best_R, best_size, best_lengths = R.copy(), size.copy(), lengths.copy()
    edge = float(lengths.sum()) / (len(guards) + m)           # the mean edge of the start
    rng = np.array([(params.seed * 0x9E3779B97F4A7C15 + 0x2545F4914F6CDD1D) % 2**64 or 1], np.uint64)
    counters = np.zeros(4, np.int64)
    cap = max(1, params.iters_per_guard * len(guards))
    total = cap
    patience = max(params.min_patience, params.patience_per_guard * len(guards))
    chunk = FIRST_CHUNK
    shaped = False           # whether the clock ever shortened the schedule
    first, since_it, since_t = True, 0, t0
    compiled = numba_compile_seconds()
    while True:
        c0 = time.perf_counter()
        done = search_chunk(R, size, lengths, best_R, best_size, best_lengths, D, docks, near, guards,
                            route_of, index, rng, counters, np.int64(chunk), np.int64(total),
                            np.int64(patience), params.t_start * edge, params.t_end * edge,
                            float(params.total_weight), np.int64(params.max_routes),
                            np.int64(params.max_string), float(params.blink), bool(params.two_opt), 1e-9)
        now = time.perf_counter()
        if first and deadline is not None:      # numba's one-off compilation is not the search's time
            deadline += numba_compile_seconds() - compiled
        if done < chunk:                         # patience, or the schedule's end
            break
        left = np.inf if deadline is None else deadline - now
        if left <= 0:
            shaped = True
            break
        if first:     # the first chunk's rate (loading the compiled kernel) is not trusted
            first, since_it, since_t = False, int(counters[IT]), now
            rate = done / max(now - c0, 1e-6)
        else:         # the rate since then: steadier on a loaded machine than one chunk's
            rate = (counters[IT] - since_it) / max(now - since_t, 1e-6)
            if counters[IT] + rate * left < cap:
                # fit the schedule to the time left (never longer than the work cap); the
                # routes depend on the clock now, so use all of it (no patience)
                total = int(counters[IT] + rate * left)
                shaped, patience = True, cap
            elif shaped:
                total = cap
        chunk = int(max(1, min(rate * CHUNK_S, rate * left)))
    stopped = "budget" if shaped else "converged"
    out = [best_R[s, :best_size[s]].tolist() for s in range(m)]
    return SearchOutcome(out, int(counters[IT]), stopped, time.perf_counter() - t0, int(counters[IMPROVED]))


def ruin_recreate_starts(routes, dist: np.ndarray, depot, params: SearchParams, workers: int, *,
                         deadline: float | None = None) -> SearchOutcome:
    """:func:`ruin_recreate` from the same routes with PRNG seeds ``params.seed + k``,
    ``k < params.starts``, on ``workers`` threads (the kernel releases the GIL: one core each;
    the result does not depend on ``workers``); the best by (longest, total), the first on a tie. ``stopped_by`` is ``"budget"`` if any run's
    was; ``iterations`` and ``improvements`` are summed."""
    from concurrent.futures import ThreadPoolExecutor

    from gridplan.routing.route_first import better, score

    docks = route_docks(depot, len(routes))
    if params.starts <= 1:
        return ruin_recreate(routes, dist, docks, params, deadline=deadline)
    runs = [dataclasses.replace(params, seed=params.seed + k) for k in range(params.starts)]
    with ThreadPoolExecutor(max(1, min(workers, params.starts))) as pool:
        outs = list(pool.map(lambda p: ruin_recreate(routes, dist, docks, p, deadline=deadline), runs))
    best = outs[0]
    for out in outs[1:]:
        if better(score(out.routes, dist, docks), score(best.routes, dist, docks)):
            best = out
    stopped = "budget" if any(o.stopped_by == "budget" for o in outs) else "converged"
    return best._replace(stopped_by=stopped, iterations=sum(o.iterations for o in outs),
                         seconds=max(o.seconds for o in outs), improvements=sum(o.improvements for o in outs))
