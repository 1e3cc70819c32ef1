"""Ruin-and-recreate search for MinMax routes, compiled with numba (nogil, one signature).

SISR-style (Christiaens & Vanden Berghe 2020), on the longest route: each iteration removes
strings of consecutive guards from up to ``k`` routes near a random guard (half the time a
guard of the longest route), reinserts them one by one (random, farthest-first or
nearest-first order) at the place that least raises the longest route, then least adds to
the total (candidate places next to each guard's nearest points, each skipped with the
``blink`` probability; every place of every route when none is left), and accepts the new
routes by simulated annealing on ``longest + total_weight * total``; the temperature falls
geometrically from ``t_start`` to ``t_end`` over ``total_iters`` iterations. The best routes
by (longest, total) are kept apart.

:func:`search_chunk` runs ``n_iters`` iterations of that schedule and returns, so a caller can
read the clock between chunks (numba cannot, cheaply); all state, the PRNG (xorshift64*)
included, lives in the arrays passed in, so the same iterations give the same routes however
they are cut into chunks. Routes: ``R (m, N)`` rows with ``size (m,)``, route ``s`` closed at
``docks[s]``.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from gridplan.kernels.minmax_ls import _length  # route s's closed length at its dock (one kernel for both)

_JIT = dict(cache=True, nogil=True)
_NONE = np.int64(-1)
_FIRST = np.int64(0)
LOCAL_NEAR = 16    # the 2-opt after a recreate tries each end's 16 nearest points
# counters: the iteration reached, iterations since the best improved, accepted, improved
IT, SINCE, ACCEPTED, IMPROVED = 0, 1, 2, 3


@nb.njit(**_JIT)
def _next(rng):
    x = rng[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    rng[0] = x
    return x * np.uint64(2685821657736338717)


@nb.njit(**_JIT)
def _uniform(rng):
    return (_next(rng) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@nb.njit(**_JIT)
def _below(rng, n):
    return np.int64(_uniform(rng) * n)


@nb.njit(**_JIT)
def _reindex(R, size, s, route_of, index, start):
    for i in range(start, size[s]):
        route_of[R[s, i]] = s
        index[R[s, i]] = i


@nb.njit(**_JIT)
def _score(lengths, total_weight):
    longest = 0.0
    total = 0.0
    for s in range(lengths.shape[0]):
        longest = max(longest, lengths[s])
        total += lengths[s]
    return longest + total_weight * total, longest, total


@nb.njit(**_JIT)
def _save(R, size, lengths, s, touched, keep, keep_size, keep_len):
    """Remember route ``s`` before its first change in this iteration."""
    if not touched[s]:
        touched[s] = True
        keep_size[s] = size[s]
        keep_len[s] = lengths[s]
        for i in range(size[s]):
            keep[s, i] = R[s, i]


@nb.njit(**_JIT)
def _ruin(R, size, lengths, D, docks, near, guards, route_of, index, rng, removed,
          touched, keep, keep_size, keep_len, max_routes, max_string):
    """Remove strings around a seed guard; returns how many guards ``removed`` holds."""
    m = size.shape[0]
    longest = 0
    for s in range(1, m):
        if lengths[s] > lengths[longest]:
            longest = s
    if size[longest] > 0 and _uniform(rng) < 0.5:
        c = R[longest, _below(rng, size[longest])]
    else:
        c = guards[_below(rng, guards.shape[0])]
    total = 0
    for s in range(m):
        total += size[s]
    avg = max(1, total // m)
    k_routes = 1 + _below(rng, max_routes)
    done = 0
    count = 0
    for q in range(-1, near.shape[1]):
        w = c if q < 0 else near[c, q]
        t = route_of[w]
        if t < 0 or touched[t]:
            continue
        _save(R, size, lengths, t, touched, keep, keep_size, keep_len)
        k = size[t]
        ell = 1 + _below(rng, min(max_string, avg, k))
        i = index[w]
        lo = max(0, i - ell + 1)
        hi = min(i, k - ell)
        start = lo + _below(rng, hi - lo + 1)
        d = docks[t]
        a = d if start == 0 else R[t, start - 1]
        b = d if start + ell == k else R[t, start + ell]
        cut = D[a, R[t, start]] + D[R[t, start + ell - 1], b] - D[a, b]
        for j in range(ell - 1):
            cut += D[R[t, start + j], R[t, start + j + 1]]
        for j in range(ell):
            g = R[t, start + j]
            removed[count] = g
            route_of[g] = -1
            count += 1
        for j in range(start, k - ell):
            R[t, j] = R[t, j + ell]
        size[t] = k - ell
        lengths[t] -= cut
        _reindex(R, size, t, route_of, index, start)
        done += 1
        if done >= k_routes:
            break
    return count


@nb.njit(**_JIT)
def _insert(R, size, lengths, D, docks, near, route_of, index, rng, g, blink,
            touched, keep, keep_size, keep_len):
    """Put guard ``g`` where the longest route grows least, then the total."""
    m = size.shape[0]
    now = 0.0
    for s in range(m):
        now = max(now, lengths[s])
    best_top, best_cost, best_s, best_p = np.inf, np.inf, _NONE, _NONE
    for q in range(near.shape[1]):
        w = near[g, q]
        s = route_of[w]
        if s < 0:
            continue
        i = index[w]
        d = docks[s]
        for side in range(2):
            if _uniform(rng) < blink:
                continue
            if side == 0:
                u = d if i == 0 else R[s, i - 1]
                v = w
                p = i
            else:
                u = w
                v = d if i == size[s] - 1 else R[s, i + 1]
                p = i + 1
            cost = D[u, g] + D[g, v] - D[u, v]
            top = max(now, lengths[s] + cost)
            if top < best_top or (top == best_top and cost < best_cost):
                best_top, best_cost, best_s, best_p = top, cost, s, p
    for s in range(m):                       # empty routes, closed at their docks
        if size[s] == 0:
            d = docks[s]
            cost = D[d, g] + D[g, d]
            top = max(now, cost)
            if top < best_top or (top == best_top and cost < best_cost):
                best_top, best_cost, best_s, best_p = top, cost, s, _FIRST
    if best_s < 0:                           # no candidate left: every place of every route
        for s in range(m):
            d = docks[s]
            for p in range(size[s] + 1):
                u = d if p == 0 else R[s, p - 1]
                v = d if p == size[s] else R[s, p]
                cost = D[u, g] + D[g, v] - D[u, v]
                top = max(now, lengths[s] + cost)
                if top < best_top or (top == best_top and cost < best_cost):
                    best_top, best_cost, best_s, best_p = top, cost, s, np.int64(p)
    s, p = best_s, best_p
    _save(R, size, lengths, s, touched, keep, keep_size, keep_len)
    for j in range(size[s], p, -1):
        R[s, j] = R[s, j - 1]
    R[s, p] = g
    size[s] += 1
    lengths[s] += best_cost
    _reindex(R, size, s, route_of, index, p)


@nb.njit(**_JIT)
def _gain(buf, c, j, D):
    """The 2-opt gain of removing tour edges ``c`` and ``j`` (``|c - j| >= 2``)."""
    a, b = min(c, j), max(c, j)
    return D[buf[a], buf[a + 1]] + D[buf[b], buf[b + 1]] - D[buf[a], buf[b]] - D[buf[a + 1], buf[b + 1]]


@nb.njit(**_JIT)
def _two_opt_around(R, size, s, D, docks, near, route_of, index, mark, buf, tol):
    """2-opt of route ``s`` by moves that remove an edge at a ``mark``-ed guard (the ones just
    reinserted) and add one to a near point (neighbour lists, the first ``LOCAL_NEAR``), the
    best such move an edge, until none improves. ``index`` follows the reversals. Returns
    whether the route changed."""
    k = size[s]
    if k < 3:
        return False
    buf[0] = docks[s]
    for i in range(k):
        buf[i + 1] = R[s, i]
    buf[k + 1] = docks[s]
    K = min(near.shape[1], LOCAL_NEAR)
    changed = False
    for _ in range(k):
        improved = False
        for c in range(k + 1):
            a, b = buf[c], buf[c + 1]
            if not (mark[a] or mark[b]):
                continue
            best_gain, best_j = tol, _NONE
            for side in range(2):
                x = a if side == 0 else b
                for q in range(K):
                    w = near[x, q]
                    if route_of[w] != s:
                        continue
                    j = index[w] + 1 - side        # new edge (a, w): j at w; (b, w): j before w
                    if j < c - 1 or j > c + 1:
                        gain = _gain(buf, c, j, D)
                        if gain > best_gain:
                            best_gain, best_j = gain, j
            if best_j >= 0:
                lo, hi = min(c, best_j) + 1, max(c, best_j)
                while lo < hi:
                    buf[lo], buf[hi] = buf[hi], buf[lo]
                    index[buf[lo]], index[buf[hi]] = lo - 1, hi - 1
                    lo += 1
                    hi -= 1
                improved = True
                changed = True
        if not improved:
            break
    if changed:
        for i in range(k):
            R[s, i] = buf[i + 1]
    return changed


@nb.njit(**_JIT)
def search_chunk(R, size, lengths, best_R, best_size, best_lengths, D, docks, near, guards,
                 route_of, index, rng, counters, n_iters, total_iters, patience, t_start, t_end,
                 total_weight, max_routes, max_string, blink, two_opt, tol):
    """Run up to ``n_iters`` iterations (ending early after ``patience`` iterations without a
    better best, or at ``total_iters``); ``R``/``size``/``lengths`` are the current routes,
    ``best_*`` the best ones, ``route_of``/``index`` where each guard is in ``R``. Returns
    the iterations run."""
    m, N = R.shape
    keep = np.empty((m, N), np.int64)
    keep_size = np.empty(m, np.int64)
    keep_len = np.empty(m)
    touched = np.zeros(m, np.bool_)
    removed = np.empty(N, np.int64)
    dist_order = np.empty(N)
    sorted_ = np.empty(N, np.int64)
    buf = np.empty(N + 2, np.int64)
    mark = np.zeros(N, np.bool_)
    current, _, _ = _score(lengths, total_weight)
    _, b_long, b_total = _score(best_lengths, 0.0)
    ratio = t_end / t_start
    ran = 0
    while ran < n_iters and counters[IT] < total_iters and counters[SINCE] < patience:
        temp = t_start * ratio ** (counters[IT] / total_iters)
        touched[:] = False
        count = _ruin(R, size, lengths, D, docks, near, guards, route_of, index, rng, removed,
                      touched, keep, keep_size, keep_len, max_routes, max_string)
        order = _uniform(rng)
        if order >= 0.5:                     # farthest (or nearest) from the docks first
            for j in range(count):
                g = removed[j]
                far = np.inf
                for s in range(m):
                    far = min(far, D[docks[s], g])
                dist_order[j] = -far if order < 0.85 else far
            idx = np.argsort(dist_order[:count])
            for j in range(count):
                sorted_[j] = removed[idx[j]]
            for j in range(count):
                removed[j] = sorted_[j]
        else:                                # random order
            for j in range(count - 1, 0, -1):
                k = _below(rng, j + 1)
                removed[j], removed[k] = removed[k], removed[j]
        for j in range(count):
            _insert(R, size, lengths, D, docks, near, route_of, index, rng, removed[j], blink,
                    touched, keep, keep_size, keep_len)
            mark[removed[j]] = True
        for s in range(m):                   # 2-opt around the reinserted guards; exact lengths
            if touched[s]:
                if two_opt and _two_opt_around(R, size, s, D, docks, near, route_of, index, mark, buf, tol):
                    _reindex(R, size, s, route_of, index, _FIRST)
                lengths[s] = _length(R, size, s, D, docks)
        for j in range(count):
            mark[removed[j]] = False
        f, longest, total = _score(lengths, total_weight)
        if f < current - temp * np.log(max(_uniform(rng), 1e-300)):
            current = f
            counters[ACCEPTED] += 1
            if longest < b_long - tol or (longest <= b_long + tol and total < b_total - tol):
                if longest < b_long - tol:
                    counters[SINCE] = -1
                b_long, b_total = longest, total
                for s in range(m):
                    best_size[s] = size[s]
                    best_lengths[s] = lengths[s]
                    for i in range(size[s]):
                        best_R[s, i] = R[s, i]
                counters[IMPROVED] += 1
        else:                                # undo: the changed routes as they were
            for s in range(m):
                if touched[s]:
                    size[s] = keep_size[s]
                    lengths[s] = keep_len[s]
                    for i in range(size[s]):
                        R[s, i] = keep[s, i]
                    _reindex(R, size, s, route_of, index, _FIRST)
        counters[IT] += 1
        counters[SINCE] += 1
        ran += 1
    return ran
