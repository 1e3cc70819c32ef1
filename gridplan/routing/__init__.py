"""MinMax multiple-TSP routing: SOM (JAX, batched over seeds), 2-opt, MinMax local search.

The names below load on first use (``solve_minmax`` imports JAX), so that reading the params
(``gridplan.routing.params``) stays light.
"""
import importlib

_EXPORTS = {
    "LocalSearchParams": "gridplan.routing.params",
    "RoutingParams": "gridplan.routing.params",
    "SOMParams": "gridplan.routing.params",
    "MinMaxResult": "gridplan.routing.result",
    "RouteSet": "gridplan.routing.result",
    "solve_minmax": "gridplan.routing.solve",
}

__all__ = ["LocalSearchParams", "MinMaxResult", "RouteSet", "RoutingParams", "SOMParams",
           "solve_minmax"]


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
