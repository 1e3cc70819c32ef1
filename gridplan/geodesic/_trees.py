"""Shortest-path trees from many sources (numba Dijkstra, ``gridplan.kernels.geodesic_numba``),
slices of the sources run in threads (the kernels release the GIL; each row is computed on
its own, so the result does not depend on the slicing).

>>> import numpy as np
>>> from scipy import sparse
>>> g = sparse.csr_matrix(np.array([[0, 1.0, 4.0], [1.0, 0, 2.0], [4.0, 2.0, 0]]))
>>> dist, pred = shortest_trees(g, np.array([0]), 3)
>>> dist.tolist(), pred.tolist()
([[0.0, 1.0, 3.0]], [[-9999, 0, 1]])
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from gridplan.kernels.geodesic_numba import dijkstra_rows, mark_rows

_ROWS_PER_SLICE = 16  # fewer rows than this per thread: not worth a thread


def _workers() -> int:
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def run_sliced(n_rows: int, work) -> None:
    """``work(lo, hi)`` over slices of ``range(n_rows)``, a few slices per CPU core, in threads."""
    workers = min(_workers(), max(1, n_rows // _ROWS_PER_SLICE))
    if workers == 1:
        work(0, n_rows)
        return
    bounds = np.linspace(0, n_rows, 4 * workers + 1).round().astype(int)  # balance uneven rows
    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(lambda i: work(bounds[i], bounds[i + 1]), range(4 * workers)))


def csr_arrays(graph):
    """(indptr, indices, weights) of a scipy CSR graph in the kernels' dtypes."""
    return (np.ascontiguousarray(graph.indptr, dtype=np.int64),
            np.ascontiguousarray(graph.indices, dtype=np.int64),
            np.ascontiguousarray(graph.data, dtype=np.float64))


def shortest_trees(graph, sources: np.ndarray, n_points: int, stop_px: float = np.inf):
    """Dijkstra from each source node: ``dist`` (float (S, n_points), to nodes 0..n_points-1)
    and ``pred`` (int32 (S, nodes), -9999 at the root and unreached nodes). Each tree stops
    once it has settled every point after its source and everything up to ``stop_px``
    (``dist`` is inf at the points it left; inf: full trees)."""
    arrays = csr_arrays(graph)
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    dist = np.empty((sources.size, n_points))
    pred = np.empty((sources.size, graph.shape[0]), dtype=np.int32)
    run_sliced(sources.size, lambda lo, hi: dijkstra_rows(*arrays, sources[lo:hi], np.inf, float(stop_px),
                                                          dist[lo:hi], pred[lo:hi]))
    return dist, pred


def tree_nodes(graph, sources: np.ndarray, n_points: int, limit_px: float = np.inf) -> np.ndarray:
    """bool (nodes,): the nodes on the shortest-path trees of ``sources`` to every point (nodes
    0..n_points-1) within ``limit_px``, sources included; each slice's trees are dropped once
    marked."""
    arrays = csr_arrays(graph)
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    keep = np.zeros(graph.shape[0], dtype=bool)

    def work(lo, hi):
        dist = np.empty((hi - lo, n_points))
        pred = np.empty((hi - lo, graph.shape[0]), dtype=np.int32)
        dijkstra_rows(*arrays, sources[lo:hi], float(limit_px), np.inf, dist, pred)
        mark_rows(pred, sources[lo:hi], np.isfinite(dist), keep)  # only ever sets True

    run_sliced(sources.size, work)
    return keep
