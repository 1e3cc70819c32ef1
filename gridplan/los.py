"""Exact line of sight for many segments at once, in integer arithmetic.

Shared by the stages that need exact sight on the raster: the geodesic graph
(:mod:`gridplan.geodesic`), the exact certificate (:mod:`gridplan.certify`, which shares no
code with the JAX kernel), placement's path checks and the coarse planner. Public functions:
:func:`segments_free` (float cell coordinates) and, for many calls on one map,
:func:`pad_blocked` / :func:`pad_blocked_cone` once, then :func:`segments_free_doubled`.

Coordinates are *doubled* (row, col) integers so that both cell centres ``(2r+1, 2c+1)`` and
cell corners (lattice points) ``(2i, 2j)`` are exact. A segment is *free* when every point of
it lies in a closed free cell: it may cross the interior of free cells only, touch any corner
and run along an edge that has a free cell on at least one side. This is the visibility rule of
ALGORITHMS.md section 2 (touching a corner does not count), read for segments that end on
corners too.

The march steps along the major axis by unit columns (or rows); in each column the segment
meets at most two cells, found by exact floor/ceil. Where the cells ahead are clear it jumps
over them (Chebyshev clearance, or a forward cone of free cells), and pairs drop out at their
first blocked cell, so the cost is the number of near-wall columns walked up to the first wall,
not the full length.
"""
from __future__ import annotations

import cv2
import numpy as np


_FINISH_COLUMNS = 1 << 14  # the march's last few segments: all their columns in one batch


def _column_cells(flat, width, k, x0f, x1f, dy, den, base):
    """Skip values of the (at most two) cells that each segment meets in column k, and
    whether it runs along the grid line between them instead (then one free side suffices).

    float64 floor/ceil of integer ratios is exact here: numerators stay far below 2**53, and
    a ratio that is not an integer is at least 1/den away from one.
    """
    xa = np.maximum(2.0 * k, x0f)
    xb = np.minimum(2.0 * k + 2.0, x1f)
    na = base + (xa - x0f) * dy
    nb = base + (xb - x0f) * dy
    j_lo = np.floor(np.minimum(na, nb) / den)
    j_hi = np.ceil(np.maximum(na, nb) / den) - 1.0
    # j_lo..j_hi spans at most two rows; j_hi < j_lo: the segment lies on the grid line y = j_lo
    on_line = j_hi < j_lo
    cell_lo = ((j_lo + 1.0) * width + (k + 1.0)).astype(np.intp)
    s_lo = flat[cell_lo]
    s_hi = flat[np.where(on_line, cell_lo - width,
                         cell_lo + (j_hi - j_lo).astype(np.intp) * width)]
    bad = (np.maximum(s_lo, s_hi) == 0) | (~on_line & (np.minimum(s_lo, s_hi) == 0))
    return s_lo, s_hi, bad


