"""Exact completion of a kernel window: the shadow-edge cells the ray fan misses.

The kernel never claims a hidden cell but misses some visible ones next to what it claims
(ALGORITHMS.md section 2). ``complete_window`` checks, by the exact relation, the free cells
in range that touch the claimed set (8-neighbours), adds those seen, and repeats from the
new ones; the result is still a subset of the exact window. Without it the missed cells stay
uncovered as crumbs and each costs an RDS step of its own.

>>> import numpy as np
>>> centre_only = np.zeros((7, 7), bool); centre_only[3, 3] = True
>>> int(complete_window(pad_free(np.ones((5, 5), bool), 3.0), (2, 2), centre_only, 3.0).sum())
25
"""
from __future__ import annotations

import cv2
import numpy as np

from gridplan.certify import _in_range, offset_table
from gridplan.kernels.exact import grow_window

_EIGHT = np.ones((3, 3), dtype=np.uint8)


def pad_free(free: np.ndarray, range_px: float) -> np.ndarray:
    """``free`` padded with R + 1 blocked cells, the layout ``complete_window`` reads."""
    return np.pad(np.asarray(free, bool), int(np.floor(range_px)) + 1, constant_values=False)


def exact_seen(padded_free: np.ndarray, guard_rc, offsets_rc: np.ndarray, range_px: float) -> np.ndarray:
    """Exact visibility from ``guard_rc`` (map cell) of the window offsets ``offsets_rc``
    (int (n, 2), relative to the guard, all within range): bool (n,)."""
    table = offset_table(range_px)
    R = table.radius_px
    rows = table.index[offsets_rc[:, 0] + R, offsets_rc[:, 1] + R]
    L = int(table.lengths[rows].max()) if len(rows) else 0
    cells = table.cells[rows, :L].astype(np.int64)
    r = cells[..., 0] + (int(guard_rc[0]) + R + 1)
    c = cells[..., 1] + (int(guard_rc[1]) + R + 1)
    return padded_free[r, c].all(axis=1)


def complete_window(padded_free: np.ndarray, guard_rc, window: np.ndarray, range_px: float) -> np.ndarray:
    """``window`` (centred on ``guard_rc``, a subset of the exact window) grown by the
    exactly-visible cells connected to it; ``padded_free`` from ``pad_free``.

    A breadth-first search in numba (``gridplan.kernels.exact.grow_window``) that tests each
    free cell in range next to the growing window once, by the exact segment walk: the same
    cells as growing ring by ring (``complete_window_rings``), at a tenth of the cost."""
    R = int(np.floor(range_px))
    g = np.asarray(guard_rc, dtype=np.int64)
    allowed = padded_free[g[0] + 1 : g[0] + 2 * R + 2, g[1] + 1 : g[1] + 2 * R + 2] & _in_range(range_px)
    out = np.array(window, dtype=bool, copy=True)
    grow_window(padded_free, int(g[0]) + R + 1, int(g[1]) + R + 1, out, allowed)
    return out


def complete_window_rings(padded_free: np.ndarray, guard_rc, window: np.ndarray, range_px: float) -> np.ndarray:
    """``complete_window`` ring by ring with the offset table (the reference in the tests)."""
    table = offset_table(range_px)
    R = table.radius_px
    g = np.asarray(guard_rc, dtype=np.int64)
    local_free = padded_free[g[0] + 1 : g[0] + 2 * R + 2, g[1] + 1 : g[1] + 2 * R + 2] & (table.index >= 0)
    window = window.copy()
    tried = window.copy()
    front = window
    while True:
        ring = cv2.dilate(front.view(np.uint8), _EIGHT).view(bool) & local_free & ~tried
        if not ring.any():
            return window
        tried |= ring
        offsets = np.argwhere(ring) - R
        seen = exact_seen(padded_free, g, offsets, range_px)
        front = np.zeros_like(window)
        front[tuple((offsets[seen] + R).T)] = True
        window |= front
