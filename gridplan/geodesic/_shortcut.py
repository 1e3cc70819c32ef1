"""Taut paths out of Dijkstra trees: line-of-sight shortcuts along each tree, root first.

Per source, only the nodes on its tree paths to the wanted targets are visited, each once,
parents before children: a node keeps its parent's anchor (the last bend of the parent's taut
path) when that anchor sees it, else it bends at its parent. The anchors form a tree again,
whose polylines are never longer than the tree paths (triangle inequality).
"""
from __future__ import annotations

import numpy as np

from gridplan.los import segments_free_doubled


def mark_paths(flat_pred, n_nodes, roots, rows, dst):
    """Flat ids ``r * n_nodes + v`` of the nodes v on the paths from ``roots[r]`` to ``dst[k]``
    in tree ``r = rows[k]`` (``flat_pred``: the trees' predecessors, flattened), roots
    excluded, each once."""
    marked = np.zeros(flat_pred.size, dtype=bool)
    out = []
    r, v = rows.astype(np.int64), dst.astype(np.int64)
    while r.size:
        r, v = r[v != roots[r]], v[v != roots[r]]
        flat = np.unique(r * n_nodes + v)  # paths that meet go on as one
        flat = flat[~marked[flat]]
        marked[flat] = True
        out.append(flat)
        r = flat // n_nodes
        v = flat_pred[flat].astype(np.int64)
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def _depths(parent_pos):
    """Depth below the root of each marked node, by pointer doubling (``parent_pos``: index of
    the parent among the marked nodes, -1 for a child of the root)."""
    depth = np.ones(parent_pos.size, dtype=np.int64)
    up = parent_pos.copy()
    live = np.nonzero(up >= 0)[0]
    while live.size:
        depth[live] += depth[up[live]]
        up[live] = up[up[live]]
        live = live[up[live] >= 0]
    return depth


def _sight(skip, skip_t, xy2, a, b):
    """Free flags for segments between nodes a and b, each distinct segment checked once
    (trees of different roots often share their paths)."""
    key, back = np.unique(a * xy2.shape[0] + b, return_inverse=True)
    a, b = np.divmod(key, xy2.shape[0])
    return segments_free_doubled(skip, skip_t, xy2[a], xy2[b])[back.ravel()]


def taut_trees(skip, skip_t, xy2, pred, src, dst):
    """Pull the tree paths ``src[k] -> dst[k]`` taut (tree ``src[k]`` = row of ``pred``).

    Returns ``(anchors, lengths)``: ``anchors``, int32 like ``pred``, holds each visited
    node's previous bend (``pred`` elsewhere), and ``lengths[k]`` the length (cells) of the
    anchor polyline from ``src[k]`` to ``dst[k]``.
    """
    n_nodes = pred.shape[1]
    flat_pred = pred.reshape(-1)
    flat = mark_paths(flat_pred, n_nodes, np.arange(pred.shape[0]), src, dst)
    pos = np.full(flat_pred.size, -1, dtype=np.int64)
    pos[flat] = np.arange(flat.size)
    root = flat // n_nodes
    node = flat - root * n_nodes
    parent = flat_pred[flat].astype(np.int64)
    parent_pos = pos[root * n_nodes + parent]  # -1: the parent is the root
    depth = _depths(parent_pos)
    order = np.argsort(depth, kind="stable")
    level_end = np.searchsorted(depth[order], np.arange(1, depth.max(initial=0) + 1), "right")
    anchors = pred.astype(np.int32, copy=True)
    flat_anchor = anchors.reshape(-1)
    g = np.zeros(flat.size)  # taut length from the root
    start = 0
    for end in level_end:
        idx = order[start:end]
        start = end
        v, u, pp = node[idx], parent[idx], parent_pos[idx]
        inner = np.nonzero(pp >= 0)[0]  # children of the root keep it as their bend
        a = u.copy()
        a[inner] = flat_anchor[flat[pp[inner]]]
        sees = np.zeros(idx.size, dtype=bool)
        sees[inner] = _sight(skip, skip_t, xy2, a[inner], v[inner])
        bend = np.where(sees, a, u)
        bend_pos = np.where(sees, pos[root[idx] * n_nodes + a], pp)
        flat_anchor[flat[idx]] = bend
        g[idx] = np.where(bend_pos >= 0, g[bend_pos], 0.0) + 0.5 * np.hypot(*(xy2[v] - xy2[bend]).T)
    lengths = g[pos[src.astype(np.int64) * n_nodes + dst]]
    return anchors, lengths
