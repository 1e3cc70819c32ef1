"""Sensing-location placement: Randomized Dual Sampling and Boundary Placement.

``place(grid, range_m=..., method="rds" | "bp", seed=...)`` -> ``Placement`` with guards that
the exact certificate says see every observable target. Methods live in a registry
(``METHODS``, ``register``) behind the ``PlacementMethod`` protocol.

``place``, ``METHODS`` and the method modules load on first use (they import JAX); the params
and the registry functions do not.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> place(GridMap.from_array(np.ones((5, 5), bool), resolution_m=1.0), range_m=10.0, method="rds", seed=0).n_guards
1
"""
import importlib

from gridplan.placement._registry import PlacementMethod, get_method, register
from gridplan.placement.params import BPParams, RDSParams
from gridplan.placement.result import Placement

__all__ = ["METHODS", "BPParams", "Placement", "PlacementMethod", "RDSParams", "get_method", "place", "register"]

_SUBMODULES = {name: f"gridplan.placement.{name}" for name in ("bp", "rds", "prune", "repair")}


def __getattr__(name):
    if name == "METHODS":
        from gridplan.placement._registry import load_built_ins

        globals()[name] = load_built_ins()   # the registry's own dict, built-ins in it
        return globals()[name]
    if name == "place":
        value = importlib.import_module("gridplan.placement._place").place
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(_SUBMODULES[name])
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | {"METHODS", "place", *_SUBMODULES})
