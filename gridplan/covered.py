"""Which remaining guards a re-plan still needs (ours): the target cells the done guards saw
are seen; a remaining guard that adds no other target cell is not revisited.

Visibility is the exact relation of ``gridplan.certify``, by its segment test
(``gridplan.kernels.exact.segments_from``). The remaining guards are dropped greedily, fewest
new cells first: one goes when every target cell it sees beyond the done guards' is also seen
by another guard still kept, so the kept and done guards together see exactly what all the
guards saw.

>>> import numpy as np
>>> free = np.ones((3, 9), bool)
>>> need = needed_guards(free, free, [[1, 1]], [[1, 1], [1, 7]], 3.0)
>>> need.keep, need.dropped, int(need.seen.sum())
([1], [0], 25)
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridplan.kernels.exact import segments_from


def _seen_cells(padded: np.ndarray, todo: np.ndarray, guard_rc, range_px: float) -> np.ndarray:
    """Flat indices of the cells of ``todo`` (target cells, free in sight) that guard
    ``guard_rc`` sees exactly; ``padded``: the sight mask with ``R + 1`` blocked cells around
    it (as ``gridplan.certify``)."""
    H, W = todo.shape
    R = int(np.floor(range_px))
    gr, gc = int(guard_rc[0]), int(guard_rc[1])
    r0, c0 = max(gr - R, 0), max(gc - R, 0)
    r, c = np.nonzero(todo[r0:gr + R + 1, c0:gc + R + 1])
    r, c = r + r0, c + c0
    near = (r - gr) ** 2 + (c - gc) ** 2 <= range_px * range_px
    cells = np.stack([r[near], c[near]], axis=1)
    seen = segments_from(padded, gr + R + 1, gc + R + 1, cells + (R + 1))
    return cells[seen, 0] * W + cells[seen, 1]


@dataclasses.dataclass(frozen=True)
class Needed:
    """``keep``/``dropped``: positions in the remaining guards of those still needed and of
    those whose view the others give; ``seen``: bool (H, W), the target cells that the done and
    the kept guards see (exact)."""

    keep: list[int]
    dropped: list[int]
    seen: np.ndarray


def needed_guards(sight_free, targets, done_rc, remaining_rc, range_px: float) -> Needed:
    """Which of the guards ``remaining_rc`` are still needed beside the guards ``done_rc``."""
    sight_free = np.asarray(sight_free, bool)
    todo = np.asarray(targets, bool) & sight_free
    padded = np.pad(sight_free, int(np.floor(range_px)) + 1, constant_values=False)
    seen = np.zeros(todo.shape, bool)
    for rc in np.asarray(done_rc, np.int64).reshape(-1, 2):     # each cell tested until one sees it
        seen.flat[_seen_cells(padded, todo & ~seen, rc, range_px)] = True
    todo &= ~seen
    new = []
    count = np.zeros(todo.size, np.int32)
    for rc in np.asarray(remaining_rc, np.int64).reshape(-1, 2):
        new.append(_seen_cells(padded, todo, rc, range_px))
        count[new[-1]] += 1
    dropped = []
    for i in sorted(range(len(new)), key=lambda i: (len(new[i]), i)):
        if len(new[i]) == 0 or count[new[i]].min() >= 2:
            count[new[i]] -= 1
            dropped.append(i)
    seen.flat[np.flatnonzero(count)] = True
    drop = set(dropped)
    return Needed([i for i in range(len(new)) if i not in drop], sorted(dropped), seen)
