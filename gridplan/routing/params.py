"""Parameters of the routing stages, one dataclass per stage; defaults run with no arguments."""
from __future__ import annotations

import dataclasses

from gridplan.kernels.som import SOMParams


@dataclasses.dataclass(frozen=True)
class LocalSearchParams:
    """MinMax moves between routes (ours, beyond the paper), each followed by 2-opt.

    ``max_moves`` caps accepted moves per seed; ``tol`` is the least shortening (distance
    units) that counts as an improvement.
    """

    relocate: bool = True
    exchange: bool = True
    max_moves: int = 10_000
    tol: float = 1e-9


@dataclasses.dataclass(frozen=True)
class RoutingParams:
    """All routing parameters: the SOM (paper) and the local search (improved)."""

    som: SOMParams = SOMParams()
    local_search: LocalSearchParams = LocalSearchParams()


__all__ = ["LocalSearchParams", "RoutingParams", "SOMParams"]
