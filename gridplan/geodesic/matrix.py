"""Collision-free any-angle path lengths between points of the configuration space.

The method: a visibility graph whose nodes are the points and the convex corners of the
blocked region (lattice points where one of the four cells is blocked, or two diagonal ones),
with an edge wherever the straight segment is free (:mod:`gridplan.los`: it stays in closed
free cells; touching a corner is allowed) and taut at its corner ends; then Dijkstra from every
point (numba, ``_trees``). Every length is the length of the polyline that ``path``
returns, and every segment of it is checked exactly, in integer arithmetic.

Accuracy: in exact mode (``corner_radius_px=inf``, the default up to ``EXACT_MAX_CORNERS``
corners) the lengths are the true shortest paths in the union of closed free cells between the
cell centres: the tests check this against Dijkstra over *every* lattice point and cell centre
on random small maps. Noisy scan maps have tens of thousands of corners (willow-full-0.05:
24 288); there corners are joined only within ``DEFAULT_RADIUS_PX`` (points also to their 32
nearest corners), so long straight lines become chains of corner hops. Dijkstra from every
point then runs on a *core* of that graph (``_core_graph``: the nodes on the trees of a few
spread points and on every point's trees up to ``CORE_LOCAL_PX``; on willow-full-0.05 2.4 k of
16 k nodes), and each tree is pulled taut from its root (:mod:`gridplan.geodesic._shortcut`); a pair
keeps the shorter of its two trees' paths. The lengths are upper bounds, measured in
``bench/RESULTS.md`` (*Geodesic distances*) against the exact graph (willow-full at 0.1 m) and
against a 256 px radius (willow-full-0.05; the radius-limited graph sometimes detours through
corner chains). A pair that the limited graph cannot connect although the cells are
8-connected gets an 8-connected grid path, string-pulled (``fallback``).

Also useful: ``path(i, j)`` gives the polyline for the BP step "shortest path from the nearest
guard"; the nearest point of each point by path length is ``lengths_px.argmin`` off the
diagonal. Paths to arbitrary cells are not offered (add the cells as points).

>>> free = np.ones((5, 5), bool); free[1:, 2] = False
>>> res = distance_matrix(free, [[2, 0], [2, 4]])
>>> round(float(res.lengths_px[0, 1]), 3)  # around the wall, bending at (1, 2) and (1, 3)
5.243
>>> res.path(0, 1).tolist()
[[2.5, 0.5], [1.0, 2.0], [1.0, 3.0], [2.5, 4.5]]
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.sparse import csgraph

from gridplan.errors import GridplanError, ParamError
from gridplan.geodesic._corners import find_corners
from gridplan.geodesic._fallback import grid_path
from gridplan.geodesic._shortcut import taut_trees
from gridplan.geodesic._trees import shortest_trees, tree_nodes
from gridplan.geodesic._visgraph import build_graph
from gridplan.los import pad_blocked_cone

log = logging.getLogger(__name__)

EXACT_MAX_CORNERS = 3000
DEFAULT_RADIUS_PX = 64.0
SHORTCUT_ALL_MAX_POINTS = 400  # above (radius mode): points joined and pulled taut within SHORTCUT_MAX_PX
SHORTCUT_MAX_PX = 512.0
CORE_SOURCES = 32  # radius mode: full Dijkstra trees from this many spread points, and
CORE_LOCAL_PX = 256.0  # trees limited to this length from every point, span the core graph


@dataclass(frozen=True)
class GeodesicResult:
    """All-pairs lengths (cells) and the paths behind them.

    ``lengths_px[i, j]``: length of ``path(i, j)``; symmetric, 0 on the diagonal, ``inf`` where
    unreachable. ``exact``: every corner was used, so the lengths are true shortest paths.
    ``n_corners``: corners in the graph. ``fallback``: pairs (i < j) routed on the grid.
    """

    lengths_px: np.ndarray
    points_rc: np.ndarray
    exact: bool
    n_corners: int
    fallback: tuple[tuple[int, int], ...]
    _nodes_rc: np.ndarray = field(repr=False)
    _pred: np.ndarray = field(repr=False)  # per unique cell (tree root): tree parents
    _anchors: np.ndarray = field(repr=False)  # per tree: previous bend of taut paths
    _tree_uu: np.ndarray = field(repr=False)  # unique-cell pair -> tree whose path is used
    _taut_uu: np.ndarray = field(repr=False)  # ... and whether its taut (anchor) path
    _source_of: np.ndarray = field(repr=False)
    _extra: dict = field(repr=False)  # (a < b) unique-cell pairs routed on the grid

    def path(self, i: int, j: int) -> np.ndarray:
        """Polyline (float (k, 2), (row, col), cell centre = r + 0.5) from point i to point j;
        empty (0, 2) when unreachable."""
        n = self.points_rc.shape[0]
        if not (0 <= i < n and 0 <= j < n):
            raise ParamError(f"point index ({i}, {j}) out of range for {n} points")
        if not np.isfinite(self.lengths_px[i, j]):
            return np.zeros((0, 2))
        a, b = int(self._source_of[i]), int(self._source_of[j])
        if (min(a, b), max(a, b)) in self._extra:
            poly = self._extra[(min(a, b), max(a, b))]
            return poly.copy() if a < b else poly[::-1].copy()
        root = int(self._tree_uu[a, b])
        up = (self._anchors if self._taut_uu[a, b] else self._pred)[root]
        chain = [b if root == a else a]
        while chain[-1] != root:
            chain.append(int(up[chain[-1]]))
        poly = self._nodes_rc[chain]  # from the far end to the root
        return poly[::-1].copy() if root == a else poly.copy()


def _check_inputs(cspace, points_rc):
    free = np.asarray(cspace)
    if free.ndim != 2 or free.dtype != bool:
        raise GridplanError(f"cspace must be a 2-D bool array, got {free.dtype} {free.shape}")
    pts = np.asarray(points_rc)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.issubdtype(pts.dtype, np.integer):
        raise GridplanError(f"points_rc must be int (n, 2), got {pts.dtype} {pts.shape}")
    h, w = free.shape
    outside = (pts[:, 0] < 0) | (pts[:, 0] >= h) | (pts[:, 1] < 0) | (pts[:, 1] >= w)
    if outside.any():
        k = int(np.argmax(outside))
        raise GridplanError(f"point {k} at {pts[k].tolist()} is outside the {h}x{w} map")
    on_blocked = ~free[pts[:, 0], pts[:, 1]]
    if on_blocked.any():
        k = int(np.argmax(on_blocked))
        raise GridplanError(f"point {k} at {pts[k].tolist()} is on a blocked cell")
    return free, pts.astype(np.int64)


def distance_matrix(cspace, points_rc, *, corner_radius_px: float | None = None
                    ) -> GeodesicResult:
    """Shortest collision-free any-angle path lengths (cells) between all pairs of points.

    ``cspace``: bool (H, W), True where the robot may be; ``points_rc``: int (n, 2) free cells.
    ``corner_radius_px``: corners are joined only within this distance (points also to their
    nearest corners); ``inf`` joins every pair (exact, cost grows with corners squared).
    Default: ``inf`` up to ``EXACT_MAX_CORNERS`` corners, else ``DEFAULT_RADIUS_PX``.
    See the module docstring for the method and its accuracy.
    """
    free, pts = _check_inputs(cspace, points_rc)
    if corner_radius_px is not None and not corner_radius_px > 0:
        raise ParamError(f"corner_radius_px must be > 0, got {corner_radius_px}")
    uniq, source_of = np.unique(pts, axis=0, return_inverse=True)
    source_of = source_of.ravel()
    corners = find_corners(free)
    if corner_radius_px is None:
        exact_ok = corners.ij.shape[0] <= EXACT_MAX_CORNERS
        corner_radius_px = np.inf if exact_ok else DEFAULT_RADIUS_PX
    exact = not np.isfinite(corner_radius_px)
    blocked, blocked_t = pad_blocked_cone(free)
    many = not exact and len(uniq) > SHORTCUT_ALL_MAX_POINTS
    xy2, graph = build_graph(blocked, blocked_t, 2 * uniq + 1, corners, corner_radius_px,
                             SHORTCUT_MAX_PX if many else np.inf)
    if not exact:
        xy2, graph = _core_graph(xy2, graph, len(uniq))
    # the trees used: the smaller point's to the larger (exact), or both trees of each pair
    # pulled taut (radius mode, up to SHORTCUT_MAX_PX apart with many points)
    stop_px = -1.0 if exact else SHORTCUT_MAX_PX * (1 + 1e-9) if many else np.inf
    dist, pred = shortest_trees(graph, np.arange(len(uniq)), len(uniq), stop_px)
    rows, cols = np.indices((len(uniq), len(uniq)))
    tree_uu = np.minimum(rows, cols)  # by default the smaller cell's tree
    dist_uu = dist[tree_uu, rows + cols - tree_uu]
    taut_uu = np.zeros(dist_uu.shape, dtype=bool)
    anchors = pred
    if not exact:  # chains of short hops: pull them taut, in both trees of each pair
        # many points: only pairs up to SHORTCUT_MAX_PX apart (the ones routes join); farther
        # pairs keep their corner-chain lengths, still lengths of real paths (``path``)
        taut_uu = np.isfinite(dist_uu) & (rows != cols)
        if many:
            taut_uu &= dist_uu <= SHORTCUT_MAX_PX
        anchors, taut_len = taut_trees(blocked, blocked_t, xy2, pred, taut_uu)
        own = (taut_len < taut_len.T) | ((taut_len == taut_len.T) & (rows < cols))
        tree_uu = np.where(taut_uu, np.where(own, rows, cols), tree_uu)
        dist_uu = np.where(taut_uu, np.minimum(taut_len, taut_len.T), dist_uu)
    lengths = _by_point(dist_uu, source_of)
    extra = {}
    fallback = () if exact else _repair_disconnected(free, (blocked, blocked_t), pts, lengths,
                                                     source_of, extra)
    return GeodesicResult(lengths, pts, exact, int(corners.ij.shape[0]), fallback, xy2 / 2.0,
                          pred, anchors, tree_uu, taut_uu, source_of, extra)


def _spread(points2: np.ndarray, k: int) -> np.ndarray:
    """Indices of k points spread over the map (farthest-point order from point 0)."""
    chosen = [0]
    gap = np.hypot(*(points2 - points2[0]).T)
    for _ in range(min(k, len(points2)) - 1):
        chosen.append(int(np.argmax(gap)))
        gap = np.minimum(gap, np.hypot(*(points2 - points2[chosen[-1]]).T))
    return np.unique(chosen)


def _core_graph(xy2, graph, n):
    """The subgraph of the nodes on shortest paths between points that matter: the full trees
    of ``CORE_SOURCES`` spread points (and of one point per component) to every point, and
    every point's tree up to ``CORE_LOCAL_PX``. Pairs up to that length keep their exact
    graph distance; farther pairs nearly always do (a few tenths of a percent otherwise, on
    willow-full-0.05). Returns the core's node coordinates (points first) and graph.
    """
    _, comp = csgraph.connected_components(graph, directed=False)
    _, first = np.unique(comp[:n], return_index=True)
    sources = np.union1d(_spread(xy2[:n], CORE_SOURCES), first)
    keep = tree_nodes(graph, sources, n) | tree_nodes(graph, np.arange(n), n, CORE_LOCAL_PX)
    keep[:n] = True
    idx = np.nonzero(keep)[0]
    return xy2[idx], graph[idx][:, idx]


def _by_point(dist_uu, source_of):
    """Point-pair lengths from unique-cell ones (0 between repeats of one cell)."""
    out = dist_uu[source_of[:, None], source_of[None, :]]
    out[source_of[:, None] == source_of[None, :]] = 0.0
    return out


def _repair_disconnected(free, skips, pts, lengths, source_of, extra):
    """Grid paths for pairs in one 8-connected component that the reduced graph left apart;
    fills ``lengths`` and ``extra`` (keyed by unique-cell pairs), returns the point pairs."""
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    lab = labels[pts[:, 0], pts[:, 1]]
    missing = ~np.isfinite(lengths) & (lab[:, None] == lab[None, :])
    repaired = []
    for i in np.unique(np.nonzero(missing)[0]):
        targets = [j for j in np.nonzero(missing[i])[0]
                   if j > i and not np.isfinite(lengths[i, j])]
        if not targets:
            continue
        for j, poly in zip(targets, grid_path(free, pts[i], pts[targets], skips)):
            length = float(np.hypot(*np.diff(poly, axis=0).T).sum())
            same = (source_of[:, None] == source_of[i]) & (source_of[None, :] == source_of[j])
            lengths[same | same.T] = length
            a, b = int(source_of[i]), int(source_of[j])
            extra[(min(a, b), max(a, b))] = poly if a < b else poly[::-1]
            repaired.append((int(i), int(j)))
    if repaired:
        log.info("geodesic: %d pairs routed on the grid (reduced corner set)", len(repaired))
    return tuple(repaired)
