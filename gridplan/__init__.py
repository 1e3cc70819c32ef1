"""gridplan: multi-robot inspection planning on floor plans.

Place sensing locations (guards) so that every reachable free cell is seen, then give each
robot a closed route from the start so that the longest route is as short as possible.

>>> import gridplan
>>> grid = gridplan.load_map(gridplan.default_map_path())
>>> grid.resolution_m
0.05
"""
from gridplan.certify import Certificate, certify
from gridplan.errors import GridplanError, MapError, ParamError
from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.maps import GridMap, default_map_path, load_map, save_map
from gridplan.visibility import VisibilityKernel, visibility_windows
from gridplan.workspace import Workspace, make_workspace

__version__ = "0.1.0"

__all__ = [
    "Certificate",
    "GridMap",
    "GridplanError",
    "MapError",
    "OfficeSpec",
    "ParamError",
    "VisibilityKernel",
    "Workspace",
    "__version__",
    "certify",
    "default_map_path",
    "generate_office",
    "load_map",
    "make_workspace",
    "save_map",
    "visibility_windows",
]
