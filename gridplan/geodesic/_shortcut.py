"""Taut paths out of Dijkstra trees: line-of-sight shortcuts along each tree, root first.

Per source, only the nodes on its tree paths to the wanted targets are visited, each once,
parents before children: a node keeps its parent's anchor (the last bend of the parent's taut
path) when that anchor sees it, else it bends at its parent. The anchors form a tree again,
whose polylines are never longer than the tree paths (triangle inequality). The kernel:
``gridplan.kernels.geodesic_numba.taut_rows``, slices of the trees in threads.
"""
from __future__ import annotations

import numpy as np

from gridplan.geodesic._trees import run_sliced
from gridplan.kernels.geodesic_numba import taut_rows


def taut_trees(skip, skip_t, xy2, pred, wanted):
    """Pull the tree paths ``s -> j`` taut for every ``wanted[s, j]`` (tree s = row s of
    ``pred``, rooted at node s; bool (n, n), over the first n nodes).

    Returns ``(anchors, lengths)``: ``anchors``, int32 like ``pred``, holds each visited
    node's previous bend (``pred`` elsewhere), and ``lengths[s, j]`` the length (cells) of the
    anchor polyline from s to j (inf where not wanted).
    """
    anchors = pred.astype(np.int32, copy=True)
    lengths = np.full(wanted.shape, np.inf)
    xy2 = np.ascontiguousarray(xy2, dtype=np.int64)
    wanted = np.ascontiguousarray(wanted, dtype=bool)
    run_sliced(pred.shape[0], lambda lo, hi: taut_rows(skip, skip_t, xy2, lo, pred[lo:hi], wanted[lo:hi],
                                                       anchors[lo:hi], lengths[lo:hi]))
    return anchors, lengths
