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
    the tidy-up; ``tidy``: shorten the other routes without making the longest longer.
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
class RoutingParams:
    """All routing parameters: the SOM (paper), the local search and the route-first
    constructor with the final polishing (improved)."""

    som: SOMParams = SOMParams()
    local_search: LocalSearchParams = LocalSearchParams()
    route_first: RouteFirstParams = RouteFirstParams()


__all__ = ["LocalSearchParams", "RouteFirstParams", "RoutingParams", "SOMParams"]
