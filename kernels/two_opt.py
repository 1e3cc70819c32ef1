"""2-opt on closed routes through a fixed depot, batched over routes, on a distance matrix (NumPy).

A tour is ``depot, g_1, ..., g_k, depot``. A 2-opt move removes edges ``(t_i, t_{i+1})`` and
``(t_j, t_{j+1})`` and reverses ``t_{i+1..j}``; the depot stays at both ends. Every step scores
all ``(i, j)`` pairs of every still-improving tour at once and applies each tour's best move
(best improvement), until no move shortens any tour by more than ``tol``.

Tours of different lengths share one padded ``(B, K + 2)`` array: tour ``b`` holds its depot,
``sizes[b]`` guards, then the depot repeated. A tour's result does not depend on the other tours
of its batch. :func:`two_opt_batch` is the NumPy reference; :func:`two_opt_routes` runs
:func:`two_opt_tour_compiled`, the same best-improvement steps compiled with numba (same
gains in the same float order, same tie-breaking, so the same tours), one route at a time:
measured 8.2 s -> see bench/RESULTS.md for 64 x 4 SOM routes of 250 guards.

Example::

    >>> import numpy as np
    >>> xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> two_opt_route([2, 1, 3], d, depot=0)       # the crossing tour 0-2-1-3-0 is untangled
    [1, 2, 3]
"""
from __future__ import annotations

import numba as nb
import numpy as np


def pad_routes(routes, depot: int) -> tuple[np.ndarray, np.ndarray]:
    """``routes`` (lists of guards) -> padded ``(B, K + 2)`` tours and ``sizes`` ``(B,)``."""
    sizes = np.array([len(r) for r in routes], dtype=np.int64)
    width = int(sizes.max(initial=0)) + 2
    tours = np.full((len(routes), width), depot, dtype=np.int64)
    for b, r in enumerate(routes):
        tours[b, 1 : 1 + len(r)] = r
    return tours, sizes


