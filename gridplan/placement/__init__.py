"""Sensing-location placement: Randomized Dual Sampling and Boundary Placement.

``place(grid, range_m=..., method="rds" | "bp", seed=...)`` -> ``Placement`` with guards that
the exact certificate says see every observable target. Methods live in a registry
(``METHODS``, ``register``) behind the ``PlacementMethod`` protocol.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> place(GridMap.from_array(np.ones((5, 5), bool), resolution_m=1.0), range_m=10.0, method="rds", seed=0).n_guards
1
"""
from gridplan.placement import bp, rds  # noqa: F401  (register the built-in methods)
from gridplan.placement._place import place
from gridplan.placement._registry import METHODS, PlacementMethod, get_method, register
from gridplan.placement.bp import BPParams
from gridplan.placement.rds import RDSParams
from gridplan.placement.result import Placement

__all__ = ["METHODS", "BPParams", "Placement", "PlacementMethod", "RDSParams", "get_method", "place", "register"]
