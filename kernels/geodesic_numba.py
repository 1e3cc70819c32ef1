"""numba kernels of the geodesic stage: exact segment sight, Dijkstra rows, taut trees.

- ``segments_free_pairs``: the march of :func:`gridplan.los.segments_free_doubled`, one segment
  at a time with early exit (the same float64 floor / ceil per column, the same skip grids):
  the same flags;
- ``dijkstra_rows``: Dijkstra over a CSR graph from each source (binary heap, a node keeps the
  first predecessor that reached it at its final distance; ``limit`` as scipy's), writing the
  distances to the first ``n_points`` nodes and the tree's predecessors (-9999 at the root and
  unreached nodes, as ``scipy.sparse.csgraph``);
- ``mark_rows``: the nodes on each tree's paths to the points it reached;
- ``taut_rows``: the tree paths to wanted points pulled taut from the root
  (:mod:`gridplan.geodesic._shortcut` describes the rule).

Every kernel releases the GIL: the host runs slices of the sources in threads.

>>> import numpy as np
>>> from gridplan.los import pad_blocked
>>> free = np.ones((3, 3), bool); free[1, 1] = False
>>> skip, skip_t = pad_blocked(free)
>>> a = np.array([[1, 1], [1, 1]]); b = np.array([[5, 5], [1, 5]])
>>> segments_free_pairs(skip, skip_t, a, b).tolist()
[False, True]
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)
NO_PRED = -9999


@nb.njit(**_JIT)
def _march(skip, y0, x0, y1, x1):
    """Whether the x-major segment (|dx| >= |dy|, dx > 0, doubled ints) on the padded skip
    grid ``skip`` is free: ``gridplan.los._march`` for one segment."""
    width = skip.shape[1]
    k = float(x0 // 2)
    k_last = float((x1 + 1) // 2 - 1)
    x0f, x1f = float(x0), float(x1)
    dy = float(y1 - y0)
    den = 2.0 * (x1 - x0)
    base = y0 * (x1 - x0) * 1.0
    while k <= k_last:
        xa = max(2.0 * k, x0f)
        xb = min(2.0 * k + 2.0, x1f)
        na = base + (xa - x0f) * dy
        nb_ = base + (xb - x0f) * dy
        j_lo = math.floor(min(na, nb_) / den)
        j_hi = math.ceil(max(na, nb_) / den) - 1.0
        on_line = j_hi < j_lo
        r_lo = int(j_lo + 1.0)
        col = int(k + 1.0)
        s_lo = skip[r_lo, col]
        s_hi = skip[r_lo - 1, col] if on_line else skip[r_lo + int(j_hi - j_lo), col]
        if max(s_lo, s_hi) == 0 or (not on_line and min(s_lo, s_hi) == 0):
            return False
        k += max(s_lo, s_hi)
    return True


@nb.njit(**_JIT)
def segment_free2(skip, skip_t, ay, ax, by, bx):
    """Whether the segment between doubled (row, col) points a and b is free (zero length:
    True; its point is the caller's to check)."""
    dy, dx = by - ay, bx - ax
    if dy == 0 and dx == 0:
        return True
    if abs(dx) >= abs(dy):
        if bx < ax:
            return _march(skip, by, bx, ay, ax)
        return _march(skip, ay, ax, by, bx)
    if by < ay:
        return _march(skip_t, bx, by, ax, ay)
    return _march(skip_t, ax, ay, bx, by)


@nb.njit(**_JIT)
def segments_free_pairs(skip, skip_t, a2, b2):
    """``segment_free2`` for each pair of rows of ``a2``, ``b2`` (int64 (n, 2)): bool (n,)."""
    out = np.empty(a2.shape[0], dtype=np.bool_)
    for i in range(a2.shape[0]):
        out[i] = segment_free2(skip, skip_t, a2[i, 0], a2[i, 1], b2[i, 0], b2[i, 1])
    return out


@nb.njit(**_JIT)
def _sift_up(key, node, pos, i):
    """Move heap entry i up to its place (binary heap of ``key``, ``node``; ``pos[v]``: the
    entry of node v)."""
    k, v = key[i], node[i]
    while i > 0:
        up = (i - 1) >> 1
        if key[up] <= k:
            break
        key[i], node[i] = key[up], node[up]
        pos[node[i]] = i
        i = up
    key[i], node[i] = k, v
    pos[v] = i


@nb.njit(**_JIT)
def _sift_down(key, node, pos, i, size):
    k, v = key[i], node[i]
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and key[child + 1] < key[child]:
            child += 1
        if key[child] >= k:
            break
        key[i], node[i] = key[child], node[child]
        pos[node[i]] = i
        i = child
    key[i], node[i] = k, v
    pos[v] = i


@nb.njit(**_JIT)
def dijkstra_rows(indptr, indices, weights, sources, limit, stop_px, dist_pts, pred):
    """Row s: Dijkstra from node ``sources[s]`` (an indexed binary heap, decrease-key);
    ``dist_pts[s, j]`` its distance to node j (j < dist_pts.shape[1]; inf when not settled:
    unreached, beyond ``limit``, or left by the stop), ``pred[s]`` the tree.

    Stop: once every point j > ``sources[s]`` is settled and the last settled distance
    exceeds ``stop_px`` (inf: settle everything within ``limit``).
    """
    n_nodes = indptr.shape[0] - 1
    n_points = dist_pts.shape[1]
    dist = np.empty(n_nodes)
    done = np.empty(n_nodes, dtype=np.bool_)
    pos = np.empty(n_nodes, dtype=np.int64)
    key = np.empty(n_nodes)
    node = np.empty(n_nodes, dtype=np.int64)
    for s in range(sources.shape[0]):
        for v in range(n_nodes):
            dist[v] = np.inf
            done[v] = False
            pos[v] = -1
            pred[s, v] = NO_PRED
        src = sources[s]
        left = max(n_points - 1 - src, 0)  # points after the source still to settle
        dist[src] = 0.0
        key[0], node[0], pos[src] = 0.0, src, 0
        size = 1
        while size > 0:
            d, v = key[0], node[0]
            size -= 1
            pos[v] = -1
            if size > 0:
                key[0], node[0] = key[size], node[size]
                _sift_down(key, node, pos, 0, size)
            done[v] = True
            if src < v < n_points:
                left -= 1
            if left == 0 and d > stop_px:
                break
            for e in range(indptr[v], indptr[v + 1]):
                u = indices[e]
                nd = d + weights[e]
                if nd < dist[u] and nd <= limit and not done[u]:
                    dist[u] = nd
                    pred[s, u] = v
                    i = pos[u]
                    if i < 0:
                        i = size
                        size += 1
                    key[i], node[i] = nd, u
                    _sift_up(key, node, pos, i)
        for j in range(n_points):
            dist_pts[s, j] = dist[j] if done[j] else np.inf


@nb.njit(**_JIT)
def mark_rows(pred, sources, reached, keep):
    """``keep[v] = True`` for every node v on the path of tree s (root ``sources[s]``) to each
    point j with ``reached[s, j]``, roots included."""
    seen = np.zeros(pred.shape[1], dtype=np.int64) - 1
    for s in range(sources.shape[0]):
        root = sources[s]
        keep[root] = True
        for j in range(reached.shape[1]):
            if not reached[s, j]:
                continue
            v = j
            while v != root and seen[v] != s:
                seen[v] = s
                keep[v] = True
                v = pred[s, v]


@nb.njit(**_JIT)
def taut_rows(skip, skip_t, xy2, first, pred, wanted, anchors, lengths):
    """Row s (the tree of root node ``first + s``): for each point j with ``wanted[s, j]``, the
    tree path to j pulled taut from the root: ``anchors[s, v]`` the previous bend of each visited node v
    (``pred`` elsewhere, copied in by the caller), ``lengths[s, j]`` the bends' polyline
    length (cells; the caller's fill elsewhere). A node keeps its parent's anchor when that
    anchor sees it, else it bends at its parent; children of the root bend at the root."""
    n_nodes = pred.shape[1]
    g = np.zeros(n_nodes)
    stamp = np.zeros(n_nodes, dtype=np.int64) - 1
    stack = np.empty(n_nodes, dtype=np.int64)
    for s in range(pred.shape[0]):
        root = first + s
        for j in range(wanted.shape[1]):
            if not wanted[s, j] or j == root or pred[s, j] == NO_PRED:
                continue
            top = 0
            v = j
            while v != root and stamp[v] != s:  # up to the root or a node already pulled taut
                stack[top] = v
                top += 1
                v = pred[s, v]
            while top > 0:  # parents before children
                top -= 1
                v = stack[top]
                u = pred[s, v]
                bend = u
                if u != root:
                    a = anchors[s, u]
                    if segment_free2(skip, skip_t, xy2[a, 0], xy2[a, 1], xy2[v, 0], xy2[v, 1]):
                        bend = a
                anchors[s, v] = bend
                base = g[bend] if bend != root else 0.0
                g[v] = base + 0.5 * math.hypot(xy2[v, 0] - xy2[bend, 0], xy2[v, 1] - xy2[bend, 1])
                stamp[v] = s
            lengths[s, j] = g[j]


@nb.njit(**_JIT)
def corner_edges(ij, quad9, tangent, radius2, bucket, start, n_cols, lo, hi, skip, skip_t):
    """The free, taut corner pairs (p, q) within squared distance ``radius2``, for p in
    ``lo..hi-1`` < q (int64 (m, 2)). Corners come sorted by ``bucket`` (row-major squares at
    least the radius wide, ``n_cols`` a row; ``start[b]``: where bucket b begins), so each
    pair is met once, from its first corner: the rest of its own bucket, the next bucket of
    its row and three of the next row. Taut: ``tangent[quad9[p] + d]`` at both ends, ``d`` the
    sign code ``3 sign(dy) + sign(dx) + 4`` of the direction leaving the corner."""
    n_buckets = start.shape[0] - 1
    out = np.empty((1024, 2), dtype=np.int64)
    m = 0
    for p in range(lo, hi):
        yp, xp = ij[p, 0], ij[p, 1]
        b0 = bucket[p]
        br, bc = b0 // n_cols, b0 % n_cols
        for k in range(5):
            if k == 0:
                first, last = p + 1, start[b0 + 1]
            else:
                r, c = (br, bc + 1) if k == 1 else (br + 1, bc + k - 3)
                if c < 0 or c >= n_cols or r * n_cols + c >= n_buckets:
                    continue
                first, last = start[r * n_cols + c], start[r * n_cols + c + 1]
            for q in range(first, last):
                dy, dx = ij[q, 0] - yp, ij[q, 1] - xp
                if float(dy * dy + dx * dx) > radius2:
                    continue
                d = 4 + (3 if dy > 0 else -3 if dy < 0 else 0) + (1 if dx > 0 else -1 if dx < 0 else 0)
                if not (tangent[quad9[p] + d] and tangent[quad9[q] + 8 - d]):
                    continue
                if not segment_free2(skip, skip_t, 2 * yp, 2 * xp, 2 * ij[q, 0], 2 * ij[q, 1]):
                    continue
                if m == out.shape[0]:
                    grown = np.empty((2 * m, 2), dtype=np.int64)
                    for t in range(m):
                        grown[t, 0], grown[t, 1] = out[t, 0], out[t, 1]
                    out = grown
                out[m, 0], out[m, 1] = p, q
                m += 1
    return out[:m].copy()
