"""Shortest collision-free grid path from a cell to the nearest guard, in a window around it.

BP's external-region rule needs "the guard nearest to p by path length and the shortest path
from it to p", but only the path's last straight segment. ``last_segment_to_nearest_guard``
runs Dijkstra (``gridplan.kernels.gridpath``, numba: 8-connected, diagonal cost sqrt 2, the
costs of scikit-image's ``MCP_Geometric`` that it replaced) from ``p`` over
configuration-space cells of a window, stops at the first guard settled, and string-pulls
the end: ``v(n-1)`` is the farthest cell along the path from ``p`` whose straight segment to
``p`` is free.

>>> import numpy as np
>>> cspace = np.ones((5, 7), bool); cspace[1:, 3] = False
>>> last_segment_to_nearest_guard(cspace, (4, 6), np.array([[4, 0]]), radius_px=6).tolist()
[1, 4]
"""
from __future__ import annotations

import numpy as np

from gridplan.kernels.exact import segments_from
from gridplan.kernels.gridpath import nearest_goal_path


def last_segment_to_nearest_guard(cspace: np.ndarray, p, guards_rc: np.ndarray, radius_px: int):
    """The vertex v(n-1) (int (2,), map cell) before ``p`` on the shortest path from the
    nearest guard (by path length, searched within ``radius_px`` of ``p``) to ``p``; None when
    no guard is reachable in that window or ``p`` is not in ``cspace``.

    The search runs first in a smaller window, twice the distance to the nearest guard as the
    crow flies: a path found there no longer than the window's half-size stays inside it, and
    so does every shorter one, so it is the answer of the full window too.
    """
    pr, pc = int(p[0]), int(p[1])
    if not cspace[pr, pc] or len(guards_rc) == 0:
        return None
    crow_px = float(np.sqrt((((np.asarray(guards_rc) - (pr, pc)) ** 2).sum(axis=1)).min()))
    small_px = int(np.ceil(2 * crow_px)) + 2
    if small_px < radius_px:
        found = _search(cspace, (pr, pc), guards_rc, small_px)
        if found is not None and found[1] <= small_px:
            return found[0]
    found = _search(cspace, (pr, pc), guards_rc, radius_px)
    return None if found is None else found[0]


def _search(cspace: np.ndarray, p, guards_rc: np.ndarray, radius_px: int):
    """(v(n-1), path length in cells) within the window of ``radius_px`` around ``p``, or None."""
    H, W = cspace.shape
    pr, pc = p
    r0, r1 = max(pr - radius_px, 0), min(pr + radius_px + 1, H)
    c0, c1 = max(pc - radius_px, 0), min(pc + radius_px + 1, W)
    # a C-ordered, writable copy: the array type grow_window and certify pass, so numba compiles
    # segment_free once
    local = cspace[r0:r1, c0:c1].copy()
    g = np.asarray(guards_rc, dtype=np.int64) - (r0, c0)
    inside = (g[:, 0] >= 0) & (g[:, 0] < r1 - r0) & (g[:, 1] >= 0) & (g[:, 1] < c1 - c0)
    g = g[inside]
    g = g[local[g[:, 0], g[:, 1]]] if len(g) else g
    if len(g) == 0:
        return None
    goal = np.zeros(local.shape, dtype=bool)
    goal[g[:, 0], g[:, 1]] = True
    path, cost = nearest_goal_path(local, goal, pr - r0, pc - c0)  # from p to the guard
    if len(path) == 0:
        return None
    if len(path) == 1:
        return path[0] + (r0, c0), float(cost)
    # the exact centre-to-centre test of every path cell from p (the crossed cells free; for
    # segments between cell centres the same relation as "stays in closed free cells", los)
    seen = segments_from(local, int(path[0, 0]), int(path[0, 1]), path[1:])
    blocked = np.flatnonzero(~seen)
    upto = len(seen) if len(blocked) == 0 else max(int(blocked[0]), 1)
    return path[upto] + (r0, c0), float(cost)
