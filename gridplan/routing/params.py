"""Parameters of the routing stages, one dataclass per stage; defaults run with no arguments."""
from __future__ import annotations

import dataclasses

from gridplan.kernels.som_params import SOMParams


@dataclasses.dataclass(frozen=True)
class LocalSearchParams:
    """MinMax moves between routes (ours, beyond the paper), each followed by 2-opt.

    ``neighbours``: a guard of the longest route is only tried next to, or swapped with, its
    ``neighbours`` nearest points (candidate lists, a granular neighbourhood); ``None`` tries
    every place in every other route. The default 32 found the same improved best-of-64 as
    ``None`` on 18 mTSPLib, random and map cases (mean ratio 1.0002) and is 4x faster on
    routes of 240 guards (bench/RESULTS.md, routing third pass).
    ``max_moves`` caps accepted moves per seed; ``tol`` is the least shortening (distance
    units) that counts as an improvement.
    """

    relocate: bool = True
    exchange: bool = True
    neighbours: int | None = 32
    max_moves: int = 10_000
    tol: float = 1e-9

    def __post_init__(self):
        def integer(value):
            return isinstance(value, int) and not isinstance(value, bool)
        if self.neighbours is not None and not (integer(self.neighbours) and self.neighbours >= 1):
            raise ValueError(f"neighbours must be an integer >= 1 or null, got {self.neighbours!r}")
        if not (integer(self.max_moves) and self.max_moves >= 0):
            raise ValueError(f"max_moves must be an integer >= 0, got {self.max_moves!r}")
        if isinstance(self.tol, bool) or not isinstance(self.tol, (int, float)) or not self.tol >= 0:
            raise ValueError(f"tol must be a number >= 0, got {self.tol!r}")


@dataclasses.dataclass(frozen=True)
class RouteFirstParams:
    """The route-first constructor and the final polishing (ours, beyond the paper).

    ``enabled``: build one tour through all points (greedy edges, 2-opt + Or-opt with
    ``neighbours`` nearest points, then ``kicks_per_point * n`` iterated-local-search kicks of
    segments up to ``window`` points, PRNG ``seed``), split it optimally into ``m`` routes, and
    keep it when it beats the SOM's best (longest, then total). ``polish_seeds``: how many of
    the best SOM seeds (after the MinMax moves) also get the final Or-opt + MinMax rounds and
    the tidy-up; ``tidy``: shorten the other routes without making the longest longer. With
    the search (``SearchParams.enabled``) the routes go to it unpolished and the tour gets at
    most 2 kicks per point (``gridplan.routing.solve.SEARCH_KICKS``; measured in
    ``docs/decisions.md``).
    """

    enabled: bool = True
    neighbours: int = 10
    kicks_per_point: int = 20
    window: int = 50
    seed: int = 0
    polish_seeds: int = 1
    tidy: bool = True

    def __post_init__(self):
        for name in ("neighbours", "kicks_per_point", "window", "seed", "polish_seeds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if name == "window" else 0):
                raise ValueError(f"{name} must be an integer >= {1 if name == 'window' else 0}, got {v!r}")


@dataclasses.dataclass(frozen=True)
class SearchParams:
    """The anytime ruin-and-recreate search after the constructors (ours, beyond the paper;
    ``gridplan.routing.search``, ``gridplan.kernels.ruin_recreate``).

    ``enabled``: run it on the best constructed routes, ``starts`` independent runs (PRNG
    ``seed``, ``seed + 1``, ...; one CPU core each, the best kept). Each iteration removes strings of up
    to ``max_string`` guards from up to ``max_routes`` routes near a random guard and
    reinserts them (candidate places next to their ``neighbours`` nearest points, each skipped
    with probability ``blink``); simulated annealing on ``longest + total_weight * total``
    from ``t_start`` to ``t_end`` mean edges of the start routes over the work cap,
    ``iters_per_guard`` x guards iterations; it stops early when the longest route has not
    shrunk for ``max(min_patience, patience_per_guard x guards)`` iterations. ``two_opt``:
    after each recreate, 2-opt moves at the reinserted guards (their 16 nearest points).
    """

    enabled: bool = True
    starts: int = 2
    iters_per_guard: int = 500
    patience_per_guard: int = 250
    min_patience: int = 1000
    neighbours: int = 40
    max_routes: int = 3
    max_string: int = 10
    blink: float = 0.01
    two_opt: bool = True
    total_weight: float = 0.1
    t_start: float = 0.5
    t_end: float = 0.01
    seed: int = 0

    def __post_init__(self):
        for name in ("starts", "iters_per_guard", "patience_per_guard", "min_patience", "neighbours",
                     "max_routes", "max_string", "seed"):
            v = getattr(self, name)
            low = 0 if name == "seed" else 1
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        for name in ("blink", "total_weight", "t_start", "t_end"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
                raise ValueError(f"{name} must be a number >= 0, got {v!r}")
        if not (0 < self.t_end <= self.t_start) or self.blink >= 1:
            raise ValueError(f"need 0 < t_end <= t_start and blink < 1, got t_start={self.t_start!r}, "
                             f"t_end={self.t_end!r}, blink={self.blink!r}")


def check_time_limit_s(value) -> None:
    """``time_limit_s``: a number > 0 (seconds), or None for no limit."""
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or value == float("inf"):
        raise ValueError(f"time_limit_s must be a number of seconds > 0 or null, got {value!r}")


@dataclasses.dataclass(frozen=True)
class RoutingParams:
    """All routing parameters: the SOM (paper), the local search and the route-first
    constructor with the final polishing (improved), the anytime search, and
    ``time_limit_s``: the seconds ``solve_minmax`` may take (None: no limit; the search then
    runs to convergence). The search gets what the SOM seeds and constructors leave of it; the
    result says how the time was spent (``MinMaxResult.timings_s``, ``stopped_by``)."""

    som: SOMParams = SOMParams()
    local_search: LocalSearchParams = LocalSearchParams()
    route_first: RouteFirstParams = RouteFirstParams()
    search: SearchParams = SearchParams()
    time_limit_s: float | None = 10.0

    def __post_init__(self):
        check_time_limit_s(self.time_limit_s)


__all__ = ["LocalSearchParams", "RouteFirstParams", "RoutingParams", "SOMParams", "SearchParams"]
