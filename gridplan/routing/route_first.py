"""Route-first constructor, polishing and tidying of MinMax routes (ours, beyond the paper).

- :func:`route_first_routes`: one short tour through every point (``gridplan.kernels.tsp``:
  greedy edges, 2-opt + Or-opt with neighbour lists, iterated local search), split optimally
  into ``m`` closed routes from the depot.
- :func:`polish`: alternate Or-opt + 2-opt of every route and the MinMax moves between routes
  (:func:`~gridplan.routing.local_search.minmax_local_search`) until the longest route and the
  total stop shrinking.
- :func:`finish`: polish, tidy, and again while the longest route shrinks.
- Several docks: :func:`polish`, :func:`finish` and :func:`tidy` take one dock per route as
  ``depot`` (a sequence); the constructor itself needs one shared depot.
- :func:`tidy`: once the longest route cannot shrink, move guards between routes while that
  shortens the total and no route gets longer than the longest was (lexicographic: longest,
  then total), each changed route re-optimised.

Example::

    >>> import numpy as np
    >>> xy = np.random.default_rng(0).uniform(0, 10, (30, 2))
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> routes = route_first_routes(d, 0, 3)
    >>> sorted(g for r in routes for g in r) == list(range(1, 30))
    True
"""
from __future__ import annotations

import numpy as np

from gridplan.kernels import tsp
from gridplan.routing.local_search import minmax_local_search, route_docks, route_length, route_lengths
from gridplan.routing.params import LocalSearchParams, RouteFirstParams


def route_first_routes(dist: np.ndarray, depot: int, m: int,
                       params: RouteFirstParams = RouteFirstParams()) -> list[list[int]]:
    """A tour through all points split optimally into ``m`` closed routes (deterministic)."""
    N = dist.shape[0]
    nbrs = tsp.neighbours(dist, params.neighbours)
    tour = tsp.tsp_tour(dist, nbrs, seed=params.seed, kicks=params.kicks_per_point * N,
                        window=params.window)
    return tsp.split_tour(tour, dist, depot, m)


def score(routes, dist, depot) -> tuple[float, float]:
    """(longest, total) of a route set: its lexicographic order (compare with :func:`better`)."""
    lengths = route_lengths(routes, dist, depot)
    return float(lengths.max(initial=0.0)), float(lengths.sum())


def better(a, b, tol: float = 1e-9) -> bool:
    """Whether score ``a`` beats ``b``: a shorter longest route (by more than ``tol``), or the
    same longest and a shorter total."""
    return a[0] < b[0] - tol or (a[0] <= b[0] + tol and a[1] < b[1] - tol)


def polish(routes, dist: np.ndarray, depot, ls: LocalSearchParams, nearest, *,
           rounds: int = 6, tol: float = 1e-9) -> list[list[int]]:
    """Or-opt + 2-opt each route, MinMax moves, again while (longest, total) improves.
    ``depot``: the shared depot or one dock per route."""
    routes = [list(r) for r in routes]
    docks = route_docks(depot, len(routes))
    best = score(routes, dist, docks)
    for _ in range(rounds):
        cand = [tsp.improve_route(r, dist, int(d)) for r, d in zip(routes, docks)]
        cand, _ = minmax_local_search(cand, dist, docks, ls, nearest=nearest)
        cand_score = score(cand, dist, docks)
        if not better(cand_score, best, tol):
            break
        routes, best = cand, cand_score
    return routes


def finish(routes, dist: np.ndarray, depot, ls: LocalSearchParams, nearest, near_tidy, *,
           with_tidy: bool = True, rounds: int = 4, tol: float = 1e-9) -> list[list[int]]:
    """:func:`polish`, then :func:`tidy` and :func:`polish` again while that shortens the
    longest route (a tidy-up frees room next to the longest route for the MinMax moves)."""
    routes = polish(routes, dist, depot, ls, nearest, tol=tol)
    if not with_tidy:
        return routes
    routes = tidy(routes, dist, depot, near_tidy, tol=tol)
    best = score(routes, dist, depot)
    for _ in range(rounds):
        cand = tidy(polish(routes, dist, depot, ls, nearest, tol=tol), dist, depot, near_tidy, tol=tol)
        cand_score = score(cand, dist, depot)
        if not better(cand_score, best, tol):
            break
        routes, best = cand, cand_score
    return routes


def tidy(routes, dist: np.ndarray, depot, nearest, *, max_moves: int = 100_000,
         tol: float = 1e-9) -> list[list[int]]:
    """Relocate guards between routes while the total shrinks and no route exceeds the
    longest (the longest may only shrink). Best move first; ties by guard index.
    ``depot``: the shared depot or one dock per route."""
    routes = [list(r) for r in routes]
    N = dist.shape[0]
    docks = route_docks(depot, len(routes))
    lengths = route_lengths(routes, dist, docks)
    cap = float(lengths.max(initial=0.0)) + tol
    for _ in range(max_moves):
        route_of = np.full(N, -1, np.int64)
        prev = np.full(N, -1, np.int64)
        nxt = np.full(N, -1, np.int64)
        for s, r in enumerate(routes):
            if r:
                t = np.asarray([docks[s], *r, docks[s]], np.int64)
                route_of[t[1:-1]] = s
                prev[t[1:-1]], nxt[t[1:-1]] = t[:-2], t[2:]
        g = np.flatnonzero(route_of >= 0)
        if g.size == 0:
            break
        saving = dist[prev[g], g] + dist[g, nxt[g]] - dist[prev[g], nxt[g]]
        w = nearest[g]                                        # (P, k) candidates
        wr = route_of[w]
        best_gain, best = tol, None
        gc = g[:, None]
        for u, v in ((prev[w], w), (w, nxt[w])):              # insert between u and v
            cost = dist[u, gc] + dist[gc, v] - dist[u, v]
            ok = (wr >= 0) & (wr != route_of[g][:, None])
            ok &= lengths[np.maximum(wr, 0)] + cost <= cap
            gain = np.where(ok, saving[:, None] - cost, -np.inf)
            k = int(gain.argmax())
            if gain.flat[k] > best_gain:
                best_gain = float(gain.flat[k])
                p, q = divmod(k, gain.shape[1])
                best = (int(g[p]), int(u[p, q]), int(v[p, q]), int(wr[p, q]))
        # empty routes: a guard alone costs 2 d(dock, g)
        for e in (s for s, r in enumerate(routes) if not r):
            dock = int(docks[e])
            cost = 2 * dist[dock, g]
            gain = np.where(cost <= cap, saving - cost, -np.inf)
            k = int(gain.argmax())
            if gain[k] > best_gain:
                best_gain, best = float(gain[k]), (int(g[k]), dock, dock, e)
        if best is None:
            break
        gi, u, v, t = best
        s = int(route_of[gi])
        routes[s].remove(gi)
        if not routes[t]:
            routes[t] = [gi]
        elif u == docks[t]:                                   # before the first guard
            routes[t].insert(0, gi)
        elif v == docks[t]:                                   # after the last guard
            routes[t].append(gi)
        else:
            routes[t].insert(routes[t].index(v), gi)
        for x in (s, t):
            routes[x] = tsp.improve_route(routes[x], dist, int(docks[x]))
            lengths[x] = route_length(routes[x], dist, int(docks[x]))
    return routes
