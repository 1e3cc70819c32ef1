"""MinMax local search between routes (ours, beyond the paper).

Repeat: take the longest route; find the best relocation of one of its guards into another route
(next to one of its nearest points there) and the best exchange of one of its guards with one of
its nearest guards in another route, scored by the longer of the two changed routes; apply the
better one (relocation on a tie) if that is shorter than the longest route was, then 2-opt both
changed routes. Stop when no move shortens the longest route. Each accepted move makes the sorted
route lengths lexicographically smaller, so the search ends.

Several docks: ``depot`` may be one point index (every robot starts there) or one per route
(route ``s`` closed at ``depot[s]``, :func:`route_docks`); the docks stay fixed.

Candidate lists (a granular neighbourhood): a guard is only tried next to, or swapped with, its
``LocalSearchParams.neighbours`` nearest points (:func:`nearest_points`); an empty route is
always a candidate. With ``neighbours=None`` every place in every other route is tried. Ties go
to the lowest route, then the first guard of the longest route, then the first position.

Example::

    >>> import numpy as np
    >>> xy = np.array([[0., 0.], [1, 0], [2, 0], [-1, 0]])
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> routes, lengths = minmax_local_search([[1, 2, 3], []], d, depot=0)
    >>> max(lengths)                     # was 6: the second robot takes part of the work
    4.0
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gridplan.kernels.two_opt import improves_at, two_opt_routes
from gridplan.routing.params import LocalSearchParams


def route_docks(depot, m: int) -> np.ndarray:
    """``(m,)`` int64: the dock of each route, from one shared depot or one per route.

    >>> route_docks(0, 3).tolist(), route_docks([4, 5], 2).tolist()
    ([0, 0, 0], [4, 5])
    """
    docks = np.asarray(depot, np.int64)
    if docks.ndim == 0:
        return np.full(m, int(docks), np.int64)
    if docks.shape != (m,):
        raise ValueError(f"{docks.size} docks for {m} routes")
    return docks.copy()


def route_lengths(routes, dist: np.ndarray, depot) -> np.ndarray:
    """``(m,)``: each route's closed length from its dock (``depot``: shared or per route)."""
    docks = route_docks(depot, len(routes))
    return np.array([route_length(r, dist, int(d)) for r, d in zip(routes, docks)])


def route_length(route, dist: np.ndarray, depot: int) -> float:
    """Length of the closed tour depot -> route -> depot."""
    tour = _tour(route, depot)
    return float(dist[tour[:-1], tour[1:]].sum())


def _tour(route, depot) -> np.ndarray:
    return np.concatenate([[depot], np.asarray(route, dtype=np.int64), [depot]])


NEAREST_BLOCK_ROWS = 256


def nearest_points(dist: np.ndarray, depot, k: int | None) -> np.ndarray:
    """``(N, k)``: each point's ``k`` nearest other points, the depot (or every dock, given a
    sequence) excluded (nearest first, ties by index); ``k=None`` (or ``k`` >= the number of
    other guards): all of them, in index order. The docks' own rows are never asked.

    >>> d = np.abs(np.subtract.outer([0., 5, 1, 2], [0., 5, 1, 2]))
    >>> nearest_points(d, depot=0, k=1).ravel().tolist()
    [2, 3, 3, 2]
    """
    N = dist.shape[0]
    is_dock = np.zeros(N, bool)
    is_dock[np.asarray(depot, np.int64)] = True
    others_count = N - 1 - int(is_dock.sum())
    keep = min(others_count, others_count if k is None else int(k))
    if keep <= 0:
        return np.zeros((N, 0), np.int64)
    if k is None or keep == others_count:
        order = np.broadcast_to(np.arange(N), (N, N))
        others = (order != np.arange(N)[:, None]) & ~is_dock[order]
        first = np.argsort(~others, axis=1, kind="stable")[:, :keep]   # each row's first `keep` others
        return np.take_along_axis(order, first, axis=1)
    out = np.empty((N, keep), np.int64)
    for start in range(0, N, NEAREST_BLOCK_ROWS):    # a partition a row, not a sort (8000 points: 5.5 -> ~1 s)
        rows = np.arange(start, min(N, start + NEAREST_BLOCK_ROWS))
        allowed = np.broadcast_to(~is_dock, (len(rows), N)).copy()
        allowed[np.arange(len(rows)), rows] = False
        d = np.where(allowed, dist[rows], np.inf)
        kth = np.partition(d, keep - 1, axis=1)[:, keep - 1:keep]       # each row's keep-th value
        chosen = allowed & (d < kth)
        tied = allowed & (d == kth)
        need = keep - chosen.sum(axis=1, keepdims=True)
        chosen |= tied & (np.cumsum(tied, axis=1) <= need)             # ties at the cut: lowest index
        idx = np.nonzero(chosen)[1].reshape(len(rows), keep)            # index order in each row
        by_length = np.argsort(np.take_along_axis(d, idx, axis=1), axis=1, kind="stable")
        out[rows] = np.take_along_axis(idx, by_length, axis=1)         # nearest first, ties by index
    return out


