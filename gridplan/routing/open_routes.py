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
longest path's guards into the others, scored by the longer of the two changed paths).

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

log = logging.getLogger(__name__)

OR_OPT_SEGMENTS = (1, 2, 3)     # Or-opt moves segments of this many guards, either way round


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


def _two_opt(p: np.ndarray, cost: np.ndarray, tol: float) -> np.ndarray:
    """Best-improvement 2-opt of the open path ``p`` (both ends fixed) until no reversal helps."""
    k = len(p) - 2
    if k < 2:
        return p
    upper = np.triu(np.ones((k, k), bool), 1)
    while True:
        edge = cost[p[:-1], p[1:]]
        # reversing p[i..j] (1 <= i < j <= k) swaps edges (p[i-1], p[i]) and (p[j], p[j+1])
        delta = (cost[p[:k, None], p[None, 1:k + 1]] + cost[p[1:k + 1, None], p[None, 2:]]
                 - edge[:k, None] - edge[None, 1:])
        delta = np.where(upper, delta, np.inf)
        flat = int(delta.argmin())
        if not delta.flat[flat] < -tol:
            return p
        i, j = divmod(flat, k)
        p = np.concatenate([p[:i + 1], p[i + 1:j + 2][::-1], p[j + 2:]])


def _or_opt(p: np.ndarray, cost: np.ndarray, tol: float) -> tuple[np.ndarray, bool]:
    """One pass of Or-opt on the open path ``p``: each segment of ``OR_OPT_SEGMENTS`` guards
    moved (either way round) to its best gap if that shortens the path; returns ``(p, moved)``."""
    moved = False
    for size in OR_OPT_SEGMENTS:
        i = 1
        while i + size <= len(p) - 1:          # the segment p[i : i + size], ends excluded
            seg = p[i:i + size]
            prev, nxt = p[i - 1], p[i + size]
            gain = cost[prev, seg[0]] + cost[seg[-1], nxt] - cost[prev, nxt]
            rest = np.concatenate([p[:i], p[i + size:]])
            u, v = rest[:-1], rest[1:]
            base = cost[u, v]
            ins = np.stack([cost[u, seg[0]] + cost[seg[-1], v] - base,      # as it is
                            cost[u, seg[-1]] + cost[seg[0], v] - base])     # reversed
            ins[0, i - 1] = np.inf                                           # its own place
            flat = int(ins.argmin())
            way, gap = divmod(flat, len(u))
            if ins.flat[flat] < gain - tol:
                piece = seg if way == 0 else seg[::-1]
                p = np.concatenate([rest[:gap + 1], piece, rest[gap + 1:]])
                moved = True
            else:
                i += 1
    return p, moved


