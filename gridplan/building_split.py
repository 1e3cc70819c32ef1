"""The split-by-floor candidate of a building plan: every robot on one floor only.

Robots are given to floors greedily: one each, then each further robot to the floor whose
longest mission is the longest (optimal for the allocation when a floor's longest mission
shrinks with every robot added); each floor's routes are ``solve_minmax`` over the start and
that floor's guards alone, in the joint cost matrix (so the rides are in them). The building
plan keeps these routes when they beat the joint routing's (``routes_from`` says which): the
joint plan is then never longer than this split.

>>> import numpy as np
>>> costs = np.array([[0, 1, 1, 9, 9], [1, 0, 1, 9, 9], [1, 1, 0, 9, 9], [9, 9, 9, 0, 1], [9, 9, 9, 1, 0.]])
>>> split = split_by_floor(costs, np.zeros((5, 2)), np.array([0, 0, 0, 1, 1]), m=2, seeds=(0,))
>>> split.robots_per_floor, [sorted(r) for r in split.routes]
({0: 1, 1: 1}, [[1, 2], [3, 4]])
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridplan.routing import solve_minmax
from gridplan.routing.params import RoutingParams


@dataclasses.dataclass(frozen=True)
class Split:
    """Routes of point indices (the start, point 0, excluded), robots per floor index (floors
    with guards), the longest route."""

    routes: tuple[tuple[int, ...], ...]
    robots_per_floor: dict
    longest: float


def split_by_floor(costs: np.ndarray, points_xy: np.ndarray, point_floor: np.ndarray, *, m: int, seeds,
                   params: RoutingParams | None = None) -> Split | None:
    """The best greedy split of ``m`` robots over the floors (module text), or None when there
    are more floors with guards than robots, or one only. Point 0 is the one start; ``point_floor[i]``:
    point ``i``'s floor (point 0's is ignored)."""
    floors = sorted({int(f) for f in point_floor[1:]})
    if len(floors) > m or len(floors) < 2:     # one floor: the split is the joint routing itself
        return None
    others = np.arange(len(point_floor)) > 0
    guards = {f: np.flatnonzero((point_floor == f) & others) for f in floors}
    solved: dict = {}

    def solve(f: int, k: int):
        if (f, k) not in solved:
            sub = np.r_[0, guards[f]]
            res = solve_minmax(points_xy[sub], depot=0, m=k, seeds=seeds, distances=costs[np.ix_(sub, sub)],
                               params=params)
            solved[f, k] = (float(res.longest), [tuple(int(sub[i]) for i in r) for r in res.routes])
        return solved[f, k]

    alloc = {f: 1 for f in floors}
    for _ in range(m - len(floors)):
        worst = max(floors, key=lambda f: (solve(f, alloc[f])[0], -f))
        alloc[worst] += 1
    routes = [r for f in floors for r in solve(f, alloc[f])[1]]
    longest = max(solve(f, alloc[f])[0] for f in floors)
    return Split(tuple(routes), dict(alloc), longest)
