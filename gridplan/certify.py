"""The exact visibility relation and the coverage certificate (the judge of every plan).

Exact definition (ALGORITHMS.md section 2): target cell q is visible from guard cell g iff
the distance between their centres is <= range and every cell whose interior the
centre-to-centre segment passes through is free (touching a corner only does not count).

The crossed cells depend only on the offset q - g, so they are enumerated once per offset,
with exact integer arithmetic, and then checked by table look-up (``exact_window``); the
certificate walks the same cells one segment at a time in numba, stopping at the first
blocked one (``gridplan.kernels.exact``), or marches (``gridplan.los``) from a window radius
of ``MARCH_MIN_RADIUS_PX``. This module shares no code with the ray-casting kernel.

>>> import numpy as np
>>> free = np.ones((3, 3), bool); free[1, 1] = False
>>> bool(exact_visible(free, (0, 0), (2, 2), 5.0)), bool(exact_visible(free, (0, 0), (0, 2), 5.0))
(False, True)
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from gridplan.kernels.exact import segments_from
from gridplan.los import pad_blocked, segments_free_doubled

log = logging.getLogger(__name__)


def crossed_cells(dr: int, dc: int) -> np.ndarray:
    """Offsets of the cells whose interior the segment from centre (0, 0) to centre (dr, dc)
    passes through, start and end cells included, in order (int (L, 2)).

    The segment crosses the grid line between columns at parameters t = (2k - 1) / (2|dc|),
    k = 1..|dc|, and between rows at t = (2k - 1) / (2|dr|). Scaled by 2|dr||dc| these are
    integers, so coinciding crossings (through a corner) are merged exactly; the cell between
    two consecutive crossings is the one holding the midpoint of that stretch.

    >>> crossed_cells(1, 1).tolist()
    [[0, 0], [1, 1]]
    >>> crossed_cells(0, 2).tolist()
    [[0, 0], [0, 1], [0, 2]]
    """
    adr, adc = abs(dr), abs(dc)
    scale = 2 * max(adr, 1) * max(adc, 1)
    ts = [0, scale]
    if adc:
        ts += [(2 * k - 1) * scale // (2 * adc) for k in range(1, adc + 1)]
    if adr:
        ts += [(2 * k - 1) * scale // (2 * adr) for k in range(1, adr + 1)]
    ts = np.unique(np.array(ts, dtype=np.int64))
    mid = (ts[:-1] + ts[1:]) / (2.0 * scale)
    rows = np.floor(0.5 + mid * dr).astype(np.int64)
    cols = np.floor(0.5 + mid * dc).astype(np.int64)
    return np.stack([rows, cols], axis=1)


@dataclass(frozen=True)
class OffsetTable:
    """All offsets within a range and, per offset, its crossed cells padded with (0, 0).

    ``index[dr + R, dc + R]`` is the row of offset (dr, dc) in ``cells``, or -1 when the
    offset is out of range.
    """

    radius_px: int
    index: np.ndarray
    cells: np.ndarray  # (n_offsets, L, 2) int16
    lengths: np.ndarray  # (n_offsets,) number of crossed cells


@lru_cache(maxsize=8)
def offset_table(range_px: float) -> OffsetTable:
    """The crossed cells of every offset of length <= range_px (cached per range).

    Offsets with 0 <= dc <= dr are enumerated; the other seven octants are their mirror
    images (swapping or negating coordinates maps crossed cells onto crossed cells).
    """
    R = int(np.floor(range_px))
    index = -np.ones((2 * R + 1, 2 * R + 1), dtype=np.int64)
    lists = []
    for dr in range(0, R + 1):
        for dc in range(0, dr + 1):
            if dr * dr + dc * dc > range_px * range_px:
                continue
            base = crossed_cells(dr, dc)
            for sr, sc, swap in _SYMMETRIES:
                cells = base[:, ::-1] if swap else base
                r, c = (dc, dr) if swap else (dr, dc)
                r, c = sr * r, sc * c
                if index[r + R, c + R] < 0:
                    index[r + R, c + R] = len(lists)
                    lists.append(cells * np.array([sr, sc]))
    L = max(len(c) for c in lists)
    cells = np.zeros((len(lists), L, 2), dtype=np.int16)
    for i, c in enumerate(lists):
        cells[i, : len(c)] = c
    lengths = np.array([len(c) for c in lists])
    return OffsetTable(R, index, cells, lengths)


_SYMMETRIES = [(sr, sc, swap) for swap in (False, True) for sr in (1, -1) for sc in (1, -1)]


def exact_visible(free: np.ndarray, guard_rc, target_rc, range_px: float) -> bool:
    """Whether target_rc is visible from guard_rc under the exact definition."""
    (gr, gc), (tr, tc) = guard_rc, target_rc
    dr, dc = tr - gr, tc - gc
    if dr * dr + dc * dc > range_px * range_px:
        return False
    cells = crossed_cells(dr, dc) + np.array([gr, gc])
    H, W = free.shape
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < H) & (cells[:, 1] >= 0) & (cells[:, 1] < W)
    return bool(inside.all() and free[cells[:, 0], cells[:, 1]].all())


def exact_window(free: np.ndarray, guard_rc, range_px: float) -> np.ndarray:
    """Exact visibility window (2R+1, 2R+1) of one guard, cells outside the map False."""
    if int(np.floor(range_px)) >= MARCH_MIN_RADIUS_PX:
        return _march_window(np.asarray(free, bool), guard_rc, range_px)
    table = offset_table(range_px)
    R = table.radius_px
    free = np.asarray(free, bool)
    H, W = free.shape
    gr, gc = int(guard_rc[0]), int(guard_rc[1])
    # only the guard's square, padded with blocked cells past the map (not the whole map)
    padded = np.zeros((2 * R + 3, 2 * R + 3), dtype=bool)
    r0, r1, c0, c1 = max(gr - R - 1, 0), min(gr + R + 2, H), max(gc - R - 1, 0), min(gc + R + 2, W)
    padded[r0 - gr + R + 1 : r1 - gr + R + 1, c0 - gc + R + 1 : c1 - gc + R + 1] = free[r0:r1, c0:c1]
    flat_offsets = _flat_offsets(table, padded.shape[1])
    g_flat = (R + 1) * padded.shape[1] + R + 1
    in_range = np.flatnonzero(table.index.ravel() >= 0)
    window = np.zeros((2 * R + 1) ** 2, dtype=bool)
    window[in_range] = _check_offsets(padded.ravel(), g_flat, table, flat_offsets, in_range)
    return window.reshape(2 * R + 1, 2 * R + 1)


def _flat_offsets(table: OffsetTable, padded_width: int) -> np.ndarray:
    """The crossed cells of every offset as flat offsets into a map of the given width (int32:
    half the memory of int64; |offset| <= (R + 1) * (width + 1) fits for any map we accept)."""
    R = table.radius_px
    if (R + 1) * (padded_width + 1) >= 2 ** 31:
        return table.cells[..., 0].astype(np.int64) * padded_width + table.cells[..., 1]
    key = (id(table), int(padded_width))
    if key not in _FLAT_CACHE:
        while len(_FLAT_CACHE) >= 2:
            _FLAT_CACHE.pop(next(iter(_FLAT_CACHE)))
        flat = table.cells[..., 0].astype(np.int32) * np.int32(padded_width)
        flat += table.cells[..., 1]
        _FLAT_CACHE[key] = (table, flat)  # the table is held so that its id stays unique
    return _FLAT_CACHE[key][1]


_FLAT_CACHE: dict = {}


def _check_offsets(padded_flat, g_flat, table, flat_offsets, window_idx) -> np.ndarray:
    """Exact test of window cells (flat indices into the (2R+1)^2 window) seen from g_flat."""
    rows = table.index.ravel()[window_idx]
    out = np.empty(len(rows), dtype=bool)
    # chunks of offsets of similar length, each trimmed to its longest crossed list
    order = np.argsort(table.lengths[rows], kind="stable")
    for start in range(0, len(order), 4096):
        sel = order[start : start + 4096]
        L = int(table.lengths[rows[sel]].max())
        out[sel] = padded_flat[g_flat + flat_offsets[rows[sel], :L]].all(axis=1)
    return out


# From this window radius on, segments are checked by an exact integer march
# (``gridplan.los``) instead of the offset table, whose memory grows as R^3 (~0.5 GB at 300).
# For centre-to-centre segments "every point in a closed free cell" (the march) is the same
# relation as "every cell whose interior the segment crosses is free": such a segment never runs
# along a grid line, so each point on one is on a line it crosses between two crossed cells.
MARCH_MIN_RADIUS_PX = 150


@lru_cache(maxsize=8)
def _in_range(range_px: float) -> np.ndarray:
    R = int(np.floor(range_px))
    d = np.arange(-R, R + 1)
    mask = d[:, None] ** 2 + d[None, :] ** 2 <= range_px * range_px
    mask.setflags(write=False)
    return mask


def _march_seen(skip, skip_t, guard_rc, targets_rc) -> np.ndarray:
    """Exact visibility of free target cells from a free guard cell, by the segment march."""
    targets_rc = np.asarray(targets_rc, dtype=np.int64).reshape(-1, 2)
    a2 = np.repeat(2 * np.asarray(guard_rc, dtype=np.int64).reshape(1, 2) + 1, len(targets_rc), axis=0)
    return segments_free_doubled(skip, skip_t, a2, 2 * targets_rc + 1)


def _march_window(free: np.ndarray, guard_rc, range_px: float) -> np.ndarray:
    R = int(np.floor(range_px))
    H, W = free.shape
    gr, gc = int(guard_rc[0]), int(guard_rc[1])
    window = np.zeros((2 * R + 1, 2 * R + 1), dtype=bool)
    if not free[gr, gc]:
        return window
    r0, r1, c0, c1 = max(gr - R - 1, 0), min(gr + R + 2, H), max(gc - R - 1, 0), min(gc + R + 2, W)
    local = free[r0:r1, c0:c1]  # a segment within range never leaves the guard's square
    skip, skip_t = pad_blocked(local)
    cand = np.zeros_like(window)
    rs, cs = slice(max(gr - R, 0), min(gr + R + 1, H)), slice(max(gc - R, 0), min(gc + R + 1, W))
    cand[rs.start - gr + R : rs.stop - gr + R, cs.start - gc + R : cs.stop - gc + R] = free[rs, cs]
    cand &= _in_range(range_px)
    cells = np.argwhere(cand)
    seen = _march_seen(skip, skip_t, (gr - r0, gc - c0), cells + (gr - R - r0, gc - R - c0))
    window[tuple(cells[seen].T)] = True
    return window


class ExactSight:
    """The exact relation on one sight mask, prepared once (the padded mask, or the segment
    march's tables from ``MARCH_MIN_RADIUS_PX`` on): :meth:`seen` answers, for one guard, which
    cells of a mask it sees.

    >>> sight = ExactSight(np.ones((3, 5), bool), 2.0)
    >>> sight.seen(np.ones((3, 5), bool), (1, 0)).tolist()
    [[0, 0], [0, 1], [1, 0], [1, 1], [1, 2], [2, 0], [2, 1]]
    """

    def __init__(self, free, range_px: float):
        self.free = np.asarray(free, bool)
        self.range_px = range_px
        self.R = int(np.floor(range_px))
        self.in_range = _in_range(range_px)
        if self.R >= MARCH_MIN_RADIUS_PX:  # segment march: no O(R^3) offset table
            self.skip, self.skip_t = pad_blocked(self.free)
        else:
            self.padded = np.pad(self.free, self.R + 1, constant_values=False)

    def seen(self, todo: np.ndarray, guard_rc, claims: np.ndarray | None = None) -> np.ndarray:
        """(k, 2) cells of ``todo`` (bool (H, W), free cells) within range of the free cell
        ``guard_rc`` that it sees exactly, in row-major order; ``claims`` ((2R+1, 2R+1) bool
        about the guard) keeps only the cells it marks."""
        R, (H, W) = self.R, todo.shape
        size = 2 * R + 1
        gr, gc = int(guard_rc[0]), int(guard_rc[1])
        r0, c0 = gr - R, gc - R
        rs, cs = max(r0, 0), max(c0, 0)
        re, ce = min(r0 + size, H), min(c0 + size, W)
        local = np.zeros((size, size), dtype=bool)
        local[rs - r0 : re - r0, cs - c0 : ce - c0] = todo[rs:re, cs:ce]
        local &= self.in_range if claims is None else claims & self.in_range
        flat = np.flatnonzero(local.ravel())
        if len(flat) == 0:
            return np.zeros((0, 2), np.int64)
        if R >= MARCH_MIN_RADIUS_PX:
            seen = _march_seen(self.skip, self.skip_t, (gr, gc), np.stack([r0 + flat // size, c0 + flat % size], 1))
        else:
            seen = segments_from(self.padded, gr + R + 1, gc + R + 1,
                                 np.stack([gr + 1 + flat // size, gc + 1 + flat % size], 1))
        hit = flat[seen]
        return np.stack([r0 + hit // size, c0 + hit % size], axis=1)


@dataclass(frozen=True)
class Certificate:
    """What the exact definition says the guards see of the targets."""

    n_targets: int
    n_seen: int
    unseen_rc: np.ndarray  # (k, 2) target cells no guard sees

    @property
    def fraction(self) -> float:
        return 1.0 if self.n_targets == 0 else self.n_seen / self.n_targets


def certify(free, targets, guards_rc, range_px: float, *, claimed_windows=None) -> Certificate:
    """Certify which target cells the guards see, by the exact definition.

    ``claimed_windows`` (optional, (n, 2R+1, 2R+1) bool, e.g. from the fast kernel) says which
    guard to try first for each target; every target is then checked exactly, first against
    a guard that claims it and, failing that, against every guard in range.

    >>> free = np.ones((4, 4), bool)
    >>> certify(free, free, np.array([[1, 1]]), 5.0).fraction
    1.0
    """
    free = np.asarray(free, bool)
    targets = np.asarray(targets, bool) & free
    guards = np.asarray(guards_rc, dtype=np.int64).reshape(-1, 2)
    sight = ExactSight(free, range_px)
    todo = targets.copy()

    def sweep(claims_of):
        for i, guard in enumerate(guards):
            hit = sight.seen(todo, guard, claims_of(i))
            todo[hit[:, 0], hit[:, 1]] = False

    if claimed_windows is not None:
        sweep(lambda i: claimed_windows[i])
    sweep(lambda i: None)
    n_targets = int(targets.sum())
    unseen = np.argwhere(todo)
    return Certificate(n_targets, n_targets - len(unseen), unseen)
