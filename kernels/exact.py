"""The exact visibility relation, compiled with numba: one segment at a time, with early exit.

``segment_free`` walks the cells whose interior the centre-to-centre segment passes through,
in order, with the integer crossing parameters of ``gridplan.certify.crossed_cells`` (the
segment crosses the column lines at t = (2k - 1) / (2|dc|) and the row lines at
t = (2k - 1) / (2|dr|); scaled by 2 max(|dr|, 1) max(|dc|, 1) they are integers, and equal ones,
a pass through a corner, step diagonally): the same cells, so the same relation
(``tests/test_certify.py`` checks it against ``crossed_cells``). It stops at the first blocked
cell, where the table look-ups of ``certify`` read every crossed cell of a batch padded to the
longest one. Shares no code with the ray-casting kernels.

>>> import numpy as np
>>> free = np.ones((3, 3), bool); free[1, 1] = False
>>> bool(segment_free(free, 0, 0, 2, 2)), bool(segment_free(free, 0, 0, 0, 2))
(False, True)
"""
from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)


@nb.njit(**_JIT)
def segment_free(free, r0, c0, r1, c1):
    """Whether every cell whose interior the segment from the centre of (r0, c0) to the centre
    of (r1, c1) passes through (both end cells included) is True in ``free``; cells off the
    array count as blocked."""
    H, W = free.shape
    if r0 < 0 or r0 >= H or c0 < 0 or c0 >= W or not free[r0, c0]:
        return False
    adr, adc = abs(r1 - r0), abs(c1 - c0)
    sr = 1 if r1 > r0 else -1
    sc = 1 if c1 > c0 else -1
    step_c = max(adr, 1)  # scaled parameter between consecutive column crossings / 2
    step_r = max(adc, 1)
    r, c = r0, c0
    i, j = 1, 1
    while i <= adc or j <= adr:
        tc = (2 * i - 1) * step_c if i <= adc else -1
        tr = (2 * j - 1) * step_r if j <= adr else -1
        if tr < 0 or (0 <= tc < tr):
            c += sc
            i += 1
        elif tc < 0 or tr < tc:
            r += sr
            j += 1
        else:
            r += sr
            c += sc
            i += 1
            j += 1
        if r < 0 or r >= H or c < 0 or c >= W or not free[r, c]:
            return False
    return True


@nb.njit(**_JIT)
def segments_from(free, r0, c0, targets):
    """``segment_free`` from (r0, c0) to each target (int (n, 2)): bool (n,)."""
    out = np.empty(targets.shape[0], dtype=np.bool_)
    for k in range(targets.shape[0]):
        out[k] = segment_free(free, r0, c0, targets[k, 0], targets[k, 1])
    return out


@nb.njit(**_JIT)
def grow_window(free, gr, gc, window, allowed):
    """In place: ``window`` ((2R+1, 2R+1), centred on map cell (gr, gc) of ``free``) grown by
    the cells that are ``allowed`` (same shape: free and in range), seen exactly from the
    centre and 8-connected to the window through such cells. Each cell is tested once."""
    S = window.shape[0]
    R = S // 2
    tried = window.copy()
    queue = np.empty((S * S, 2), dtype=np.int64)
    n = 0
    for a in range(S):
        for b in range(S):
            if window[a, b]:
                queue[n, 0] = a
                queue[n, 1] = b
                n += 1
    head = 0
    while head < n:
        a, b = queue[head, 0], queue[head, 1]
        head += 1
        for da in range(-1, 2):
            for db in range(-1, 2):
                x, y = a + da, b + db
                if x < 0 or x >= S or y < 0 or y >= S or tried[x, y] or not allowed[x, y]:
                    continue
                tried[x, y] = True
                if segment_free(free, gr, gc, gr - R + x, gc - R + y):
                    window[x, y] = True
                    queue[n, 0] = x
                    queue[n, 1] = y
                    n += 1
