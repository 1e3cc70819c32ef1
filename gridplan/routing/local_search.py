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
    tour = np.concatenate([[depot], np.asarray(route, dtype=np.int64), [depot]])
    return float(dist[tour[:-1], tour[1:]].sum())


def _neighbours(route, depot):
    tour = np.concatenate([[depot], np.asarray(route, dtype=np.int64), [depot]])
    return tour[:-2], tour[1:-1], tour[2:]          # prev, guard, next for each position


def _best_relocate(routes, lengths, r, dist, depot):
    """(new longer of the two, guard position, target route, insert position) or None."""
    prev, g, nxt = _neighbours(routes[r], depot)
    saving = dist[prev, g] + dist[g, nxt] - dist[prev, nxt]
    best = None
    for s, route in enumerate(routes):
        if s == r:
            continue
        tour = np.concatenate([[depot], np.asarray(route, dtype=np.int64), [depot]])
        u, v = tour[:-1], tour[1:]
        cost = dist[u[None, :], g[:, None]] + dist[g[:, None], v[None, :]] - dist[u, v][None, :]
        worse = np.maximum((lengths[r] - saving)[:, None], lengths[s] + cost)
        p, e = np.unravel_index(worse.argmin(), worse.shape)
        if best is None or worse[p, e] < best[0]:
            best = (worse[p, e], p, s, e)
    return best


def _best_exchange(routes, lengths, r, dist, depot):
    """(new longer of the two, position in r, other route, position there) or None."""
    prev, g, nxt = _neighbours(routes[r], depot)
    out_r = dist[prev, g] + dist[g, nxt]
    best = None
    for s, route in enumerate(routes):
        if s == r or not route:
            continue
        qp, h, qn = _neighbours(route, depot)
        out_s = dist[qp, h] + dist[h, qn]
        new_r = lengths[r] - out_r[:, None] + dist[prev[:, None], h[None]] + dist[h[None], nxt[:, None]]
        new_s = lengths[s] - out_s[None] + dist[qp[None], g[:, None]] + dist[g[:, None], qn[None]]
        worse = np.maximum(new_r, new_s)
        p, q = np.unravel_index(worse.argmin(), worse.shape)
        if best is None or worse[p, q] < best[0]:
            best = (worse[p, q], p, s, q)
    return best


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
        moves = []
        if params.relocate:
            moves.append(("relocate", _best_relocate(routes, lengths, r, dist, depot)))
        if params.exchange:
            moves.append(("exchange", _best_exchange(routes, lengths, r, dist, depot)))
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
