"""Which remaining guards a re-plan still needs (ours): the target cells the done guards saw
are seen; a remaining guard that adds no other target cell is not revisited.

Visibility is the exact relation of ``gridplan.certify`` (``ExactSight``, its shadow-cast
windows). The remaining guards are dropped greedily, fewest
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

from gridplan.certify import ExactSight


def _seen_cells(sight: ExactSight, todo: np.ndarray, guard_rc) -> np.ndarray:
    """Flat indices of the cells of ``todo`` (target cells, free in sight) that guard
    ``guard_rc`` sees exactly (``gridplan.certify.ExactSight``)."""
    cells = sight.seen(todo, guard_rc)
    return cells[:, 0] * todo.shape[1] + cells[:, 1]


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
    sight = ExactSight(sight_free, range_px)
    seen = np.zeros(todo.shape, bool)
    for rc in np.asarray(done_rc, np.int64).reshape(-1, 2):     # each cell tested until one sees it
        seen.flat[_seen_cells(sight, todo & ~seen, rc)] = True
    todo &= ~seen
    new = []
    count = np.zeros(todo.size, np.int32)
    for rc in np.asarray(remaining_rc, np.int64).reshape(-1, 2):
        new.append(_seen_cells(sight, todo, rc))
        count[new[-1]] += 1
    dropped = []
    for i in sorted(range(len(new)), key=lambda i: (len(new[i]), i)):
        if len(new[i]) == 0 or count[new[i]].min() >= 2:
            count[new[i]] -= 1
            dropped.append(i)
    seen.flat[np.flatnonzero(count)] = True
    drop = set(dropped)
    return Needed([i for i in range(len(new)) if i not in drop], sorted(dropped), seen)
