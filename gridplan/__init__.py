"""gridplan: multi-robot inspection planning on floor plans.

Place sensing locations (guards) so that every reachable free cell is seen, then give each
robot a closed route from the start so that the longest route is as short as possible.
"""
from gridplan.errors import GridplanError, MapError, ParamError

__version__ = "0.1.0"

__all__ = ["GridplanError", "MapError", "ParamError", "__version__"]
