"""gridplan: multi-robot inspection planning on floor plans.

Place sensing locations (guards) so that every reachable free cell is seen, then give each
robot a closed route from the start so that the longest route is as short as possible.

>>> import gridplan
>>> grid = gridplan.load_map(gridplan.default_map_path())
>>> grid.resolution_m
0.05
"""
from gridplan._version import __version__
from gridplan.certify import Certificate, certify
from gridplan.errors import GridplanError, MapError, ParamError
from gridplan.geodesic import GeodesicResult, distance_matrix
from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.maps import GridMap, default_map_path, load_map, save_map
from gridplan.params import MapParams, PlanParams
from gridplan.placement import BPParams, Placement, RDSParams, place
from gridplan.plan import Plan, plan
from gridplan.routing import LocalSearchParams, MinMaxResult, RoutingParams, SOMParams, solve_minmax
from gridplan.visibility import VisibilityKernel, visibility_windows
from gridplan.workspace import Workspace, make_workspace

__all__ = [
    "BPParams",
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
    "load_map",
    "make_workspace",
    "place",
    "plan",
    "save_map",
    "solve_minmax",
    "visibility_windows",
]
