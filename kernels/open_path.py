"""numba: 2-opt and Or-opt of one open path ``[start, g_1 .. g_k, end]`` with both ends fixed
(``gridplan.routing.open_routes``; the re-plan's routes run from a robot's position to its dock).

2-opt: the best reversal of ``p[i..j]`` (``1 <= i < j <= k``) while one shortens the path.
Or-opt pass: each segment of 1, 2, 3 guards, left to right, moved to the cheapest gap of the
rest of the path (as it is, or reversed; ties to the first gap, as it is before reversed) when
that shortens the path. Costs: any (n, n) float64 matrix, symmetric for 2-opt to be exact.

>>> import numpy as np
>>> xy = np.array([[0., 0], [10, 0], [6, 0], [4, 0], [8, 0]])
>>> c = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
>>> improve_path(np.array([0, 2, 3, 4, 1]), c, 1e-9).tolist()
[0, 3, 2, 4, 1]
"""
from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)


@nb.njit(**_JIT)
def two_opt_path(p, cost, tol):
    """In place: best-improvement 2-opt of the open path ``p`` until no reversal helps."""
    n = p.shape[0]
    while True:
        best, bi, bj = -tol, -1, -1
        for i in range(1, n - 2):
            a, b = p[i - 1], p[i]
            ab = cost[a, b]
            for j in range(i + 1, n - 1):
                c, d = p[j], p[j + 1]
                delta = cost[a, c] + cost[b, d] - ab - cost[c, d]
                if delta < best:
                    best, bi, bj = delta, i, j
        if bi < 0:
            return p
        lo, hi = bi, bj
        while lo < hi:
            p[lo], p[hi] = p[hi], p[lo]
            lo += 1
            hi -= 1


@nb.njit(**_JIT)
def _rest(p, i, size, t):
    """Point ``t`` of ``p`` with ``p[i : i + size]`` taken out."""
    return p[t] if t < i else p[t + size]


@nb.njit(**_JIT)
def or_opt_pass(p, cost, tol):
    """One Or-opt pass (module text); returns ``(path, moved)`` (a new array when moved)."""
    moved = False
    for size in range(1, 4):
        i = 1
        while i + size <= p.shape[0] - 1:
            s0, s1 = p[i], p[i + size - 1]
            prev, nxt = p[i - 1], p[i + size]
            gain = cost[prev, s0] + cost[s1, nxt] - cost[prev, nxt]
            gaps = p.shape[0] - size - 1
            best, bt, bway = np.inf, -1, 0
            for way in range(2):
                first, last = (s0, s1) if way == 0 else (s1, s0)
                for t in range(gaps):
                    if way == 0 and t == i - 1:
                        continue                      # its own place
                    u, v = _rest(p, i, size, t), _rest(p, i, size, t + 1)
                    ins = cost[u, first] + cost[last, v] - cost[u, v]
                    if ins < best:
                        best, bt, bway = ins, t, way
            if best < gain - tol:
                out = np.empty_like(p)
                k = 0
                for t in range(bt + 1):
                    out[k] = _rest(p, i, size, t)
                    k += 1
                for s in range(size):
                    out[k] = p[i + s] if bway == 0 else p[i + size - 1 - s]
                    k += 1
                for t in range(bt + 1, gaps + 1):
                    out[k] = _rest(p, i, size, t)
                    k += 1
                p = out
                moved = True
            else:
                i += 1
    return p, moved


@nb.njit(**_JIT)
def improve_path(p, cost, tol):
    """2-opt and Or-opt passes on a copy of ``p`` until neither shortens it."""
    p = p.copy()
    while True:
        p = two_opt_path(p, cost, tol)
        p, moved = or_opt_pass(p, cost, tol)
        if not moved:
            return p
