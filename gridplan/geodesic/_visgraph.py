"""The visibility graph over points and corners: candidate pairs, tangency pruning, LOS edges."""
from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from gridplan.geodesic._corners import Corners
from gridplan.geodesic._trees import run_sliced
from gridplan.kernels.geodesic_numba import corner_edges, segments_free_pairs

_PRUNE_PASSES = 3
_POINT_NEIGHBOURS = 32  # each point also tries its nearest corners beyond the radius


def tangent(quadrant: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Whether leaving a corner with blocked cell at ``quadrant`` in direction ``d2`` can be part
    of a taut path: the line must graze the blocked cell, not head into it or away from it."""
    qy, qx = quadrant[..., 0], quadrant[..., 1]
    pinch = (qy == 0) & (qx == 0)
    return pinch | ((qy * d2[..., 0] > 0) != (qx * d2[..., 1] > 0))


def _sign_code(dy: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Signs of (dy, dx) as one code in 0..8; ``8 - code`` is the code of ``(-dy, -dx)``."""
    return 3 * np.sign(dy) + np.sign(dx) + 4


# _TANGENT[9 * quadrant code + direction code] = tangent(quadrant, direction)
_SIGNS = np.array([(y, x) for y in (-1, 0, 1) for x in (-1, 0, 1)])
_TANGENT = tangent(_SIGNS[:, None, :], _SIGNS[None, :, :]).ravel()


def _corner_pairs(blocked, blocked_t, corners: Corners, radius_px: float) -> np.ndarray:
    """The free corner pairs (int64 (m, 2), corner indices) taut at both ends, within
    ``radius_px`` (numba: corners bucketed in squares of the radius, slices in threads)."""
    if corners.ij.shape[0] < 2:
        return np.zeros((0, 2), np.int64)
    side = int(min(np.ceil(radius_px), corners.ij.max() + 1))
    n_cols = int(corners.ij[:, 1].max()) // side + 1
    bucket_of = (corners.ij[:, 0] // side) * n_cols + corners.ij[:, 1] // side
    order = np.argsort(bucket_of, kind="stable")
    bucket = np.ascontiguousarray(bucket_of[order], dtype=np.int64)
    start = np.searchsorted(bucket, np.arange(int(bucket[-1]) + 2)).astype(np.int64)
    ij = np.ascontiguousarray(corners.ij[order], dtype=np.int64)
    quad9 = (9 * _sign_code(*corners.quadrant[order].astype(np.int64).T)).astype(np.int64)
    parts = {}

    def work(lo, hi):
        parts[lo] = corner_edges(ij, quad9, _TANGENT, float(radius_px) ** 2, bucket, start,
                                 n_cols, lo, hi, blocked, blocked_t)

    run_sliced(ij.shape[0], work)
    return order[np.concatenate([parts[lo] for lo in sorted(parts)])]


def _free_pairs(blocked, blocked_t, xy2, a, b):
    """The pairs (a, b) of node indices whose segment is free (numba, slices in threads)."""
    ok = np.zeros(a.size, dtype=bool)

    def work(lo, hi):
        ok[lo:hi] = segments_free_pairs(blocked, blocked_t, xy2[a[lo:hi]], xy2[b[lo:hi]])

    run_sliced(a.size, work)
    return np.stack([a[ok], b[ok]], axis=1).astype(np.int64)


def _drop_dead_ends(e: np.ndarray, xy2: np.ndarray, quad: np.ndarray, n: int) -> np.ndarray:
    """Edges left once corners that no taut path can bend at are removed, repeatedly.

    A shortest path bends at a corner around its blocked cell: it arrives on one side of the
    cell (taut direction with the row sign of the cell) and leaves on the other (column sign).
    A corner (not a pinch) with taut edges on one side only is never passed through. Each
    pass may expose more such corners; a few passes catch nearly all.
    """
    for _ in range(_PRUNE_PASSES):
        ends = np.concatenate([e, e[:, ::-1]])
        at_corner = ends[:, 0] >= n
        u, v = ends[at_corner, 0], ends[at_corner, 1]
        q = quad[u - n]
        d2 = xy2[v] - xy2[u]
        has_row = np.zeros(xy2.shape[0], dtype=bool)
        has_col = np.zeros(xy2.shape[0], dtype=bool)
        has_row[u[q[:, 0] * d2[:, 0] > 0]] = True
        has_col[u[q[:, 1] * d2[:, 1] > 0]] = True
        dead = ~(has_row & has_col)
        dead[:n] = False
        dead[n:] &= (quad != 0).any(axis=1)
        drop = dead[e[:, 0]] | dead[e[:, 1]]
        if not drop.any():
            break
        e = e[~drop]
    return e


def build_graph(blocked, blocked_t, points2: np.ndarray, corners: Corners, radius_px: float,
                point_radius_px: float = np.inf):
    """Node coordinates (doubled ints: points first, then the corners that have edges) and the
    symmetric sparse graph (both directions of each edge) of free, taut segments between them,
    weighted by length in cells. Point pairs are joined within ``point_radius_px`` (default:
    every pair)."""
    n, k = points2.shape[0], corners.ij.shape[0]
    xy2 = np.concatenate([points2, 2 * corners.ij]).astype(np.int64)
    quad = corners.quadrant
    edges = []
    # point - point: every pair, or the pairs within point_radius_px
    if np.isfinite(point_radius_px):
        a, b = cKDTree(points2 / 2.0).query_pairs(point_radius_px, output_type="ndarray").T
    else:
        a, b = np.triu_indices(n, 1)
    edges.append(_free_pairs(blocked, blocked_t, xy2, a, b))
    # point - corner: taut at the corner, within radius_px (or among the nearest corners)
    if k:
        if np.isfinite(radius_px):
            tree = cKDTree(corners.ij)
            ball = tree.query_ball_point(points2 / 2.0, radius_px)
            _, knn = tree.query(points2 / 2.0, k=min(_POINT_NEIGHBOURS, k))
            pair = np.sort(np.concatenate([  # point * k + corner
                np.repeat(np.arange(n), [len(c) for c in ball]) * k
                + np.concatenate([np.asarray(c, np.int64) for c in ball]),
                np.repeat(np.arange(n), knn.reshape(n, -1).shape[1]) * k + knn.ravel()]))
            pair = pair[np.r_[True, pair[1:] != pair[:-1]]]  # each once (np.unique: slower)
            pa, cb = np.divmod(pair, k)
        else:
            pa, cb = (g.ravel() for g in np.meshgrid(np.arange(n), np.arange(k), indexing="ij"))
        ok = tangent(quad[cb], xy2[pa] - xy2[n + cb])
        edges.append(_free_pairs(blocked, blocked_t, xy2, pa[ok], n + cb[ok]))
    # corner - corner: taut at both ends, within radius_px of each other
    if k > 1:
        edges.append(n + _corner_pairs(blocked, blocked_t, corners, radius_px))
    e = _drop_dead_ends(np.concatenate(edges), xy2, quad, n)
    used = np.zeros(n + k, dtype=bool)  # corners without edges leave the graph
    used[:n] = True
    used[e.ravel()] = True
    index = np.cumsum(used) - 1
    xy2, e = xy2[used], index[e]
    length = 0.5 * np.hypot(*(xy2[e[:, 0]] - xy2[e[:, 1]]).T)
    m = xy2.shape[0]
    graph = sparse.coo_matrix((np.concatenate([length, length]),
                               (np.concatenate(e.T), np.concatenate(e.T[::-1]))),
                              shape=(m, m)).tocsr()
    return xy2, graph
