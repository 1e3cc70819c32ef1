"""MinMax local search between routes (ours, beyond the paper).

Repeat: take the longest route; find the best relocation of one of its guards into another route
(at the cheapest position) and the best exchange of one of its guards with a guard of another
route, scored by the longer of the two changed routes; apply the better one if that is shorter
than the longest route was, then 2-opt both changed routes. Stop when no move shortens the
longest route. Each accepted move makes the sorted route lengths lexicographically smaller, so
the search ends.

Example::

    >>> import numpy as np
    >>> xy = np.array([[0., 0.], [1, 0], [2, 0], [-1, 0]])
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> routes, lengths = minmax_local_search([[1, 2, 3], []], d, depot=0)
    >>> max(lengths)                     # was 6: the second robot takes part of the work
    4.0
"""
from __future__ import annotations

import numpy as np

from gridplan.kernels.two_opt import two_opt_routes
from gridplan.routing.params import LocalSearchParams


def route_length(route, dist: np.ndarray, depot: int) -> float:
    """Length of the closed tour depot -> route -> depot."""
    tour = _tour(route, depot)
    return float(dist[tour[:-1], tour[1:]].sum())


def _tour(route, depot) -> np.ndarray:
    return np.concatenate([[depot], np.asarray(route, dtype=np.int64), [depot]])


def _first_best(worse, column_route):
    """(value, row, route, column within that route) of the minimum of ``worse``; ties go to
    the first route, then to the first (row, column) in row-major order -- the order of a
    loop over routes with one ``argmin`` each and a strict ``<`` between routes."""
    value = worse.min()
    s = int(column_route[(worse == value).any(axis=0)].min())
    cols = np.flatnonzero(column_route == s)
    p, q = np.unravel_index(worse[:, cols].argmin(), (worse.shape[0], cols.size))
    return value, p, s, q


def _best_relocate(routes, lengths, r, dist, depot, tour_r, rows, cols):
    """(new longer of the two, guard position, target route, insert position) or None.

    All target routes at once, their edges side by side as columns; ``rows``/``cols``:
    ``dist[tour_r]`` and ``dist[:, tour_r]`` for route ``r``'s tour ``tour_r``."""
    others = [s for s in range(len(routes)) if s != r]
    if not others:
        return None
    tours = [_tour(routes[s], depot) for s in others]
    u = np.concatenate([t[:-1] for t in tours])
    v = np.concatenate([t[1:] for t in tours])
    column_route = np.repeat(others, [len(t) - 1 for t in tours])
    prev, g, nxt = tour_r[:-2], tour_r[1:-1], tour_r[2:]
    saving = dist[prev, g] + dist[g, nxt] - dist[prev, nxt]
    cost = cols[u, 1:-1].T + rows[1:-1][:, v] - dist[u, v][None, :]
    worse = np.maximum((lengths[r] - saving)[:, None], lengths[column_route] + cost)
    return _first_best(worse, column_route)


def _best_exchange(routes, lengths, r, dist, depot, tour_r, rows, cols):
    """(new longer of the two, position in r, other route, position there) or None."""
    others = [s for s in range(len(routes)) if s != r and routes[s]]
    if not others:
        return None
    tours = [_tour(routes[s], depot) for s in others]
    qp = np.concatenate([t[:-2] for t in tours])
    h = np.concatenate([t[1:-1] for t in tours])
    qn = np.concatenate([t[2:] for t in tours])
    column_route = np.repeat(others, [len(t) - 2 for t in tours])
    prev, g, nxt = tour_r[:-2], tour_r[1:-1], tour_r[2:]
    out_r = dist[prev, g] + dist[g, nxt]
    out_s = dist[qp, h] + dist[h, qn]
    new_r = lengths[r] - out_r[:, None] + rows[:-2][:, h] + cols[h, 2:].T
    new_s = lengths[column_route] - out_s[None] + cols[qp, 1:-1].T + rows[1:-1][:, qn]
    return _first_best(np.maximum(new_r, new_s), column_route)


def minmax_local_search(routes, dist: np.ndarray, depot: int,
                        params: LocalSearchParams = LocalSearchParams()):
    """Improve ``routes`` (lists of guards, depot excluded) for the longest route.

    Returns ``(routes, lengths)``: new lists and their closed-tour lengths.
    """
    routes = two_opt_routes([list(r) for r in routes], dist, depot)
    lengths = np.array([route_length(r, dist, depot) for r in routes])
    for _ in range(params.max_moves):
        r = int(lengths.argmax())
        if not routes[r]:
            break
        tour = _tour(routes[r], depot)
        rows, cols = dist[tour], dist[:, tour]
        args = (routes, lengths, r, dist, depot, tour, rows, cols)
        moves = []
        if params.relocate:
            moves.append(("relocate", _best_relocate(*args)))
        if params.exchange:
            moves.append(("exchange", _best_exchange(*args)))
        moves = [(m[0], kind, m) for kind, m in moves if m is not None]
        if not moves:
            break
        worse, kind, (_, p, s, q) = min(moves, key=lambda x: x[0])
        if worse >= lengths[r] - params.tol:
            break
        if kind == "relocate":
            routes[s].insert(q, routes[r].pop(p))
        else:
            routes[r][p], routes[s][q] = routes[s][q], routes[r][p]
        routes[r], routes[s] = two_opt_routes([routes[r], routes[s]], dist, depot)
        lengths[r] = route_length(routes[r], dist, depot)
        lengths[s] = route_length(routes[s], dist, depot)
    return routes, lengths.tolist()
