"""The exact visibility relation, a whole window at a time: exact shadow casting in numba.

The relation is the certificate's (``gridplan.certify``): target q is seen from guard g iff
every cell whose interior the centre-to-centre segment passes through is free. In the quarter
of the window where rows grow fastest (q - g = (j, c), 0 < j, |c| <= j) the segment crosses
rows 1 .. j-1 whole and, in rows 0 and j, only the end cells; it passes through the interior
of blocked cell (i, b) of such a row iff its slope c / j lies in the *open* interval of slopes
that the open square (i, b) spans from g's centre: between the least and the greatest of
(2b +- 1) / (2i +- 1). So, row by row outward, a cell is seen iff it is free and its slope lies
in none of the open intervals of the blocked cells of the rows before it. The intervals are
kept merged (two are merged only when they overlap: a slope where two just touch stays lit,
the pass through a corner) and compared as exact integer fractions. The other three quarters
are the same walk with rows and columns swapped or negated (symmetries of the relation).

Each window costs O(R^2) and stops early once a quarter is all in shadow, where testing every
cell's segment costs O(R^3). ``tests/test_certify.py`` checks it against the segment walk.

>>> import numpy as np
>>> free = np.ones((3, 3), bool); free[1, 1] = False
>>> out = np.zeros((5, 5), bool)
>>> shadow_window(np.pad(free, 2), 2, 2, np.ones((5, 5), bool), out); out[2:, 2:].astype(int).tolist()
[[1, 1, 1], [1, 0, 0], [1, 0, 0]]
"""
from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)


@nb.njit(**_JIT)
def _quarter(padded, pr, pc, swap, sign, half, target, clear, out, lo, hi, new_lo, new_hi):
    """One quarter of the window (see the module docstring): ``swap`` exchanges rows and
    columns, ``sign`` (+1 / -1) the direction of the major axis; ``half[j]``: the offsets
    (j, c) within range are |c| <= half[j]. Only cells True in ``target`` (the layout of
    ``padded``) are tested; one seen is set False there (``clear``) or True in ``out``.
    lo/hi, new_lo/new_hi: scratch (n, 2) int64 arrays of (numerator, denominator) fractions,
    denominators > 0."""
    R = half.shape[0] - 1
    n = 0  # merged shadow intervals, sorted, none overlapping
    for j in range(1, R + 1):
        # 1. the cells of row j: seen iff free and their slope c / j is in no interval
        k = 0
        w = min(j, half[j])
        for c in range(-w, w + 1):
            r, q = (pr + c, pc + sign * j) if swap else (pr + sign * j, pc + c)
            if not target[r, q] or not padded[r, q]:
                continue
            # skip the intervals that end at or before c / j (hi <= c / j)
            while k < n and hi[k, 0] * j <= c * hi[k, 1]:
                k += 1
            if k < n and lo[k, 0] * j < c * lo[k, 1]:
                continue  # lo < c / j < hi: in shadow
            if clear:
                target[r, q] = False
            else:
                out[R + r - pr, R + q - pc] = True
        if j == R:
            break
        # 2. merge row j's blocked cells (|b| <= j: the others' slopes are all beyond +-1)
        m, k, b = 0, 0, -j
        while k < n or b <= j:
            # the next candidate by lower end: the old interval k or blocked cell b
            take_old = False
            if b > j:
                take_old = True
            else:
                if padded[pr + b, pc + sign * j] if swap else padded[pr + sign * j, pc + b]:
                    b += 1
                    continue
                if b >= 1:
                    bl0, bl1, bh0, bh1 = 2 * b - 1, 2 * j + 1, 2 * b + 1, 2 * j - 1
                elif b <= -1:
                    bl0, bl1, bh0, bh1 = 2 * b - 1, 2 * j - 1, 2 * b + 1, 2 * j + 1
                else:
                    bl0, bl1, bh0, bh1 = -1, 2 * j - 1, 1, 2 * j - 1
                if k < n and lo[k, 0] * bl1 <= bl0 * lo[k, 1]:
                    take_old = True
            if take_old:
                l0, l1, h0, h1 = lo[k, 0], lo[k, 1], hi[k, 0], hi[k, 1]
                k += 1
            else:
                l0, l1, h0, h1 = bl0, bl1, bh0, bh1
                b += 1
            if m > 0 and l0 * new_hi[m - 1, 1] < new_hi[m - 1, 0] * l1:  # overlaps the last
                if h0 * new_hi[m - 1, 1] > new_hi[m - 1, 0] * h1:
                    new_hi[m - 1, 0], new_hi[m - 1, 1] = h0, h1
            else:
                if m == new_lo.shape[0]:
                    return False  # the buffers are full: the caller retries with larger ones
                new_lo[m, 0], new_lo[m, 1], new_hi[m, 0], new_hi[m, 1] = l0, l1, h0, h1
                m += 1
        lo, new_lo = new_lo, lo
        hi, new_hi = new_hi, hi
        n = m
        # all of the quarter's slopes [-1, 1] in one shadow: nothing farther is seen
        if n == 1 and lo[0, 0] < -lo[0, 1] and hi[0, 0] > hi[0, 1]:
            break
    return True


