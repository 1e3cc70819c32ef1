"""Open MinMax routes: each robot from its own start to its own end (ours, for re-planning).

A re-plan (``gridplan.replan``) sends each available robot from where it stands to its dock:
the route ``s_r -> g_1 .. g_k -> e_r`` is open (``s_r != e_r``). ``solve_minmax`` plans closed
routes at one dock per robot on a symmetric matrix, so the problem reaches it through one *pair
node* per robot (:func:`pair_matrix`): robot ``r``'s dock stands for the pair (start, end), at
``(c[s_r, g] + c[e_r, g]) / 2`` from guard ``g``. A closed route through the pair node costs
exactly the mean of the route's two open orientations, so its better orientation is never
longer; the pair matrix is symmetric and keeps the triangle inequality of ``c``. The closed
routes are then oriented and improved on the true open costs (:func:`improve_open_routes`:
2-opt and Or-opt inside each path with both ends fixed, then relocations and exchanges of the
longest path's guards into the others, scored by the longer of the two changed paths;
``gridplan.kernels.open_path`` and ``open_moves`` in numba), and ``kicks`` rounds of ruin and
recreate around a random guard (:func:`ruin_and_recreate`).

>>> import numpy as np
>>> xy = np.array([[0., 0], [10, 0], [4, 0], [6, 0]])       # start, end, two guards
>>> c = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
>>> open_cost([3, 2], c, 0, 1), open_cost([2, 3], c, 0, 1)
(14.0, 10.0)
"""
from __future__ import annotations

import dataclasses
import logging

import numpy as np

from gridplan.kernels.open_moves import best_exchange, best_relocation, best_tail_exchange
from gridplan.kernels.open_path import improve_path as _improve_path

log = logging.getLogger(__name__)

RUIN_MAX = 30           # guards taken out in one ruin-and-recreate round, at most


def open_cost(route, cost: np.ndarray, start: int, end: int) -> float:
    """Cost of the open path ``start -> route -> end`` (point indices into ``cost``)."""
    p = np.array([start, *route, end], np.int64)
    return float(cost[p[:-1], p[1:]].sum())


def open_costs(routes, cost: np.ndarray, starts, ends) -> np.ndarray:
    """``(m,)``: each route's open cost from its start to its end."""
    return np.array([open_cost(r, cost, int(s), int(e)) for r, s, e in zip(routes, starts, ends)])


def pair_matrix(cost: np.ndarray, starts, ends, guards) -> tuple[np.ndarray, np.ndarray]:
    """``(matrix, robot_node)``: the symmetric closed-route matrix of the open problem.

    Its points are the distinct (start, end) pairs (``robot_node[r]``: robot ``r``'s), then
    ``guards`` in order. Pair ``a = (s, e)`` is at ``(c[s, g] + c[e, g]) / 2`` from guard ``g``
    and at ``(c[s_a, s_b] + c[e_a, e_b]) / 2`` from pair ``b``.

    >>> c = np.array([[0., 4, 2], [4, 0, 2], [2, 2, 0]])
    >>> pair_matrix(c, [0], [1], [2])[0].tolist()
    [[0.0, 2.0], [2.0, 0.0]]
    """
    pairs = list(dict.fromkeys(zip((int(s) for s in starts), (int(e) for e in ends))))
    robot_node = np.array([pairs.index((int(s), int(e))) for s, e in zip(starts, ends)], np.int64)
    ps = np.array([s for s, _ in pairs], np.int64)
    pe = np.array([e for _, e in pairs], np.int64)
    g = np.asarray(guards, np.int64)
    k = len(pairs)
    out = np.empty((k + len(g), k + len(g)))
    out[k:, k:] = cost[np.ix_(g, g)]
    out[:k, k:] = (cost[np.ix_(ps, g)] + cost[np.ix_(pe, g)]) / 2
    out[k:, :k] = out[:k, k:].T
    out[:k, :k] = (cost[np.ix_(ps, ps)] + cost[np.ix_(pe, pe)]) / 2
    np.fill_diagonal(out, 0.0)
    return out, robot_node


