"""gridplan: multi-robot inspection planning on floor plans.

Place sensing locations (guards) so that every reachable free cell is seen, then give each
robot a closed route from the start so that the longest route is as short as possible.

>>> import gridplan
>>> grid = gridplan.load_map(gridplan.default_map_path())
>>> grid.resolution_m
0.05
"""
import importlib
import sys
import types

from gridplan._lazy import lazy_exports
from gridplan._version import __version__
from gridplan.errors import GridplanError, MapError, ParamError

# The rest load on first use (``gridplan.plan`` and the kernels import JAX, a few seconds), so
# that ``import gridplan`` and the command's ``--help`` stay fast.
_EXPORTS = {
    "Certificate": "gridplan.certify",
    "certify": "gridplan.certify",
    "Building": "gridplan.building",
    "load_building": "gridplan.building",
    "plan_building": "gridplan.building_plan",
    "GeodesicResult": "gridplan.geodesic",
    "distance_matrix": "gridplan.geodesic",
    "OfficeSpec": "gridplan.mapgen",
    "generate_office": "gridplan.mapgen",
    "GridMap": "gridplan.maps",
    "default_map_path": "gridplan.maps",
    "load_map": "gridplan.maps",
    "save_map": "gridplan.maps",
    "MapParams": "gridplan.params",
    "PlanParams": "gridplan.params",
    "BPParams": "gridplan.placement",
    "Placement": "gridplan.placement",
    "RDSParams": "gridplan.placement",
    "place": "gridplan.placement",
    "Plan": "gridplan.result",
    "LocalSearchParams": "gridplan.routing",
    "MinMaxResult": "gridplan.routing",
    "RoutingParams": "gridplan.routing",
    "SOMParams": "gridplan.routing",
    "solve_minmax": "gridplan.routing",
    "VisibilityKernel": "gridplan.visibility",
    "visibility_windows": "gridplan.visibility",
    "Workspace": "gridplan.workspace",
    "make_workspace": "gridplan.workspace",
}


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, also={"plan", "replan"})


class _Package(types.ModuleType):
    """``gridplan.plan`` is the function ``gridplan.plan.plan`` (as it always was), even though
    the submodule of that name loads after the package: the import system's binding of the
    submodule to the package attribute is ignored (the module is ``sys.modules["gridplan.plan"]``)."""

    @property
    def plan(self):
        return importlib.import_module("gridplan.plan").plan

    @plan.setter
    def plan(self, value):
        pass

    @property
    def replan(self):
        """``gridplan.replan.replan``, the same way (a plan re-planned after its progress)."""
        return importlib.import_module("gridplan.replan").replan

    @replan.setter
    def replan(self, value):
        pass


sys.modules[__name__].__class__ = _Package


__all__ = [
    "BPParams",
    "Building",
    "Certificate",
    "GeodesicResult",
    "GridMap",
    "GridplanError",
    "LocalSearchParams",
    "MapError",
    "MapParams",
    "MinMaxResult",
    "OfficeSpec",
    "ParamError",
    "Placement",
    "Plan",
    "PlanParams",
    "RDSParams",
    "RoutingParams",
    "SOMParams",
    "VisibilityKernel",
    "Workspace",
    "__version__",
    "certify",
    "default_map_path",
    "distance_matrix",
    "generate_office",
    "load_building",
    "load_map",
    "make_workspace",
    "place",
    "plan",
    "plan_building",
    "replan",
    "save_map",
    "solve_minmax",
    "visibility_windows",
]