def improve_path(p: np.ndarray, cost: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """2-opt and Or-opt on one open path ``[start, ..., end]`` until neither shortens it."""
    p = np.asarray(p, np.int64)
    while True:
        p = _two_opt(p, cost, tol)
        p, moved = _or_opt(p, cost, tol)
        if not moved:
            return p


def _path_cost(p: np.ndarray, cost: np.ndarray) -> float:
    return float(cost[p[:-1], p[1:]].sum())


def _best_relocation(paths, costs, worst, cost):
    """``(score, total, q, i, gap)``: the best move of guard ``paths[worst][i]`` into gap ``gap``
    of path ``q``, scored by the longer of the two new paths; None if there is no other path."""
    p = paths[worst]
    g = p[1:-1]
    removal = cost[p[:-2], p[2:]] - cost[p[:-2], g] - cost[g, p[2:]]
    new_worst = costs[worst] + removal
    best = None
    for q, path in enumerate(paths):
        if q == worst:
            continue
        u, v = path[:-1], path[1:]
        ins = cost[np.ix_(g, u)] + cost[np.ix_(g, v)] - cost[u, v][None, :]
        gap = ins.argmin(axis=1)
        new_q = costs[q] + ins[np.arange(len(g)), gap]
        score = np.maximum(new_worst, new_q)
        i = int(np.lexsort((new_worst + new_q, score))[0])
        key = (float(score[i]), float(new_worst[i] + new_q[i]), q, i, int(gap[i]))
        if best is None or key[:2] < best[:2]:
            best = key
    return best


def _insert_without(path: np.ndarray, others: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """``(k, len(others))``: the cheapest insertion of each point of ``others`` into ``path``
    with its guard ``i`` (``path[i + 1]``) taken out, for every ``i``."""
    u, v = path[:-1], path[1:]
    ins = cost[np.ix_(others, u)] + cost[np.ix_(others, v)] - cost[u, v][None, :]   # (b, gaps)
    k = len(path) - 2
    top = min(3, ins.shape[1])
    gaps = np.argsort(ins, axis=1, kind="stable")[:, :top]                             # (b, top)
    vals = np.take_along_axis(ins, gaps, axis=1)
    i = np.arange(k)[:, None, None]
    # the gaps next to guard i (i and i + 1) are gone; the first of the best three that is not
    usable = (gaps[None] != i) & (gaps[None] != i + 1)
    kept = np.where(usable, vals[None], np.inf).min(axis=2)                             # (k, b)
    prev, nxt = path[:-2], path[2:]
    joined = (cost[np.ix_(prev, others)] + cost[np.ix_(nxt, others)] - cost[prev, nxt][:, None])
    return np.minimum(kept, joined)


def _best_exchange(paths, costs, worst, cost):
    """``(score, total, q, i, j)``: the best swap of guard ``i`` of the longest path with guard
    ``j`` of path ``q``, each put in its cheapest place in the other path; None without a guard
    elsewhere."""
    p = paths[worst]
    a = p[1:-1]
    rem_a = cost[p[:-2], p[2:]] - cost[p[:-2], a] - cost[a, p[2:]]
    best = None
    for q, path in enumerate(paths):
        if q == worst or len(path) < 3:
            continue
        b = path[1:-1]
        rem_b = cost[path[:-2], path[2:]] - cost[path[:-2], b] - cost[b, path[2:]]
        new_worst = costs[worst] + rem_a[:, None] + _insert_without(p, b, cost)
        new_q = costs[q] + rem_b[None, :] + _insert_without(path, a, cost).T
        score = np.maximum(new_worst, new_q)
        flat = int(np.lexsort(((new_worst + new_q).ravel(), score.ravel()))[0])
        i, j = divmod(flat, len(b))
        key = (float(score.flat[flat]), float(new_worst.flat[flat] + new_q.flat[flat]), q, i, j)
        if best is None or key[:2] < best[:2]:
            best = key
    return best


def _tails(path: np.ndarray, end: int, cost: np.ndarray):
    """``(acc, first, last)`` of a path ``[start, g_1 .. g_k, end]``: ``acc[t]`` the cost of
    ``path[0..t]`` (``t <= k``), ``first[i]`` the first point after a cut after ``path[i]``
    (``g_{i+1}``, or ``end``), ``last`` its last guard (``end`` when it has none)."""
    k = len(path) - 2
    inner = path[1:-1]
    acc = np.concatenate([[0.0], np.cumsum(cost[path[:-2], path[1:-1]])])
    return acc, np.append(inner, end), (inner[-1] if k else end)


def _best_tail_exchange(paths, costs, worst, cost):
    """``(score, total, q, i, j, flip_worst, flip_q)``: the best exchange of the tails (2-opt*)
    of the longest path, cut after its point ``i``, and path ``q``, cut after point ``j``, each
    tail driven to its new end forwards or reversed (``flip_*``)."""
    p = paths[worst]
    ka = len(p) - 2
    acc_a, first_a, last_a = _tails(p, int(p[-1]), cost)
    best = None
    for q, r in enumerate(paths):
        if q == worst:
            continue
        kb = len(r) - 2
        acc_b, first_b, last_b = _tails(r, int(r[-1]), cost)
        new_worst, flip_w = _joined(p[:ka + 1], acc_a[:ka + 1], r, acc_b, first_b, last_b, int(p[-1]), cost)
        new_q, flip_q = _joined(r[:kb + 1], acc_b[:kb + 1], p, acc_a, first_a, last_a, int(r[-1]), cost)
        new_q, flip_q = new_q.T, flip_q.T
        score = np.maximum(new_worst, new_q)
        flat = int(np.lexsort(((new_worst + new_q).ravel(), score.ravel()))[0])
        i, j = divmod(flat, kb + 1)
        key = (float(score.flat[flat]), float(new_worst.flat[flat] + new_q.flat[flat]), q, i, j,
               bool(flip_w[i, j]), bool(flip_q[i, j]))
        if best is None or key[:2] < best[:2]:
            best = key
    return best


def _joined(heads, head_cost, other, other_acc, other_first, other_last, end, cost):
    """``(cost, flipped)`` (len(heads), k_other + 1): each head (the path up to and including
    ``heads[i]``) followed by the other path's tail after its point ``j``, to ``end``."""
    k = len(other) - 2
    tail = other_acc[k] - other_acc[np.minimum(np.arange(k + 1) + 1, k)]
    has = np.arange(k + 1) < k
    empty = head_cost[:, None] + cost[heads, end][:, None]
    fwd = head_cost[:, None] + cost[np.ix_(heads, other_first[:k + 1])] + tail[None, :] + cost[other_last, end]
    bwd = (head_cost[:, None] + cost[np.ix_(heads, np.full(k + 1, other_last))] + tail[None, :]
           + cost[other_first[:k + 1], end][None, :])
    best = np.where(has[None, :], np.minimum(fwd, bwd), empty)
    return best, has[None, :] & (bwd < fwd)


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
                        tol: float = 1e-9) -> list[list[int]]:
    """Open routes improved for the MinMax objective on ``cost`` (symmetric, finite).

    Each path is 2-opted and Or-opted with its ends fixed; then, repeatedly, the better of the
    best relocation and the best exchange of a guard of the longest path with another path is
    applied if the longer of the two changed paths is shorter than the longest was, and both
    paths are improved again. Deterministic; each accepted move makes the sorted path costs
    lexicographically smaller.

    >>> xy = np.array([[0., 0], [0, 0], [5, 0], [-5, 0], [6, 0]])
    >>> c = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> improve_open_routes([[2, 3, 4], []], c, [0, 1], [0, 1])
    [[2, 4], [3]]
    """
    paths = [improve_path(np.array([s, *r, e], np.int64), cost, tol) for r, s, e in zip(routes, starts, ends)]
    costs = np.array([_path_cost(p, cost) for p in paths])
    for _ in range(max_moves):
        worst = int(costs.argmax())
        if len(paths[worst]) < 3 or len(paths) < 2:
            break
        moves = [(m, kind) for kind, m in enumerate((_best_relocation(paths, costs, worst, cost),
                                                     _best_exchange(paths, costs, worst, cost),
                                                     _best_tail_exchange(paths, costs, worst, cost)))
                 if m is not None]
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


def solve_open(points_xy, cost: np.ndarray, starts, ends, guards, *, seeds=16, params=None) -> OpenRoutes:
    """MinMax open routes: robot ``r`` from point ``starts[r]`` to point ``ends[r]``, every
    point of ``guards`` visited once, on the symmetric finite ``cost`` (n, n) over ``points_xy``
    (n, 2). Closed routes on the pair matrix (``solve_minmax``, ``seeds`` SOM seeds, ``params``
    its ``RoutingParams``), oriented and improved as open paths.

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
    matrix, robot_node = pair_matrix(cost, starts, ends, guards)
    n_pairs = int(robot_node.max()) + 1
    pair_xy = np.zeros((n_pairs, 2))
    for r, node in enumerate(robot_node):
        pair_xy[node] = (xy[starts[r]] + xy[ends[r]]) / 2
    result = solve_minmax(np.vstack([pair_xy, xy[guards]]), depot=robot_node.tolist(), m=len(starts),
                          seeds=seeds, distances=matrix, params=params)
    closed = [[guards[i - n_pairs] for i in route] for route in result.routes]
    oriented = [orient(r, cost, s, e) for r, s, e in zip(closed, starts, ends)]
    routes = improve_open_routes(oriented, cost, starts, ends)
    costs = open_costs(routes, cost, starts, ends)
    log.info("solve_open: %d guards, %d robots: pair-node routes %.4g, open %.4g (bound %.4g)",
             len(guards), len(starts), result.longest, costs.max(), bound)
    return OpenRoutes(tuple(tuple(r) for r in routes), costs, bound, float(result.longest), result.note)