def orient(route, cost: np.ndarray, start: int, end: int) -> list[int]:
    """``route`` or its reverse, whichever is the cheaper open path (``route`` on a tie)."""
    route = list(route)
    back = route[::-1]
    return back if open_cost(back, cost, start, end) < open_cost(route, cost, start, end) else route


def improve_path(p: np.ndarray, cost: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """2-opt and Or-opt on one open path ``[start, ..., end]`` until neither shortens it
    (``gridplan.kernels.open_path``, numba)."""
    return _improve_path(np.asarray(p, np.int64), cost, float(tol))


def _path_cost(p: np.ndarray, cost: np.ndarray) -> float:
    return float(cost[p[:-1], p[1:]].sum())


def _swap_tails(p, r, i, j, flip_p, flip_r):
    """Paths ``p`` and ``r`` with their tails after ``p[i]`` and ``r[j]`` exchanged."""
    tail_p, tail_r = p[i + 1:-1], r[j + 1:-1]
    new_p = np.concatenate([p[:i + 1], tail_r[::-1] if flip_p else tail_r, p[-1:]])
    new_r = np.concatenate([r[:j + 1], tail_p[::-1] if flip_r else tail_p, r[-1:]])
    return new_p, new_r


def _cheapest_insert(path: np.ndarray, g: int, cost: np.ndarray) -> np.ndarray:
    u, v = path[:-1], path[1:]
    gap = int((cost[u, g] + cost[g, v] - cost[u, v]).argmin())
    return np.concatenate([path[:gap + 1], [g], path[gap + 1:]])


def improve_open_routes(routes, cost: np.ndarray, starts, ends, *, max_moves: int = 10_000,
                        tol: float = 1e-9, touched=None) -> list[list[int]]:
    """Open routes improved for the MinMax objective on ``cost`` (symmetric, finite).

    Each path is 2-opted and Or-opted with its ends fixed; then, repeatedly, the better of the
    best relocation and the best exchange of a guard of the longest path with another path is
    applied if the longer of the two changed paths is shorter than the longest was, and both
    paths are improved again. Deterministic; each accepted move makes the sorted path costs
    lexicographically smaller. ``touched``: the routes to improve first (None: all; the others
    are taken as 2-opt and Or-opt optimal already).

    >>> xy = np.array([[0., 0], [0, 0], [5, 0], [-5, 0], [6, 0]])
    >>> c = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> improve_open_routes([[2, 3, 4], []], c, [0, 1], [0, 1])
    [[2, 4], [3]]
    """
    cost = np.ascontiguousarray(cost, np.float64)
    paths = [np.array([s, *r, e], np.int64) for r, s, e in zip(routes, starts, ends)]
    for k in range(len(paths)) if touched is None else touched:
        paths[k] = improve_path(paths[k], cost, tol)
    costs = np.array([_path_cost(p, cost) for p in paths])
    for _ in range(max_moves):
        worst = int(costs.argmax())
        if len(paths[worst]) < 3 or len(paths) < 2:
            break
        flat = np.concatenate(paths)
        offs = np.cumsum([0, *(len(p) for p in paths)]).astype(np.int64)
        moves = [(move, kind) for kind, move in enumerate(
            fn(flat, offs, costs, worst, cost) for fn in (best_relocation, best_exchange, best_tail_exchange))
            if move[2] >= 0]
        if not moves:
            break
        move, kind = min(moves, key=lambda mk: (mk[0][:2], mk[1]))
        score, _, q, i, j = move[:5]
        if not score < costs[worst] - tol:
            break
        p, r = paths[worst], paths[q]
        if kind == 0:       # relocation of p[i + 1] into the gap after r[j]
            paths[q] = np.concatenate([r[:j + 1], p[i + 1:i + 2], r[j + 1:]])
            paths[worst] = np.delete(p, i + 1)
        elif kind == 1:     # exchange of p[i + 1] and r[j + 1], each to its cheapest place
            paths[worst] = _cheapest_insert(np.delete(p, i + 1), int(r[j + 1]), cost)
            paths[q] = _cheapest_insert(np.delete(r, j + 1), int(p[i + 1]), cost)
        else:               # the tails after p[i] and r[j] exchanged
            paths[worst], paths[q] = _swap_tails(p, r, i, j, *move[5:])
        for k in (worst, q):
            paths[k] = improve_path(paths[k], cost, tol)
            costs[k] = _path_cost(paths[k], cost)
    return [[int(g) for g in p[1:-1]] for p in paths]


def _key(routes, cost, starts, ends, tol: float) -> tuple[float, float]:
    """MinMax order of a solution: the longest route, then the total (rounded by ``tol``)."""
    c = open_costs(routes, cost, starts, ends)
    return round(float(c.max()) / tol) * tol, round(float(c.sum()) / tol) * tol


def _recreate(routes, removed, cost, starts, ends) -> list[list[int]]:
    """``removed`` put back one at a time, each where the longest route grows least (then
    where the insertion is cheapest)."""
    paths = [np.array([s, *r, e], np.int64) for r, s, e in zip(routes, starts, ends)]
    costs = np.array([_path_cost(p, cost) for p in paths])
    for g in removed:
        best = None
        for q, p in enumerate(paths):
            u, v = p[:-1], p[1:]
            ins = cost[u, g] + cost[g, v] - cost[u, v]
            gap = int(ins.argmin())
            others = np.delete(costs, q).max(initial=0.0)
            key = (max(costs[q] + ins[gap], others), float(ins[gap]), q, gap)
            if best is None or key < best:
                best = key
        _, delta, q, gap = best
        paths[q] = np.concatenate([paths[q][:gap + 1], [g], paths[q][gap + 1:]])
        costs[q] += delta
    return [[int(g) for g in p[1:-1]] for p in paths]


def ruin_and_recreate(routes, cost: np.ndarray, starts, ends, *, kicks: int, seed: int = 0,
                      tol: float = 1e-9) -> list[list[int]]:
    """``kicks`` rounds of: take the guards nearest to a random guard out of the best routes
    (a tenth of the guards, 4 to ``RUIN_MAX``, or down to half that), put them back
    (:func:`_recreate`), improve (:func:`improve_open_routes`); a round is kept when it
    shortens the longest route (then the total). Same ``seed``, same routes.

    >>> xy = np.array([[0., 0], [0, 0], [5, 0], [-5, 0], [6, 0], [-6, 0]])
    >>> c = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> sorted(sorted(r) for r in ruin_and_recreate([[2, 3], [4, 5]], c, [0, 1], [0, 1], kicks=3))
    [[2, 4], [3, 5]]
    """
    rng = np.random.default_rng(seed)
    cost = np.ascontiguousarray(cost, np.float64)
    best = improve_open_routes(routes, cost, starts, ends, tol=tol)
    best_key = _key(best, cost, starts, ends, tol)
    guards = np.array([g for r in best for g in r], np.int64)
    if len(guards) < 2:
        return best
    high = int(np.clip(len(guards) // 10, min(4, len(guards) - 1), RUIN_MAX))
    low = max(1, min(2, high), high // 2)
    for _ in range(kicks):
        centre = guards[rng.integers(len(guards))]
        near = guards[np.argsort(cost[centre, guards], kind="stable")[:rng.integers(low, high + 1)]]
        out = set(near.tolist())
        kept = [[g for g in r if g not in out] for r in best]
        candidate = _recreate(kept, rng.permutation(near).tolist(), cost, starts, ends)
        touched = [q for q, (a, b) in enumerate(zip(best, candidate)) if a != b]
        candidate = improve_open_routes(candidate, cost, starts, ends, tol=tol, touched=touched)
        key = _key(candidate, cost, starts, ends, tol)
        if key < best_key:
            best, best_key = candidate, key
    return best


@dataclasses.dataclass(frozen=True)
class OpenRoutes:
    """Open routes of ``solve_open``: ``routes[r]`` the guard points robot ``r`` visits in order
    (start and end excluded), ``costs[r]`` its open cost, ``lower_bound`` (see
    :func:`open_lower_bound`), ``closed_longest``: the longest pair-node route before the open
    improvement (an upper bound of its better orientation)."""

    routes: tuple[tuple[int, ...], ...]
    costs: np.ndarray
    lower_bound: float
    closed_longest: float
    note: str = ""

    @property
    def longest(self) -> float:
        return float(self.costs.max()) if len(self.costs) else 0.0


def open_lower_bound(cost: np.ndarray, starts, ends, guards) -> float:
    """A lower bound of the longest open route (triangle inequality): every robot drives from
    its start to its end, and some robot's path passes through each guard.

    >>> c = np.array([[0., 4, 2], [4, 0, 2], [2, 2, 0]])
    >>> open_lower_bound(c, [0], [1], [2])
    4.0
    """
    s, e, g = (np.asarray(v, np.int64) for v in (starts, ends, guards))
    home = float(cost[s, e].max(initial=0.0))
    if not len(g):
        return home
    through = cost[np.ix_(s, g)] + cost[np.ix_(e, g)]         # (robots, guards)
    return max(home, float(through.min(axis=0).max()))


def solve_open(points_xy, cost: np.ndarray, starts, ends, guards, *, seeds=16, params=None,
               kicks: int = 0, kick_seed: int | None = None) -> OpenRoutes:
    """MinMax open routes: robot ``r`` from point ``starts[r]`` to point ``ends[r]``, every
    point of ``guards`` visited once, on the symmetric finite ``cost`` (n, n) over ``points_xy``
    (n, 2). Two starts, each improved as open paths (:func:`improve_open_routes`): the guards
    inserted farthest first (:func:`_recreate`) and the closed routes on the pair matrix
    (``solve_minmax``, ``seeds`` SOM seeds, ``params`` its ``RoutingParams``; ``seeds=0``:
    none), oriented; the better one then gets ``kicks`` rounds of :func:`ruin_and_recreate`
    (seeded by ``kick_seed``, by default the first SOM seed).

    >>> xy = np.array([[0., 0], [0, 0], [5, 0], [-5, 0], [6, 0]])
    >>> c = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> res = solve_open(xy, c, [0, 1], [0, 1], [2, 3, 4], seeds=2)
    >>> sorted(res.routes), float(res.longest)
    ([(2, 4), (3,)], 12.0)
    """
    from gridplan.routing.solve import solve_minmax

    guards = [int(g) for g in guards]
    starts = [int(s) for s in starts]
    ends = [int(e) for e in ends]
    xy = np.asarray(points_xy, float)
    bound = open_lower_bound(cost, starts, ends, guards)
    if not guards:
        return OpenRoutes(tuple(() for _ in starts), open_costs([[]] * len(starts), cost, starts, ends), bound, 0.0)
    # by insertion: the farthest guards first, each where the longest route grows least
    far = np.asarray(cost, float)[np.ix_(starts, guards)].min(axis=0)
    first = _recreate([[] for _ in starts], [guards[i] for i in np.argsort(-far, kind="stable")],
                      cost, starts, ends)
    first = improve_open_routes(first, cost, starts, ends)
    closed_longest, note, seed = float("nan"), "", 0
    if seeds != 0:
        matrix, robot_node = pair_matrix(cost, starts, ends, guards)
        n_pairs = int(robot_node.max()) + 1
        pair_xy = np.zeros((n_pairs, 2))
        for r, node in enumerate(robot_node):
            pair_xy[node] = (xy[starts[r]] + xy[ends[r]]) / 2
        result = solve_minmax(np.vstack([pair_xy, xy[guards]]), depot=robot_node.tolist(), m=len(starts),
                              seeds=seeds, distances=matrix, params=params)
        closed = [[guards[i - n_pairs] for i in route] for route in result.routes]
        som = improve_open_routes([orient(r, cost, s, e) for r, s, e in zip(closed, starts, ends)],
                                  cost, starts, ends)
        if _key(som, cost, starts, ends, 1e-9) <= _key(first, cost, starts, ends, 1e-9):
            first = som
        closed_longest, note, seed = float(result.longest), result.note, int(result.seeds[0])
    routes = ruin_and_recreate(first, cost, starts, ends, kicks=kicks, seed=seed if kick_seed is None else kick_seed)
    costs = open_costs(routes, cost, starts, ends)
    log.info("solve_open: %d guards, %d robots: pair-node routes %.4g, open %.4g (bound %.4g)",
             len(guards), len(starts), closed_longest, costs.max(), bound)
    return OpenRoutes(tuple(tuple(r) for r in routes), costs, bound, closed_longest, note)