class _Positions:
    """Where each point is: its route, index in that route's list, and tour neighbours.

    The docks belong to no route (``route == -1``)."""

    def __init__(self, routes, n_points: int, docks: np.ndarray):
        self.route = np.full(n_points, -1, np.int64)
        self.index = np.zeros(n_points, np.int64)
        self.prev = np.full(n_points, -1, np.int64)
        self.next = np.full(n_points, -1, np.int64)
        self.docks = docks
        for s, r in enumerate(routes):
            self.update(s, r)

    def update(self, s: int, route) -> None:
        if not route:
            return
        tour = _tour(route, self.docks[s])
        g = tour[1:-1]
        self.route[g], self.index[g] = s, np.arange(len(g))
        self.prev[g], self.next[g] = tour[:-2], tour[2:]


class _Around(NamedTuple):
    """The longest route's guards ``g`` (P,) with their tour neighbours and the lengths to them,
    and each guard's candidates ``w`` (P, k) with their route, index and tour neighbours."""

    prev: np.ndarray
    g: np.ndarray
    nxt: np.ndarray
    d_in: np.ndarray     # dist[prev, g]
    d_out: np.ndarray    # dist[g, nxt]
    w: np.ndarray
    route: np.ndarray
    index: np.ndarray
    w_prev: np.ndarray
    w_next: np.ndarray


def _around(tour_r, pos: _Positions, nearest, dist) -> _Around:
    prev, g, nxt = tour_r[:-2], tour_r[1:-1], tour_r[2:]
    w = nearest[g]
    return _Around(prev, g, nxt, dist[prev, g], dist[g, nxt], w, pos.route[w], pos.index[w],
                   pos.prev[w], pos.next[w])


