"""The exact visibility relation and the coverage certificate (the judge of every plan).

Exact definition (ALGORITHMS.md section 2): target cell q is visible from guard cell g iff
the distance between their centres is <= range and every cell whose interior the
centre-to-centre segment passes through is free (touching a corner only does not count).

``crossed_cells`` enumerates the crossed cells of one offset with exact integer arithmetic
(``offset_table``: of every offset in range), the reference of the tests. The windows of
``exact_window``, ``ExactSight`` and ``certify`` come from exact shadow casting
(``gridplan.kernels.shadow``): the same relation, a whole window in O(R^2) where testing each
cell's segment costs O(R^3); the tests hold it to ``crossed_cells`` and to the segment walk of
``gridplan.kernels.exact``. This module shares no code with the ray-casting kernel.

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

from gridplan.kernels.shadow import clear_seen, shadow_window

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
    """Exact visibility window (2R+1, 2R+1) of one guard, cells outside the map False (by exact
    shadow casting, ``gridplan.kernels.shadow``: the same relation as the segment test)."""
    free = np.asarray(free, bool)
    R = int(np.floor(range_px))
    H, W = free.shape
    gr, gc = int(guard_rc[0]), int(guard_rc[1])
    # only the guard's square, padded with blocked cells past the map (not the whole map)
    padded = np.zeros((2 * R + 3, 2 * R + 3), dtype=bool)
    r0, r1, c0, c1 = max(gr - R - 1, 0), min(gr + R + 2, H), max(gc - R - 1, 0), min(gc + R + 2, W)
    padded[r0 - gr + R + 1 : r1 - gr + R + 1, c0 - gc + R + 1 : c1 - gc + R + 1] = free[r0:r1, c0:c1]
    window = np.zeros((2 * R + 1, 2 * R + 1), dtype=bool)
    shadow_window(padded, R + 1, R + 1, _in_range(range_px), window)
    return window


@lru_cache(maxsize=8)
def _in_range(range_px: float) -> np.ndarray:
    R = int(np.floor(range_px))
    d = np.arange(-R, R + 1)
    mask = d[:, None] ** 2 + d[None, :] ** 2 <= range_px * range_px
    mask.setflags(write=False)
    return mask


class ExactSight:
    """The exact relation on one sight mask, prepared once (the mask padded with R + 1 blocked
    cells): :meth:`seen` answers, for one guard, which cells of a mask it sees.

    >>> sight = ExactSight(np.ones((3, 5), bool), 2.0)
    >>> sight.seen(np.ones((3, 5), bool), (1, 0)).tolist()
    [[0, 0], [0, 1], [1, 0], [1, 1], [1, 2], [2, 0], [2, 1]]
    """

    def __init__(self, free, range_px: float):
        self.free = np.asarray(free, bool)
        self.range_px = range_px
        self.R = int(np.floor(range_px))
        self.in_range = _in_range(range_px)
        self.padded = np.pad(self.free, self.R + 1, constant_values=False)
        self._window = np.zeros(self.in_range.shape, dtype=bool)

    def seen(self, todo: np.ndarray, guard_rc) -> np.ndarray:
        """(k, 2) cells of ``todo`` (bool (H, W)) within range of the cell ``guard_rc`` that it
        sees exactly, in row-major order."""
        R, (H, W) = self.R, todo.shape
        size = 2 * R + 1
        gr, gc = int(guard_rc[0]), int(guard_rc[1])
        r0, c0 = gr - R, gc - R
        rs, cs = max(r0, 0), max(c0, 0)
        re, ce = min(r0 + size, H), min(c0 + size, W)
        shadow_window(self.padded, gr + R + 1, gc + R + 1, self.in_range, self._window)
        local = np.zeros((size, size), dtype=bool)
        local[rs - r0 : re - r0, cs - c0 : ce - c0] = todo[rs:re, cs:ce]
        local &= self._window
        return np.argwhere(local) + (r0, c0)


@dataclass(frozen=True)
class Certificate:
    """What the exact definition says the guards see of the targets."""

    n_targets: int
    n_seen: int
    unseen_rc: np.ndarray  # (k, 2) target cells no guard sees

    @property
    def fraction(self) -> float:
        return 1.0 if self.n_targets == 0 else self.n_seen / self.n_targets


def certify(free, targets, guards_rc, range_px: float) -> Certificate:
    """Certify which target cells the guards see, by the exact definition: each guard's exact
    window (``gridplan.kernels.shadow``), computed once, clears the targets it holds.

    >>> free = np.ones((4, 4), bool)
    >>> certify(free, free, np.array([[1, 1]]), 5.0).fraction
    1.0
    """
    free = np.asarray(free, bool)
    targets = np.asarray(targets, bool) & free
    guards = np.asarray(guards_rc, dtype=np.int64).reshape(-1, 2)
    R = int(np.floor(range_px))
    H, W = free.shape
    todo = np.pad(targets, R + 1, constant_values=False)
    clear_seen(np.pad(free, R + 1, constant_values=False), todo, guards + (R + 1), _in_range(range_px))
    n_targets = int(np.count_nonzero(targets))
    unseen = np.argwhere(todo[R + 1 : R + 1 + H, R + 1 : R + 1 + W])
    return Certificate(n_targets, n_targets - len(unseen), unseen)
