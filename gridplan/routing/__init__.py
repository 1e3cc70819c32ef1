"""MinMax multiple-TSP routing: SOM (JAX, batched over seeds), 2-opt, MinMax local search."""
from gridplan.routing.params import LocalSearchParams, RoutingParams, SOMParams
from gridplan.routing.result import MinMaxResult, RouteSet
from gridplan.routing.solve import solve_minmax

__all__ = ["LocalSearchParams", "MinMaxResult", "RouteSet", "RoutingParams", "SOMParams",
           "solve_minmax"]