def _first_best(worse, route, place):
    """(value, row, route, place) of the smallest ``worse``; ties by (route, row, place)."""
    value = worse.min(initial=np.inf)
    if not np.isfinite(value):
        return None
    hit = np.flatnonzero(worse.ravel() == value)
    if hit.size > 1:
        s, q = route.ravel()[hit], place.ravel()[hit]
        hit = hit[np.lexsort((q, hit // worse.shape[1], s))]
    first = hit[0]
    return value, int(first // worse.shape[1]), int(route.ravel()[first]), int(place.ravel()[first])


def _best_relocate(routes, lengths, r, dist, a: _Around, docks: np.ndarray):
    """(new longer of the two, guard position, target route, insert position) or None."""
    u = [a.w_prev, a.w]                                   # insert before w, after w
    v = [a.w, a.w_next]
    route = [a.route, a.route]
    place = [a.index, a.index + 1]
    empty = [s for s in range(len(routes)) if s != r and not routes[s]]
    if empty:                                             # into an empty route
        shape = (len(a.g), len(empty))
        u.append(np.broadcast_to(docks[empty], shape))
        v.append(np.broadcast_to(docks[empty], shape))
        route.append(np.broadcast_to(np.array(empty, np.int64), shape))
        place.append(np.zeros(shape, np.int64))
    u, v, route, place = (np.concatenate(x, axis=1) for x in (u, v, route, place))
    saving = a.d_in + a.d_out - dist[a.prev, a.nxt]
    gc = a.g[:, None]
    cost = dist[u, gc] + dist[gc, v] - dist[u, v]
    worse = np.maximum((lengths[r] - saving)[:, None], lengths[route] + cost)
    worse[route == r] = np.inf
    return _first_best(worse, route, place)


def _best_exchange(lengths, r, dist, a: _Around):
    """(new longer of the two, position in r, other route, position there) or None."""
    h, qp, qn = a.w, a.w_prev, a.w_next                   # candidates: guards of other routes
    out_r = a.d_in + a.d_out
    out_s = dist[qp, h] + dist[h, qn]
    gc = a.g[:, None]
    new_r = lengths[r] - out_r[:, None] + dist[a.prev[:, None], h] + dist[h, a.nxt[:, None]]
    new_s = lengths[a.route] - out_s + dist[qp, gc] + dist[gc, qn]
    worse = np.maximum(new_r, new_s)
    worse[a.route == r] = np.inf
    return _first_best(worse, a.route, a.index)


def minmax_local_search(routes, dist: np.ndarray, depot,
                        params: LocalSearchParams = LocalSearchParams(), *,
                        nearest: np.ndarray | None = None):
    """Improve ``routes`` (lists of guards, docks excluded) for the longest route; compiled
    (``gridplan.kernels.minmax_ls``), the moves of :func:`minmax_local_search_reference`.

    ``depot``: the shared depot, or one dock per route. ``nearest``: the candidate lists,
    ``nearest_points(dist, depot, params.neighbours)`` (computed here when not given; pass it
    to share it between seeds). Returns ``(routes, lengths)``: new lists and their closed-tour
    lengths.
    """
    from gridplan.kernels.minmax_ls import minmax_ls

    docks = route_docks(depot, len(routes))
    if nearest is None:
        nearest = nearest_points(dist, docks, params.neighbours)
    D = dist if (dist.dtype == np.float64 and dist.flags.c_contiguous) else np.ascontiguousarray(dist, np.float64)
    routes = two_opt_routes([list(r) for r in routes], D, docks)
    m, N = len(routes), D.shape[0]
    R = np.zeros((m, N), np.int64)
    size = np.array([len(r) for r in routes], np.int64)
    for s, r in enumerate(routes):
        R[s, :len(r)] = r
    minmax_ls(R, size, D, docks, np.ascontiguousarray(nearest, np.int64), bool(params.relocate),
              bool(params.exchange), int(params.max_moves), float(params.tol))
    routes = [R[s, :size[s]].tolist() for s in range(m)]
    return routes, route_lengths(routes, D, docks).tolist()


def minmax_local_search_reference(routes, dist: np.ndarray, depot,
                                  params: LocalSearchParams = LocalSearchParams(), *,
                                  nearest: np.ndarray | None = None):
    """The NumPy reference of :func:`minmax_local_search` (same moves; slower).

    ``depot``: the shared depot, or one dock per route. ``nearest``: the candidate lists,
    ``nearest_points(dist, depot, params.neighbours)`` (computed here when not given; pass it
    to share it between seeds). Returns ``(routes, lengths)``: new lists and their closed-tour
    lengths.
    """
    docks = route_docks(depot, len(routes))
    if nearest is None:
        nearest = nearest_points(dist, docks, params.neighbours)
    routes = two_opt_routes([list(r) for r in routes], dist, docks)
    lengths = route_lengths(routes, dist, docks)
    pos = _Positions(routes, dist.shape[0], docks)
    for _ in range(params.max_moves):
        r = int(lengths.argmax())
        if not routes[r]:
            break
        around = _around(_tour(routes[r], docks[r]), pos, nearest, dist)
        moves = []
        if params.relocate:
            moves.append(("relocate", _best_relocate(routes, lengths, r, dist, around, docks)))
        if params.exchange:
            moves.append(("exchange", _best_exchange(lengths, r, dist, around)))
        moves = [(m[0], kind, m) for kind, m in moves if m is not None]
        if not moves:
            break
        worse, kind, (_, p, s, q) = min(moves, key=lambda x: x[0])
        if worse >= lengths[r] - params.tol:
            break
        if kind == "relocate":
            routes[s].insert(q, routes[r].pop(p))
            new_edges = {r: [p], s: [q, q + 1]}
        else:
            routes[r][p], routes[s][q] = routes[s][q], routes[r][p]
            new_edges = {r: [p, p + 1], s: [q, q + 1]}
        # both routes were 2-opt optimal: only a move removing a new edge can improve them
        redo = [t for t in (r, s) if improves_at(routes[t], new_edges[t], dist, docks[t])]
        for t, route in zip(redo, two_opt_routes([routes[t] for t in redo], dist, docks[redo])):
            routes[t] = route
        for t in (r, s):
            lengths[t] = route_length(routes[t], dist, docks[t])
            pos.update(t, routes[t])
    return routes, lengths.tolist()