def _march(skip_pad: np.ndarray, y0, x0, y1, x1) -> np.ndarray:
    """Free flags for x-major segments (|dx| >= |dy|, dx > 0) on a padded skip grid.

    ``skip_pad`` holds, per cell, 0 if blocked, else how many columns the march may advance
    from it unchecked (Chebyshev clearance - 1, or ``_cone_skip``; at least 1): every cell the
    segment can meet in those columns is free. Once few columns are left in all, they are
    checked in one batch, without skips.
    """
    n = y0.shape[0]
    ok = np.ones(n, dtype=bool)
    if n == 0:
        return ok
    flat = skip_pad.ravel()
    width = skip_pad.shape[1]
    seg = [(x0 // 2).astype(np.float64), ((x1 + 1) // 2 - 1).astype(np.float64),
           x0.astype(np.float64), x1.astype(np.float64), (y1 - y0).astype(np.float64),
           2.0 * (x1 - x0), y0 * (x1 - x0) * 1.0]  # k, k_last, x0, x1, dy, den, base
    active = np.arange(n)
    while active.size:
        left = seg[1] - seg[0] + 1
        if left.sum() <= _FINISH_COLUMNS:
            _finish(flat, width, ok, active, seg, left.astype(np.intp))
            break
        s_lo, s_hi, bad = _column_cells(flat, width, seg[0], *seg[2:])
        ok[active[bad]] = False
        seg[0] = seg[0] + np.maximum(s_lo, s_hi)  # each free cell's clear area covers the skip
        go = ~bad & (seg[0] <= seg[1])
        active = active[go]
        seg = [v[go] for v in seg]
    return ok


def _finish(flat, width, ok, active, seg, left):
    """Every remaining column of the active segments at once; clears their flags where a
    column is blocked."""
    which = np.repeat(np.arange(active.size), left)
    step = np.arange(which.size) - np.repeat(np.cumsum(left) - left, left)
    k = seg[0][which] + step
    _, _, bad = _column_cells(flat, width, k, *(v[which] for v in seg[2:]))
    ok[active[which[bad]]] = False


def segments_free_doubled(skip_pad: np.ndarray, skip_pad_t: np.ndarray,
                          a2: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """Free flags for segments ``a2[i] -> b2[i]`` given in doubled (row, col) integers.

    ``skip_pad``, ``skip_pad_t``: from :func:`pad_blocked`; the transpose serves the steep
    (row-major) segments.
    """
    a2 = np.asarray(a2, dtype=np.int64).reshape(-1, 2)
    b2 = np.asarray(b2, dtype=np.int64).reshape(-1, 2)
    dy = b2[:, 0] - a2[:, 0]
    dx = b2[:, 1] - a2[:, 1]
    ok = np.ones(a2.shape[0], dtype=bool)
    x_major = np.abs(dx) >= np.abs(dy)
    for mask, grid, (iy, ix) in ((x_major, skip_pad, (0, 1)), (~x_major, skip_pad_t, (1, 0))):
        idx = np.nonzero(mask & ((dx != 0) | (dy != 0)))[0]
        p, q = a2[idx], b2[idx]
        flip = q[:, ix] < p[:, ix]
        p, q = np.where(flip[:, None], q, p), np.where(flip[:, None], p, q)
        ok[idx] = _march(grid, p[:, iy], p[:, ix], q[:, iy], q[:, ix])
    # a zero-length segment is free when its point is: cell centres are checked by the caller
    return ok


def _cone_skip(grid: np.ndarray) -> np.ndarray:
    """Per cell of ``grid`` (bool, True free): 0 if blocked, else how many columns from its own
    a march may advance unchecked, at least 1.

    ``depth[r, c]``: the number of columns ``c + t`` (t = 0, 1, ...) whose rows
    ``r - 1 - t .. r + 1 + t`` are all free, a cone that holds every cell that an x-major
    segment through cell (r, c) or its row neighbour meets t columns on.
    """
    by_col = np.ascontiguousarray(grid.T)  # column c is row c here
    clear3 = by_col.copy()
    clear3[:, 1:-1] &= by_col[:, :-2] & by_col[:, 2:]
    clear3[:, [0, -1]] = False
    depth = np.zeros(by_col.shape, dtype=np.int32)
    ahead = np.zeros(by_col.shape[1], dtype=np.int32)
    for c in range(by_col.shape[0] - 1, -1, -1):
        low = ahead.copy()
        low[1:-1] = np.minimum(np.minimum(ahead[:-2], ahead[1:-1]), ahead[2:])
        ahead = np.where(clear3[c], low + 1, 0).astype(np.int32)
        depth[c] = ahead
    return np.where(grid, np.maximum(depth.T, 1), 0).astype(np.int32)


def _padded(free: np.ndarray) -> np.ndarray:
    padded = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    return padded


def pad_blocked(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The march's skip grid (see ``_march``) with a one-cell blocked border, and its
    contiguous transpose; skips from the Chebyshev clearance (cheap for small windows)."""
    padded = _padded(free)
    # OpenCV's two-pass chessboard transform: exact, the values of scipy's distance_transform_cdt, 3x faster
    clear = cv2.distanceTransform(padded.view(np.uint8), cv2.DIST_C, 3).astype(np.int32)
    skip = np.where(padded, np.maximum(clear - 1, 1), 0).astype(np.int32)
    return skip, np.ascontiguousarray(skip.T)


def pad_blocked_cone(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Like :func:`pad_blocked`, with longer skips (``_cone_skip``, never shorter), for one big
    batch of segments: a Python loop over the columns builds them."""
    padded = _padded(free)
    return _cone_skip(padded), _cone_skip(np.ascontiguousarray(padded.T))


def segments_free(free: np.ndarray, p_rc: np.ndarray, q_rc: np.ndarray) -> np.ndarray:
    """Whether each segment ``p_rc[i] -> q_rc[i]`` (float (row, col), cell centre = r + 0.5)
    stays in closed free cells of ``free``. Endpoints must be multiples of 0.5.

    >>> free = np.ones((3, 3), bool); free[1, 1] = False
    >>> segments_free(free, [[0.5, 0.5], [0.5, 0.5]], [[2.5, 2.5], [0.5, 2.5]]).tolist()
    [False, True]
    """
    p2 = np.rint(np.asarray(p_rc, dtype=float).reshape(-1, 2) * 2).astype(np.int64)
    q2 = np.rint(np.asarray(q_rc, dtype=float).reshape(-1, 2) * 2).astype(np.int64)
    skip, skip_t = pad_blocked(np.asarray(free, dtype=bool))
    ok = segments_free_doubled(skip, skip_t, p2, q2)
    # endpoints themselves: a point in the map and in a closed free cell
    for e in (p2, q2):
        rows = np.stack([(e[:, 0] - 1) // 2, e[:, 0] // 2])  # cells whose closure holds it
        cols = np.stack([(e[:, 1] - 1) // 2, e[:, 1] // 2])
        in_free = np.zeros(e.shape[0], dtype=bool)
        for r in rows:
            for c in cols:
                in_free |= skip[np.clip(r + 1, 0, skip.shape[0] - 1),
                                np.clip(c + 1, 0, skip.shape[1] - 1)] > 0
        ok &= in_free
    return ok