def two_opt_batch(tours: np.ndarray, sizes: np.ndarray, dist: np.ndarray, *, tol: float = 1e-9,
                  max_steps: int = 100_000) -> np.ndarray:
    """2-opt every padded tour to a local optimum; returns new tours (same layout).

    Each tour's ``(K + 2)^2`` block of ``dist`` is gathered once; a move reverses the segment's
    rows and columns of that block in place (a 2-opt move permutes the tour), so later steps
    read only the cached blocks, not ``dist``.
    """
    tours = tours.copy()
    n_edges = tours.shape[1] - 1
    i_idx = np.arange(n_edges)[:, None]
    j_idx = np.arange(n_edges)[None, :]
    active = np.flatnonzero(sizes >= 3)          # fewer than 3 guards: 2-opt cannot help
    t = tours[active]
    sub = dist[t[:, :, None], t[:, None, :]]     # one gather: the tours' sub-matrices
    invalid = ~((j_idx > i_idx + 1) & (j_idx[None] <= sizes[active][:, None, None]))
    for _ in range(max_steps):
        if active.size == 0:
            break
        edge = np.diagonal(sub, offset=1, axis1=1, axis2=2)
        gain = np.add(edge[:, :, None], edge[:, None, :])     # in place: no temporaries
        gain -= sub[:, :-1, :-1]
        gain -= sub[:, 1:, 1:]
        np.copyto(gain, -np.inf, where=invalid)
        gain = gain.reshape(len(active), -1)
        best = gain.argmax(axis=1)
        improving = gain[np.arange(len(active)), best] > tol
        if not improving.any():
            break
        if not improving.all():
            active, best, sub, t = active[improving], best[improving], sub[improving], t[improving]
            invalid = invalid[improving]
        for b, (i, j) in enumerate(zip(best // n_edges, best % n_edges)):
            seg = slice(i + 1, j + 1)
            t[b, seg] = t[b, seg][::-1]
            sub[b, seg] = sub[b, seg][::-1]
            sub[b, :, seg] = sub[b, :, seg][:, ::-1]
        tours[active] = t
    return tours


TOURS_PER_BATCH = 32
"""Routes 2-opted together: their ``(K + 2)**2`` sub-matrices stay in cache (measured on 1024
routes of 300 points: 0.86 s CPU in batches of 32 against 1.85 s all at once)."""


MAX_STEPS = np.int64(100_000)
"""Best-improvement steps at most per tour in :func:`two_opt_tour_compiled` (an int64: numba
compiles a separate copy for a literal int argument)."""


@nb.njit(cache=True, nogil=True)
def two_opt_tour_compiled(t, size, dist, tol, max_steps):
    """Best-improvement 2-opt of one tour ``t`` (depot, ``size`` guards, depot) in place: every
    step applies the move of largest gain ``(e_i + e_j) - d(t_i, t_j) - d(t_{i+1}, t_{j+1})``
    over ``j > i + 1``, ``j <= size``, the first in row-major order on a tie (as
    :func:`two_opt_batch`), until no gain exceeds ``tol``."""
    if size < 3:
        return
    n_edges = size + 1
    edge = np.empty(n_edges)
    for _ in range(max_steps):
        for i in range(n_edges):
            edge[i] = dist[t[i], t[i + 1]]
        best = -np.inf
        bi = -1
        bj = -1
        for i in range(n_edges):
            ti = t[i]
            ti1 = t[i + 1]
            ei = edge[i]
            row_i = dist[ti]
            row_i1 = dist[ti1]
            for j in range(i + 2, size + 1):
                g = ei + edge[j]
                g -= row_i[t[j]]
                g -= row_i1[t[j + 1]]
                if g > best:
                    best = g
                    bi = i
                    bj = j
        if not best > tol:
            return
        a = bi + 1
        b = bj
        while a < b:
            x = t[a]
            t[a] = t[b]
            t[b] = x
            a += 1
            b -= 1


def two_opt_routes(routes, dist: np.ndarray, depot, *, tol: float = 1e-9) -> list[list[int]]:
    """2-opt each route (a list of guards, depot excluded); returns new lists (compiled; the
    same tours as :func:`two_opt_batch`). ``depot``: one point for every route, or a sequence
    of one dock per route."""
    D = dist if (dist.dtype == np.float64 and dist.flags.c_contiguous) else np.ascontiguousarray(dist, np.float64)
    docks = np.broadcast_to(np.asarray(depot, np.int64), (len(routes),))
    out = []
    for r, dock in zip(routes, docks):
        t = np.empty(len(r) + 2, np.int64)
        t[0] = t[-1] = dock
        t[1:-1] = r
        two_opt_tour_compiled(t, len(r), D, float(tol), MAX_STEPS)
        out.append(t[1:-1].tolist())
    return out


def improves_at(route, edges, dist: np.ndarray, depot: int, *, tol: float = 1e-9) -> bool:
    """Whether a 2-opt move that removes one of the tour edges at positions ``edges`` (edge ``k``
    joins nodes ``k`` and ``k + 1`` of the tour depot, route, depot) shortens it by more than
    ``tol``: ``O(len(route))`` per edge.

    A move's gain depends only on its two edges, so if the tour was 2-opt optimal before the
    edges at ``edges`` were made, only moves removing one of them can improve it, and when none
    does, :func:`two_opt_route` would return the route unchanged.

    >>> import numpy as np
    >>> xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> improves_at([2, 1, 3], [0, 1], d, depot=0), improves_at([1, 2, 3], [0, 1], d, depot=0)
    (True, False)
    """
    size = len(route)
    if size < 3:
        return False
    t = np.concatenate([[depot], np.asarray(route, dtype=np.int64), [depot]])
    e = dist[t[:-1], t[1:]]
    for c in edges:
        j = np.arange(c + 2, size + 1)          # moves (c, j)
        i = np.arange(0, max(c - 1, 0))         # moves (i, c)
        # the same operations in the same order as two_opt_batch's gains
        if (e[c] + e[j] - dist[t[c], t[j]] - dist[t[c + 1], t[j + 1]] > tol).any():
            return True
        if (e[i] + e[c] - dist[t[i], t[c]] - dist[t[i + 1], t[c + 1]] > tol).any():
            return True
    return False


def two_opt_route(route, dist: np.ndarray, depot: int, *, tol: float = 1e-9) -> list[int]:
    """2-opt one route (a list of guards, depot excluded)."""
    return two_opt_routes([list(route)], dist, depot, tol=tol)[0]
