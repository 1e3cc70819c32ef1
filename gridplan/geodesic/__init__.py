"""The geodesic stage: collision-free any-angle path lengths (and polylines) between points.

``distance_matrix(cspace, points_rc)`` -> ``GeodesicResult`` with ``lengths_px`` (n, n) and
``path(i, j)``. The method and its accuracy are described in :mod:`gridplan.geodesic.matrix`.
Modules, in the order the stage runs them:

- ``_corners``: the convex corners of the blocked region (the graph's extra nodes);
- ``_visgraph``: the visibility graph over points and corners (all pairs, or within a radius);
- ``matrix``: Dijkstra from every point, the core graph on big maps, ``GeodesicResult``;
- ``_trees``: the Dijkstra rows (``gridplan.kernels.geodesic_numba``), slices in threads;
- ``_shortcut``: shortest-path trees pulled taut from their roots (radius mode);
- ``_fallback``: string-pulled grid paths for pairs the reduced graph cannot connect.

Exact line of sight comes from :mod:`gridplan.los`, which the exact certificate also uses.

>>> import numpy as np
>>> free = np.ones((5, 5), bool); free[1:, 2] = False
>>> round(float(distance_matrix(free, [[2, 0], [2, 4]]).lengths_px[0, 1]), 3)
5.243
"""
from gridplan.geodesic.matrix import GeodesicResult, distance_matrix

__all__ = ["GeodesicResult", "distance_matrix"]
