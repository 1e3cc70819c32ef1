"""The MinMax local search between routes, compiled with numba (one seed per call, nogil).

The same moves, scores, tie-breaking and 2-opt as the NumPy reference
``gridplan.routing.local_search.minmax_local_search_reference`` (see that module for the
method): take the longest route (the first on a tie); best relocation of one of its guards
next to one of its candidate points in another route (insert before or after it) or into an
empty route, and best exchange with a candidate guard of another route, scored by the longer
of the two changed routes; ties by (route, guard position, place), relocation before exchange;
apply if that is shorter than the longest route by more than ``tol``; 2-opt a changed route
when a move removing one of its new edges improves it. Route lengths are summed in tour order
(the reference uses NumPy's pairwise sums), so a decision that hangs on the last bit of a length
may differ.

Routes live in an ``(m, N)`` array with ``sizes``; ``route_of``, ``index``, ``prev``, ``next``
say where each point is. Route ``s`` is closed at its own dock ``docks[s]`` (one start shared by
all robots: every entry the same point); the docks stay fixed, guards move between routes.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from gridplan.kernels.two_opt import MAX_STEPS, two_opt_tour_compiled

_JIT = dict(cache=True, nogil=True)
# "none yet" and "the first place" typed int64: a literal -1 or 0 in the best-move variables
# would compile extra copies of the helpers they are passed to
_NONE = np.int64(-1)
_FIRST = np.int64(0)


@nb.njit(**_JIT)
def _length(R, size, s, dist, docks):
    k = size[s]
    if k == 0:
        return 0.0
    depot = docks[s]
    total = dist[depot, R[s, 0]]
    for i in range(k - 1):
        total += dist[R[s, i], R[s, i + 1]]
    return total + dist[R[s, k - 1], depot]


@nb.njit(**_JIT)
def _update(R, size, s, depot, route_of, index, prev, nxt):
    k = size[s]
    for i in range(k):
        g = R[s, i]
        route_of[g] = s
        index[g] = i
        prev[g] = depot if i == 0 else R[s, i - 1]
        nxt[g] = depot if i == k - 1 else R[s, i + 1]


@nb.njit(**_JIT)
def _tour_of(R, size, s, docks, buf):
    k = size[s]
    depot = docks[s]
    buf[0] = depot
    for i in range(k):
        buf[i + 1] = R[s, i]
    buf[k + 1] = depot
    return k


@nb.njit(**_JIT)
def _improves_at(t, size, c, dist, tol):
    """As ``two_opt.improves_at`` for one edge ``c`` of tour ``t`` (``size`` guards)."""
    if size < 3:
        return False
    ec = dist[t[c], t[c + 1]]
    for j in range(c + 2, size + 1):
        ej = dist[t[j], t[j + 1]]
        if ec + ej - dist[t[c], t[j]] - dist[t[c + 1], t[j + 1]] > tol:
            return True
    for i in range(0, max(c - 1, 0)):
        ei = dist[t[i], t[i + 1]]
        if ei + ec - dist[t[i], t[c]] - dist[t[i + 1], t[c + 1]] > tol:
            return True
    return False


@nb.njit(**_JIT)
def _lex_less(v, a, b, c, bv, ba, bb, bc):
    if v < bv:
        return True
    if v > bv:
        return False
    if a != ba:
        return a < ba
    if b != bb:
        return b < bb
    return c < bc


@nb.njit(**_JIT)
def minmax_ls(R, size, dist, docks, nearest, relocate, exchange, max_moves, tol):
    """In place on ``R`` / ``size`` (routes already 2-opted by the caller; route ``s`` closed at
    ``docks[s]``); returns the lengths ``(m,)``."""
    m = size.shape[0]
    N = dist.shape[0]
    K = nearest.shape[1]
    lengths = np.empty(m)
    for s in range(m):
        lengths[s] = _length(R, size, s, dist, docks)
    route_of = np.full(N, -1, np.int64)
    index = np.zeros(N, np.int64)
    prev = np.full(N, -1, np.int64)
    nxt = np.full(N, -1, np.int64)
    for s in range(m):
        _update(R, size, s, docks[s], route_of, index, prev, nxt)
    buf = np.empty(N + 2, np.int64)
    for _ in range(max_moves):
        r = 0
        for s in range(1, m):
            if lengths[s] > lengths[r]:
                r = s
        P = size[r]
        if P == 0:
            break
        depot = docks[r]
        inf = np.inf
        # relocation
        rv, rp, rs, rq = inf, _NONE, _NONE, _NONE
        if relocate:
            for p in range(P):
                g = R[r, p]
                a_prev = depot if p == 0 else R[r, p - 1]
                a_next = depot if p == P - 1 else R[r, p + 1]
                saving = dist[a_prev, g] + dist[g, a_next] - dist[a_prev, a_next]
                left = lengths[r] - saving
                for side in range(2):
                    for q in range(K):
                        w = nearest[g, q]
                        s = route_of[w]
                        if s == r or s < 0:
                            continue
                        if side == 0:
                            u, v, place = prev[w], w, index[w]
                        else:
                            u, v, place = w, nxt[w], index[w] + 1
                        cost = dist[u, g] + dist[g, v] - dist[u, v]
                        worse = max(left, lengths[s] + cost)
                        if _lex_less(worse, s, p, place, rv, rs, rp, rq):
                            rv, rs, rp, rq = worse, s, p, place
                for s in range(m):                 # empty routes, closed at their own docks
                    if s != r and size[s] == 0:
                        dock = docks[s]
                        cost = dist[dock, g] + dist[g, dock] - dist[dock, dock]
                        worse = max(left, lengths[s] + cost)
                        if _lex_less(worse, s, p, _FIRST, rv, rs, rp, rq):
                            rv, rs, rp, rq = worse, s, p, _FIRST
        # exchange
        ev, ep, es, eq = inf, _NONE, _NONE, _NONE
        if exchange:
            for p in range(P):
                g = R[r, p]
                a_prev = depot if p == 0 else R[r, p - 1]
                a_next = depot if p == P - 1 else R[r, p + 1]
                out_r = dist[a_prev, g] + dist[g, a_next]
                for q in range(K):
                    h = nearest[g, q]
                    s = route_of[h]
                    if s == r or s < 0:
                        continue
                    qp, qn = prev[h], nxt[h]
                    out_s = dist[qp, h] + dist[h, qn]
                    new_r = lengths[r] - out_r + dist[a_prev, h] + dist[h, a_next]
                    new_s = lengths[s] - out_s + dist[qp, g] + dist[g, qn]
                    worse = max(new_r, new_s)
                    if _lex_less(worse, s, p, index[h], ev, es, ep, eq):
                        ev, es, ep, eq = worse, s, p, index[h]
        if rv == inf and ev == inf:
            break
        if rv <= ev:
            kind, value, p, s, q = 0, rv, rp, rs, rq
        else:
            kind, value, p, s, q = 1, ev, ep, es, eq
        if value >= lengths[r] - tol:
            break
        if kind == 0:
            g = R[r, p]
            for i in range(p, P - 1):
                R[r, i] = R[r, i + 1]
            size[r] = P - 1
            k = size[s]
            for i in range(k, q, -1):
                R[s, i] = R[s, i - 1]
            R[s, q] = g
            size[s] = k + 1
        else:
            g = R[r, p]
            R[r, p] = R[s, q]
            R[s, q] = g
        for which in range(2):
            t = r if which == 0 else s
            k = _tour_of(R, size, t, docks, buf)
            if kind == 0 and which == 0:
                redo = _improves_at(buf, k, p, dist, tol)
            elif kind == 0:
                redo = _improves_at(buf, k, q, dist, tol) or _improves_at(buf, k, q + 1, dist, tol)
            else:
                c = p if which == 0 else q
                redo = _improves_at(buf, k, c, dist, tol) or _improves_at(buf, k, c + 1, dist, tol)
            if redo:
                two_opt_tour_compiled(buf[:k + 2], k, dist, 1e-9, MAX_STEPS)
                for i in range(k):
                    R[t, i] = buf[i + 1]
        for which in range(2):
            t = r if which == 0 else s
            lengths[t] = _length(R, size, t, dist, docks)
            _update(R, size, t, docks[t], route_of, index, prev, nxt)
    return lengths
