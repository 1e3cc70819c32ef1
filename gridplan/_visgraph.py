"""The visibility graph over points and corners: candidate pairs, tangency pruning, LOS edges."""
from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from gridplan._corners import Corners
from gridplan._los import segments_free_doubled

_CHUNK_PAIRS = 1 << 21
_PRUNE_PASSES = 3
_POINT_NEIGHBOURS = 32  # each point also tries its nearest corners beyond the radius


def tangent(quadrant: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Whether leaving a corner with blocked cell at ``quadrant`` in direction ``d2`` can be part
    of a taut path: the line must graze the blocked cell, not head into it or away from it."""
    qy, qx = quadrant[..., 0], quadrant[..., 1]
    pinch = (qy == 0) & (qx == 0)
    return pinch | ((qy * d2[..., 0] > 0) != (qx * d2[..., 1] > 0))


def _sign_code(v: np.ndarray) -> np.ndarray:
    """Rows of sign pairs (row, col) as one code in 0..8; ``8 - code`` is the code of ``-v``."""
    s = np.sign(v).astype(np.int8) + 1
    return s[..., 0] * 3 + s[..., 1]


# _TANGENT[quadrant code, direction code] = tangent(quadrant, direction)
_SIGNS = np.array([(y, x) for y in (-1, 0, 1) for x in (-1, 0, 1)])
_TANGENT = tangent(_SIGNS[:, None, :], _SIGNS[None, :, :])


def _tangent_both(quad_code: np.ndarray, ij: np.ndarray, ia: np.ndarray, ib: np.ndarray):
    """``tangent`` at both ends of the corner pairs (ia, ib), by table look-up."""
    d = _sign_code(ij[ib] - ij[ia])
    return _TANGENT[quad_code[ia], d] & _TANGENT[quad_code[ib], 8 - d]


def _through_corner(is_corner: np.ndarray, ij: np.ndarray, ia: np.ndarray, ib: np.ndarray):
    """Whether the slanted segment between corners ia and ib passes through a third corner.

    Such an edge is redundant: its pieces are edges too (shorter, free if it is, and taut at
    the middle corner, which a slanted line through it grazes), with the same total length.
    """
    p, d = ij[ia], ij[ib] - ij[ia]
    steps = np.gcd(d[:, 0], d[:, 1])
    steps[(d[:, 0] == 0) | (d[:, 1] == 0)] = 1  # along an edge the middle corner is not taut
    hit = np.zeros(ia.size, dtype=bool)
    todo = np.nonzero(steps > 1)[0]
    t = 1
    while todo.size:
        mid = p[todo] + d[todo] * t // steps[todo, None]
        hit[todo] = is_corner[mid[:, 0], mid[:, 1]]
        t += 1
        todo = todo[~hit[todo] & (steps[todo] > t)]
    return hit


def _free_pairs(blocked, blocked_t, xy2, a, b):
    """The pairs (a, b) of node indices whose segment is free, checked in chunks."""
    keep = []
    for s in range(0, a.size, _CHUNK_PAIRS):
        aa, bb = a[s:s + _CHUNK_PAIRS], b[s:s + _CHUNK_PAIRS]
        ok = segments_free_doubled(blocked, blocked_t, xy2[aa], xy2[bb])
        keep.append(np.stack([aa[ok], bb[ok]], axis=1))
    return np.concatenate(keep) if keep else np.zeros((0, 2), np.int64)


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


def _all_pairs_blocks(k: int):
    """All pairs (a < b) of k corners, a block of rows at a time."""
    rows = max(1, _CHUNK_PAIRS // k)
    for s in range(0, k, rows):
        ia, ib = np.meshgrid(np.arange(s, min(s + rows, k)), np.arange(k), indexing="ij")
        upper = ib > ia
        yield ia[upper], ib[upper]


def build_graph(blocked, blocked_t, points2: np.ndarray, corners: Corners, radius_px: float,
                point_radius_px: float = np.inf):
    """Node coordinates (doubled ints: points first, then corners) and the sparse symmetric
    graph of free, taut segments between them, weighted by length in cells. Point pairs are
    joined within ``point_radius_px`` (default: every pair)."""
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
    tree = cKDTree(corners.ij) if k else None
    if k:
        if np.isfinite(radius_px):
            ball = tree.query_ball_point(points2 / 2.0, radius_px)
            _, knn = tree.query(points2 / 2.0, k=min(_POINT_NEIGHBOURS, k))
            pc = np.unique(np.concatenate([
                np.stack([np.repeat(np.arange(n), [len(c) for c in ball]),
                          np.concatenate([np.asarray(c, np.int64) for c in ball])], axis=1),
                np.stack([np.repeat(np.arange(n), knn.reshape(n, -1).shape[1]),
                          knn.ravel()], axis=1)]), axis=0)
            pa, cb = pc[:, 0], pc[:, 1]
        else:
            pa, cb = (g.ravel() for g in np.meshgrid(np.arange(n), np.arange(k), indexing="ij"))
        ok = tangent(quad[cb], xy2[pa] - xy2[n + cb])
        edges.append(_free_pairs(blocked, blocked_t, xy2, pa[ok], n + cb[ok]))
    # corner - corner: taut at both ends, within radius_px of each other
    if k > 1:
        if np.isfinite(radius_px):
            blocks = [tree.query_pairs(radius_px, output_type="ndarray").T]
        else:
            blocks = _all_pairs_blocks(k)
        quad_code = _sign_code(quad)
        is_corner = np.zeros(corners.ij.max(axis=0) + 1, dtype=bool)
        is_corner[corners.ij[:, 0], corners.ij[:, 1]] = True
        for ia, ib in blocks:
            ia, ib = (v[_tangent_both(quad_code, corners.ij, ia, ib)] for v in (ia, ib))
            ok = ~_through_corner(is_corner, corners.ij, ia, ib)
            edges.append(_free_pairs(blocked, blocked_t, xy2, n + ia[ok], n + ib[ok]))
    e = _drop_dead_ends(np.concatenate(edges), xy2, quad, n)
    length = 0.5 * np.hypot(*(xy2[e[:, 0]] - xy2[e[:, 1]]).T)
    graph = sparse.coo_matrix((length, (e[:, 0], e[:, 1])), shape=(n + k, n + k)).tocsr()
    return xy2, graph