@nb.njit(**_JIT)
def _scratch(size):
    """Buffers for ``size`` intervals (a cast that needs more returns False: retry larger)."""
    return (np.empty((size, 2), np.int64), np.empty((size, 2), np.int64),
            np.empty((size, 2), np.int64), np.empty((size, 2), np.int64))


@nb.njit(**_JIT)
def _half_widths(in_range):
    """half[j]: the largest c with (j, c) in range (-1: none); the mask is symmetric."""
    S = in_range.shape[0]
    R = S // 2
    half = np.full(R + 1, -1, np.int64)
    for j in range(R + 1):
        c = 0
        while c <= R and in_range[R + j, R + c]:
            c += 1
        half[j] = c - 1
    return half


@nb.njit(**_JIT)
def _cast(padded, pr, pc, half, target, clear, out, lo, hi, new_lo, new_hi):
    R = half.shape[0] - 1
    if not padded[pr, pc] or half[0] < 0:
        return True
    if target[pr, pc]:
        if clear:
            target[pr, pc] = False
        else:
            out[R, R] = True
    for swap in (False, True):
        for sign in (1, -1):
            if not _quarter(padded, pr, pc, swap, sign, half, target, clear, out, lo, hi, new_lo, new_hi):
                return False
    return True


@nb.njit(**_JIT)
def shadow_window(padded, pr, pc, in_range, out):
    """In place: ``out`` ((2R+1, 2R+1) bool) = the exact window of the cell (pr, pc) of
    ``padded`` (a sight mask with at least R blocked cells of margin), within ``in_range``
    (same shape: the offsets within range, a disc). A blocked cell sees nothing."""
    half = _half_widths(in_range)
    size = 2 * out.shape[0] + 8
    out[:, :] = False
    while not _cast(padded, pr, pc, half, padded, False, out, *_scratch(size)):
        size *= 2  # the cells set so far are seen: casting again only adds the rest


@nb.njit(**_JIT)
def clear_seen(padded, todo, guards, in_range):
    """In place: the cells of ``todo`` (bool, the same padded layout as ``padded``) that any
    guard (int (n, 2), cells of ``padded``) sees exactly are set False. Only cells still in
    ``todo`` are tested; the shadows are cast in full."""
    R = in_range.shape[0] // 2
    half = _half_widths(in_range)
    out = np.zeros((1, 1), np.bool_)
    size = 4 * R + 8
    lo, hi, new_lo, new_hi = _scratch(size)
    for g in range(guards.shape[0]):
        while not _cast(padded, guards[g, 0], guards[g, 1], half, todo, True, out, lo, hi, new_lo, new_hi):
            size *= 2  # the cells cleared so far are seen: casting again clears the rest
            lo, hi, new_lo, new_hi = _scratch(size)
