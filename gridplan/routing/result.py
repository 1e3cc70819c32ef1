"""Result types of ``solve_minmax``."""
from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class RouteSet:
    """One pipeline's best seed, and every seed's longest route.

    ``routes[r]``: the point indices robot ``r`` visits, in order, dock excluded (each closed
    route is dock, ``routes[r]``, dock; an empty list is a robot that stays at its dock).
    """

    routes: tuple[tuple[int, ...], ...]
    lengths: np.ndarray          # (m,) closed-route lengths
    per_seed_longest: np.ndarray  # (S,) longest route of each seed, in the order of ``seeds``
    best_seed: int | None         # None: no SOM seed ran (``MinMaxResult.paper`` is None)
    per_seed_total: np.ndarray    # (S,) sum of the route lengths of each seed

    @property
    def longest(self) -> float:
        return float(self.lengths.max())


@dataclasses.dataclass(frozen=True)
class MinMaxResult:
    """Routes of ``m`` robots from one depot; ``.routes`` etc. are the improved pipeline's.

    ``paper``: SOM + 2-opt (the paper's method), every seed; ``improved``: the best of (a) every
    seed's SOM routes plus MinMax moves between routes, the best ``polish_seeds`` of them
    polished further (Or-opt rounds, tidy-up), and (b) the route-first routes (one tour split
    optimally, polished the same way); ``improved.per_seed_longest`` / ``per_seed_total`` are
    (a) before the polishing, so a seed's figures do not depend on the batch; ``improved.routes``
    may be shorter than all of them. ``constructor``: ``"som"`` or ``"route_first"``, whichever
    gave ``improved.routes``. ``lower_bound``: the larger of twice the farthest point from the
    depot and a Lagrangian (Held-Karp style) bound (``gridplan.kernels.tsp.minmax_lower_bound``);
    ``lower_bound_kind`` says which (``"farthest"`` or ``"held_karp"``). ``idle_robots``:
    robots with an empty route. ``docks[r]``: the point robot ``r`` starts and ends at
    (``depot``, the first of them, for every robot when they share one start).
    ``timings_s``: seconds per phase (``som``, ``two_opt``, ``moves``, ``construct``,
    ``search``; ``bound`` ran beside them) and ``total``. ``stopped_by``: ``"converged"`` (the
    search ended on its own: the same seeds give the same routes) or ``"budget"``
    (``RoutingParams.time_limit_s`` ended or shortened it: the routes depend on the machine's
    speed); ``search_iterations``: the ruin-and-recreate iterations run.
    """

    paper: RouteSet | None       # None: no SOM seed ran (a time limit too short for one; see ``note``)
    improved: RouteSet
    depot: int
    seeds: tuple[int, ...]
    lower_bound: float
    note: str = ""
    lower_bound_kind: str = "farthest"
    constructor: str = "som"
    route_first_longest: float | None = None
    docks: tuple[int, ...] | None = None
    timings_s: dict = dataclasses.field(default_factory=dict)
    stopped_by: str = "converged"
    search_iterations: int = 0

    def __post_init__(self):
        if self.docks is None:
            object.__setattr__(self, "docks", (self.depot,) * len(self.improved.routes))

    @property
    def routes(self) -> tuple[tuple[int, ...], ...]:
        return self.improved.routes

    @property
    def lengths(self) -> np.ndarray:
        return self.improved.lengths

    @property
    def longest(self) -> float:
        return self.improved.longest

    @property
    def per_seed_longest(self) -> np.ndarray:
        return self.improved.per_seed_longest

    @property
    def best_seed(self) -> int:
        return self.improved.best_seed

    @property
    def idle_robots(self) -> int:
        return sum(1 for r in self.routes if not r)

    def closed_routes(self) -> list[list[int]]:
        """Each route with its dock at both ends: ``[dock, ..., dock]``."""
        return [[d, *r, d] for d, r in zip(self.docks, self.routes)]
