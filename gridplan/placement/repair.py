"""Exact repair: cover what the certificate says is unseen, or prove it unobservable.

Every decision here uses the exact relation (``gridplan.certify.exact_window``), never the
kernel's claim: for an unseen target ``p`` the cells that see it are ``exact_window(p)``
(the relation is symmetric) within the configuration space; none means ``p`` is
*unobservable*. Otherwise RDS-style: ``k`` of them are scored by kernel gains against the
unseen set, the best becomes a guard, and what it sees exactly is removed.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> from gridplan.workspace import make_workspace
>>> from gridplan.placement._state import CoverState
>>> st = CoverState(make_workspace(GridMap.from_array(np.ones((3, 5), bool), resolution_m=1.0)), 9.0)
>>> unobservable, _ = repair(st, np.array([[0, 0], [2, 4]]), np.random.default_rng(0), k=5)
>>> len(st.guards), len(unobservable)
(1, 0)
"""
from __future__ import annotations

import logging

import numpy as np

from gridplan.certify import exact_window
from gridplan.placement._state import CoverState
from gridplan.visibility import Coverage

log = logging.getLogger(__name__)


def repair(state: CoverState, unseen_rc: np.ndarray, rng: np.random.Generator, k: int,
           allowed_unseen: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Add guards to ``state`` until every cell of ``unseen_rc`` is seen exactly (or, with
    ``allowed_unseen``, until at most that many are left, for a coverage target below 1).

    Returns ``(unobservable_rc, left_rc)``: the cells found that no configuration-space cell
    sees, and the cells left unseen under ``allowed_unseen`` (int (u, 2) each)."""
    unseen = np.zeros(state.shape, dtype=bool)
    unseen[tuple(np.asarray(unseen_rc, dtype=np.int64).reshape(-1, 2).T)] = True
    coverage = Coverage(unseen, state.radius_px)
    R = state.radius_px
    centre_only = np.zeros((2 * R + 1, 2 * R + 1), dtype=bool)
    centre_only[R, R] = True
    unobservable = []
    # the unseen cells' flat indices, row-major, kept up to date: the same draw as
    # ``random_cell(unseen, rng)`` at a cost in the unseen cells, not in the map's cells
    left = np.flatnonzero(unseen)
    while len(left) > allowed_unseen:
        p = np.array(divmod(int(left[rng.integers(len(left))]), unseen.shape[1]))
        ms, ws = state.clip(p)
        sees_p = np.zeros_like(centre_only)
        sees_p[ws] = exact_window(state.free, p, state.range_px)[ws] & state.cspace[ms]
        cells = state.cells_in_window(p, sees_p)
        if len(cells) == 0:
            unobservable.append(p)
            unseen[p[0], p[1]] = False
            left = left[unseen.flat[left]]
            coverage.subtract(p, centre_only)
            continue
        candidates = cells[rng.choice(len(cells), size=min(k, len(cells)), replace=False)]
        gains, _ = state.kernel.gains(candidates, coverage)
        guard = candidates[int(np.argmax(gains))]
        window = exact_window(state.free, guard, state.range_px)
        gms, gws = state.clip(guard)
        unseen[gms] &= ~window[gws]
        left = left[unseen.flat[left]]
        coverage.subtract(guard, window)
        state.guards.append((int(guard[0]), int(guard[1])))
        state.windows.append(window)
    if unobservable:
        log.info("repair: %d unobservable target cells", len(unobservable))
    return np.array(unobservable, dtype=np.int64).reshape(-1, 2), np.stack(np.divmod(left, unseen.shape[1]), axis=1)
