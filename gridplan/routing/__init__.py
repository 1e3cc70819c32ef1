"""MinMax multiple-TSP routing: SOM (JAX, batched over seeds), 2-opt, MinMax local search.

The names below load on first use (``solve_minmax`` imports JAX), so that reading the params
(``gridplan.routing.params``) stays light.
"""
from gridplan._lazy import lazy_exports

_EXPORTS = {
    "LocalSearchParams": "gridplan.routing.params",
    "RoutingParams": "gridplan.routing.params",
    "SOMParams": "gridplan.routing.params",
    "MinMaxResult": "gridplan.routing.result",
    "RouteSet": "gridplan.routing.result",
    "solve_minmax": "gridplan.routing.solve",
    "mission_costs": "gridplan.routing.costs",
    "mission_time_s": "gridplan.routing.costs",
}

__all__ = ["LocalSearchParams", "MinMaxResult", "RouteSet", "RoutingParams", "SOMParams",
           "mission_costs", "mission_time_s", "solve_minmax"]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
