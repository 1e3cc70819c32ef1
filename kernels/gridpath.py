"""Shortest 8-connected grid path from a cell to the nearest of a set of goal cells, in numba.

Dijkstra with the geometric step costs of scikit-image's ``MCP_Geometric`` on a unit cost
grid (1 along an axis, sqrt 2 diagonally), inside a square window, stopped at the first goal
it settles. Equal costs are settled first in, first out, and a cell keeps the first
predecessor that reached it at its final cost: one deterministic shortest path among the
equal ones (``MCP_Geometric`` may pick another of them).

>>> import numpy as np
>>> free = np.ones((3, 5), bool); free[:2, 2] = False
>>> goal = np.zeros((3, 5), bool); goal[0, 4] = True
>>> path, cost = nearest_goal_path(free, goal, 0, 0)
>>> path.tolist(), round(cost, 3)
([[0, 0], [1, 1], [2, 2], [1, 3], [0, 4]], 5.657)
"""
from __future__ import annotations

import heapq

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)
_SQRT2 = np.sqrt(2.0)


@nb.njit(**_JIT)
def nearest_goal_path(passable, goal, pr, pc):
    """(path int (n, 2) from (pr, pc) to the nearest goal cell, its cost); an empty path and
    inf when no goal is reachable through ``passable`` cells (bool (h, w), like ``goal``)."""
    h, w = passable.shape
    n = h * w
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    start = pr * w + pc
    dist[start] = 0.0
    heap = [(0.0, 0, start)]
    order = 1
    found = -1
    while heap:
        cost, _, node = heapq.heappop(heap)
        if done[node]:
            continue
        done[node] = True
        r, c = node // w, node % w
        if goal[r, c]:
            found = node
            break
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                if dr == 0 and dc == 0:
                    continue
                x, y = r + dr, c + dc
                if x < 0 or x >= h or y < 0 or y >= w or not passable[x, y]:
                    continue
                nxt = x * w + y
                if done[nxt]:
                    continue
                nd = cost + (_SQRT2 if dr != 0 and dc != 0 else 1.0)
                if nd < dist[nxt]:
                    dist[nxt] = nd
                    pred[nxt] = node
                    heapq.heappush(heap, (nd, order, nxt))
                    order += 1
    if found < 0:
        return np.empty((0, 2), dtype=np.int64), np.inf
    length = 1
    node = found
    while node != start:
        node = pred[node]
        length += 1
    path = np.empty((length, 2), dtype=np.int64)
    node = found
    for k in range(length - 1, -1, -1):
        path[k, 0] = node // w
        path[k, 1] = node % w
        node = pred[node]
    return path, dist[found]
