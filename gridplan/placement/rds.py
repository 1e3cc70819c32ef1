"""Randomized Dual Sampling (ALGORITHMS.md section 4; Gonzalez-Banos and Latombe).

Until nothing is uncovered: pick a random cell ``p`` on the border of the uncovered set; draw
``k`` random configuration-space cells among those that see ``p`` (plus ``p`` itself when it is
in the configuration space); score all candidates in one batched gains call; keep the best.
The spare slots of that batch (padded to a power of two) compute the windows of the next
steps' ``p`` (random border cells drawn ahead), so a step is one kernel call, not two.

The kernel is conservative, so every candidate drawn from the kernel window of ``p`` sees ``p``
under the exact (symmetric) relation; ``p`` is therefore counted as covered by the new guard
even where the candidate's own ray fan misses it, and each step covers at least ``p``. A ``p``
whose kernel window holds no configuration-space cell is dropped (``CoverState.drop``) and left
to the exact repair, which either covers it or reports it unobservable.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> from gridplan.placement import place
>>> room = GridMap.from_array(np.ones((8, 8), bool), resolution_m=1.0)
>>> place(room, range_m=20.0, method="rds", seed=0).n_guards
1
"""
from __future__ import annotations

import logging
import time
from collections import deque

import numpy as np

from gridplan.placement._registry import register
from gridplan.placement._state import CoverState
from gridplan.placement.params import RDSParams  # noqa: F401  (re-export; defined without JAX)
from gridplan.visibility import padded_batch_size

log = logging.getLogger(__name__)


LOOKAHEAD = 32  # border cells with their windows waiting to be the next steps' p


def rds_step(state: CoverState, p, rng: np.random.Generator, k: int, *, p_window=None, ahead=None) -> bool:
    """One RDS step for the uncovered target ``p``: add the best of ``k`` guards that see it.

    ``p_window``: the kernel window of ``p`` when known already. ``ahead`` (a deque, optional):
    the gains batch is padded to a power of two anyway, so its spare slots score random border
    cells, whose windows are appended to ``ahead`` as (cell, window) for the next steps' ``p``
    (at most ``LOOKAHEAD`` waiting). Returns False (and drops ``p``) when the kernel finds no
    configuration-space cell seeing it.
    """
    p = np.asarray(p, dtype=np.int64)
    R = state.radius_px
    cells = state.cspace_cells_seeing(p, p_window)
    if len(cells) == 0:
        state.drop(p)
        return False
    candidates = cells[rng.choice(len(cells), size=min(k, len(cells)), replace=False)]
    if state.cspace[p[0], p[1]] and not (candidates == p).all(axis=1).any():
        candidates = np.vstack([candidates, p[None]])
    n = len(candidates)
    slots = padded_batch_size(n) - n
    refill = ahead is not None and len(ahead) + slots <= LOOKAHEAD  # all slots at once: one border scan
    spare = _spare_border_cells(state, rng, slots if refill else 0)
    gains, packed = state.kernel.gains(np.vstack([candidates, spare]), state.coverage)
    best = int(np.argmax(gains[:n]))
    guard = candidates[best]
    window = packed[best]
    window[tuple(p - guard + R)] = True  # the guard sees p (exact relation, symmetric)
    state.add_guard(guard, window)
    if ahead is not None:
        ahead.extend((cell, packed[n + i]) for i, cell in enumerate(spare))
    return True



def _spare_border_cells(state: CoverState, rng: np.random.Generator, n: int) -> np.ndarray:
    """Up to ``n`` distinct random border cells (int (m, 2))."""
    if n <= 0:
        return np.empty((0, 2), dtype=np.int64)
    flat = np.flatnonzero(state.border)
    pick = flat[rng.choice(len(flat), size=min(n, len(flat)), replace=False)]
    return np.stack(np.divmod(pick, state.shape[1]), axis=1)


def random_cell(mask: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """A uniformly random True cell of ``mask`` as (row, col), or None when there is none."""
    flat = np.flatnonzero(mask)
    if len(flat) == 0:
        return None
    return np.array(divmod(int(flat[rng.integers(len(flat))]), mask.shape[1]))


def cover_by_rds(state: CoverState, rng: np.random.Generator, k: int) -> int:
    """RDS steps until nothing is uncovered; returns the steps.

    ``p`` is a random border cell drawn at most a few steps earlier (in a spare slot of a
    gains batch, ``rds_step``) and still uncovered: still on the border then, as covered and
    blocked neighbours stay so; a fresh one when none is waiting.
    """
    steps = 0
    ahead = deque()
    while True:
        while ahead and not state.uncovered[ahead[0][0][0], ahead[0][0][1]]:
            ahead.popleft()
        if ahead:
            p, p_window = ahead.popleft()
        else:
            p, p_window = random_cell(state.border, rng), None
            if p is None:
                return steps
        rds_step(state, p, rng, k, p_window=p_window, ahead=ahead)
        steps += 1


class RDS:
    """The registry entry for Randomized Dual Sampling."""

    name = "rds"
    params_type = RDSParams

    def run(self, state: CoverState, params: RDSParams, rng: np.random.Generator) -> dict[str, float]:
        start = time.perf_counter()
        steps = cover_by_rds(state, rng, params.k)
        log.info("rds: %d steps, %d guards, %d dropped", steps, len(state.guards), len(state.deferred))
        return {"rds": time.perf_counter() - start}


register(RDS())
