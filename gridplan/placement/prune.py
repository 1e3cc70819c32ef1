"""Redundant-guard pruning *(ours, beyond the paper)*: the standard set-cover post-pass.

After a method has placed its guards, count for every target cell how many guard windows
claim it; then visit the guards (smallest claimed area first, ties in a seeded order) and drop
one when every target cell it claims is claimed by at least one other remaining guard
(decrementing the counts). The windows are the conservative kernel windows completed exactly
(subsets of the exact windows), so the union of the claims does not change: what the method
covered stays covered, and the exact certificate and repair in ``place`` still run after.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> from gridplan.workspace import make_workspace
>>> from gridplan.placement._state import CoverState
>>> st = CoverState(make_workspace(GridMap.from_array(np.ones((4, 4), bool), resolution_m=1.0)), 9.0)
>>> for rc in [(0, 0), (3, 3)]: st.add_guard(rc, st.kernel.windows([rc])[0])
>>> prune_redundant(st, np.random.default_rng(0)), len(st.guards)
(1, 1)
"""
from __future__ import annotations

import heapq

import numpy as np

from gridplan.placement._state import CoverState
from gridplan.placement.params import PruneOption  # noqa: F401  (re-export; defined without JAX)


def _claims(state: CoverState, i: int):
    """(map slice, claimed target cells of guard ``i`` in that slice as a bool array)."""
    ms, ws = state.clip(state.guards[i])
    return ms, state.windows[i][ws] & state.targets[ms]


def prune_redundant(state: CoverState, rng: np.random.Generator) -> int:
    """Drop the guards of ``state`` whose claimed target cells all have another claimant;
    returns how many were dropped (the others keep their order)."""
    n = len(state.guards)
    count = np.zeros(state.shape, dtype=np.int32)
    areas = np.zeros(n, dtype=np.int64)
    for i in range(n):
        ms, claim = _claims(state, i)
        count[ms] += claim
        areas[i] = np.count_nonzero(claim)
    order = rng.permutation(n)
    order = order[np.argsort(areas[order], kind="stable")]
    keep = np.ones(n, dtype=bool)
    for i in order:
        ms, claim = _claims(state, i)
        local = count[ms]
        if local[claim].min(initial=2) >= 2:
            local[claim] -= 1
            keep[i] = False
    state.keep_guards(np.flatnonzero(keep))
    return int(n - keep.sum())


def select_for_target(state: CoverState, rng: np.random.Generator, n_needed: int) -> int:
    """Keep the fewest guards, greedily, whose claims hold ``n_needed`` target cells *(ours,
    for a coverage target below 1)*; returns how many were dropped.

    A lazy greedy max-coverage over the guards' claims (ties in a seeded order) until
    ``n_needed`` cells are claimed, then, smallest first, drop a kept guard whose claimed cells
    that no other kept guard claims fit in the surplus (redundant ones always). The claims are subsets of the exact
    windows, so the exact certificate sees at least ``n_needed`` cells afterwards.
    """
    n = len(state.guards)
    claims = [_claims(state, i) for i in range(n)]
    rank = rng.permutation(n)
    heap = [(-int(np.count_nonzero(c)), int(rank[i]), i) for i, (_, c) in enumerate(claims)]
    heapq.heapify(heap)
    covered = np.zeros(state.shape, dtype=bool)
    n_covered, kept = 0, []
    while heap and n_covered < n_needed:
        _, r, i = heapq.heappop(heap)
        ms, claim = claims[i]
        gain = int(np.count_nonzero(claim & ~covered[ms]))
        if heap and gain < -heap[0][0]:  # stale: score again later
            heapq.heappush(heap, (-gain, r, i))
            continue
        if gain == 0:
            break
        covered[ms] |= claim
        n_covered += gain
        kept.append(i)
    count = np.zeros(state.shape, dtype=np.int32)
    for i in kept:
        ms, claim = claims[i]
        count[ms] += claim
    surplus = n_covered - n_needed
    keep = set(kept)
    while keep:
        unique = {i: int(np.count_nonzero(claims[i][1] & (count[claims[i][0]] == 1))) for i in keep}
        i = min(unique, key=lambda j: (unique[j], rank[j]))
        if unique[i] > surplus:
            break
        ms, claim = claims[i]
        count[ms] -= claim
        surplus -= unique[i]
        keep.discard(i)
    state.keep_guards(sorted(keep))
    return n - len(keep)
