"""Convex corners of the blocked region: where shortest paths among obstacles may bend.

A lattice point ``(i, j)`` (the corner shared by cells ``(i-1..i, j-1..j)``) is a *corner* when
exactly one of its four cells is blocked (a convex obstacle corner) or two diagonal ones are (a
pinch, which 8-connected free space passes through). Outside the map counts as blocked.
Shortest paths in the union of closed free cells bend only at such points.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Corners:
    """Corner lattice points ``ij`` (int (K, 2)) and, per corner, the (row, col) signs of its
    single blocked cell ``quadrant`` (int8 (K, 2); ``(0, 0)`` for a pinch)."""

    ij: np.ndarray
    quadrant: np.ndarray


def find_corners(free: np.ndarray) -> Corners:
    """All corners of ``free``.

    >>> free = np.ones((3, 3), bool); free[1, 1] = False
    >>> find_corners(free).ij.tolist()
    [[1, 1], [1, 2], [2, 1], [2, 2]]
    """
    blocked = np.ones((free.shape[0] + 2, free.shape[1] + 2), dtype=bool)
    blocked[1:-1, 1:-1] = ~free
    nw, ne = blocked[:-1, :-1], blocked[:-1, 1:]
    sw, se = blocked[1:, :-1], blocked[1:, 1:]
    count = nw.astype(np.int8) + ne + sw + se
    convex = count == 1
    pinch = (count == 2) & (nw == se)
    i, j = np.nonzero(convex | pinch)
    qy = np.where(nw[i, j] | ne[i, j], -1, 1).astype(np.int8)
    qx = np.where(nw[i, j] | sw[i, j], -1, 1).astype(np.int8)
    is_pinch = pinch[i, j]
    quadrant = np.where(is_pinch[:, None], 0, np.stack([qy, qx], axis=1)).astype(np.int8)
    return Corners(np.stack([i, j], axis=1).astype(np.int64), quadrant)
