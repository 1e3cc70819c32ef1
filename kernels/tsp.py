"""Compiled (numba) kernels for route-first MinMax routing: one TSP tour through every point,
its optimal split into ``m`` closed routes from the depot, Or-opt on single routes, and a lower
bound on the longest route.

- :func:`tsp_tour`: greedy-edge start, then 2-opt + Or-opt (segments of 1-3 points, both
  orientations) with neighbour lists and don't-look bits, then iterated local search with
  local double-bridge kicks (segment swaps within a window, so a kick costs the window, not n).
  Deterministic for a given ``seed``.
- :func:`split_tour`: cut a tour through the guards (a cycle, the depot removed) into at most
  ``m`` consecutive arcs, each a closed route from the depot, minimising the longest; bisection on
  the longest length with a greedy test from every start point (optimal for metric distances,
  where a longer arc is never cheaper; to 1e-9 relative; every guard is always covered).
- :func:`improve_route`: 2-opt + Or-opt of one closed route (depot at both ends kept).
- :func:`minmax_lower_bound`: a Lagrangian (Held-Karp style) bound for ``m`` closed routes from
  the depot, valid on any distance matrix (no triangle inequality needed): removing the depot
  from ``k`` routes leaves ``k`` paths covering the guards, i.e. a spanning forest of ``k``
  trees plus ``2k`` depot edge ends; with node penalties ``pi`` the cheapest such structure is
  the minimum spanning tree less its ``k - 1`` longest edges plus the ``2k`` cheapest depot ends
  (each guard at most two). ``longest >= total / k``, so ``min_k B_k(pi) / k`` (k = 1..m) bounds
  the longest route for every ``pi``; subgradient steps on ``pi`` raise it. With ``k = 1`` this
  is the Held-Karp 1-tree bound with the depot as the special node.

All functions take a float64 ``(N, N)`` distance matrix and are compiled with ``cache=True``.

Example::

    >>> import numpy as np
    >>> xy = np.random.default_rng(0).uniform(0, 100, (60, 2))
    >>> d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    >>> tour = tsp_tour(d, neighbours(d, 8), seed=0, kicks=200)
    >>> sorted(tour.tolist()) == list(range(60))
    True
"""
from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)
BOUND_CHUNK = 5     # subgradient steps between two looks at the clock


def neighbours(dist: np.ndarray, k: int) -> np.ndarray:
    """``(N, k)`` int64: each point's ``k`` nearest other points, nearest first (ties by index)."""
    N = dist.shape[0]
    k = max(0, min(k, N - 1))
    if k == 0:
        return np.zeros((N, 0), np.int64)
    d = dist.copy()
    np.fill_diagonal(d, np.inf)
    part = np.argpartition(d, k - 1, axis=1)[:, :k] if k < N - 1 else np.argsort(d, axis=1)[:, :k]
    rows = np.arange(N)[:, None]
    key = d[rows, part]
    order = np.lexsort((part, key), axis=1)
    return np.ascontiguousarray(part[rows, order]).astype(np.int64)


# --- tour primitives: tour[pos[c]] == c, a cycle ------------------------------------------------
@nb.njit(**_JIT)
def _two_opt_edges(tour, pos, x1, y1, x2, y2):
    """Remove edges {x1, y1}, {x2, y2}, add {x1, x2}, {y1, y2} (a valid 2-opt pair): reverse
    tour positions i..j (cyclic, i to j forward), or the complement if shorter (the same
    cycle)."""
    N = tour.shape[0]
    if tour[(pos[x1] + 1) % N] == y1:     # x1 -> y1 ... x2 -> y2: reverse y1 .. x2
        i, j = pos[y1], pos[x2]
    else:                                 # y1 -> x1 ... y2 -> x2: reverse x1 .. y2
        i, j = pos[x1], pos[y2]
    inner = (j - i) % N + 1
    if 2 * inner > N:            # reverse the complement j+1 .. i-1 instead
        i, j = (j + 1) % N, (i - 1) % N
        inner = N - inner
    for _ in range(inner // 2):
        a, b = tour[i], tour[j]
        tour[i], tour[j] = b, a
        pos[b], pos[a] = i, j
        i = (i + 1) % N
        j = (j - 1) % N


@nb.njit(**_JIT)
def _push(queue, inq, head_tail, c):
    if not inq[c]:
        N = queue.shape[0]
        queue[head_tail[1] % N] = c
        head_tail[1] += 1
        inq[c] = True


@nb.njit(**_JIT)
def _try_two_opt(tour, pos, D, nb_, a, queue, inq, ht, eps):
    N = tour.shape[0]
    for direction in range(2):
        if direction == 0:
            b = tour[(pos[a] + 1) % N]
        else:
            b = tour[(pos[a] - 1) % N]
        dab = D[a, b]
        for q in range(nb_.shape[1]):
            c = nb_[a, q]
            dac = D[a, c]
            if dac >= dab - eps:
                break
            if direction == 0:
                d = tour[(pos[c] + 1) % N]
            else:
                d = tour[(pos[c] - 1) % N]
            if c == b or d == a:
                continue
            gain = dab + D[c, d] - dac - D[b, d]
            if gain > eps:
                _two_opt_edges(tour, pos, a, b, c, d)
                for z in (a, b, c, d):
                    _push(queue, inq, ht, z)
                return gain
    return 0.0


@nb.njit(**_JIT)
def _try_or_opt(tour, pos, D, nb_, a, fixed, queue, inq, ht, eps):
    """Move a segment of 1-3 points that starts or ends at ``a`` next to a neighbour of one
    of its ends (either orientation). ``fixed`` (or -1): a point that must stay put (the depot
    of a route) and may not be inside a moved segment."""
    N = tour.shape[0]
    if N < 8:
        return 0.0
    for k in range(1, 4):
        for side in range(2):
            if side == 0:
                i0 = pos[a]
            else:
                i0 = (pos[a] - k + 1) % N
            s1 = tour[i0]
            sk = tour[(i0 + k - 1) % N]
            p = tour[(i0 - 1) % N]
            nx = tour[(i0 + k) % N]
            bad = False
            for t in range(k):
                if tour[(i0 + t) % N] == fixed:
                    bad = True
            if bad:
                continue
            remove_gain = D[p, s1] + D[sk, nx] - D[p, nx]
            if remove_gain <= eps:
                continue
            for end in range(2):
                e_pt = s1 if end == 0 else sk
                for q in range(nb_.shape[1]):
                    c = nb_[e_pt, q]
                    if D[e_pt, c] >= remove_gain - eps:
                        break
                    # c inside the segment, or next to it: skip
                    off = (pos[c] - i0) % N
                    if off < k or c == p or c == nx:
                        continue
                    for cd in range(2):
                        if cd == 0:
                            e = tour[(pos[c] + 1) % N]
                        else:
                            e = tour[(pos[c] - 1) % N]
                        off_e = (pos[e] - i0) % N
                        if off_e < k or e == p or e == nx:
                            continue
                        # orient the target edge as (cc -> dd) in the tour's direction
                        if cd == 0:
                            cc, dd = c, e
                        else:
                            cc, dd = e, c
                        fwd = D[cc, s1] + D[sk, dd]
                        rev = D[cc, sk] + D[s1, dd]
                        add = min(fwd, rev) - D[cc, dd]
                        gain = remove_gain - add
                        if gain > eps:
                            _two_opt_edges(tour, pos, p, s1, cc, dd)     # p-cc, s1-dd
                            _two_opt_edges(tour, pos, p, cc, nx, sk)     # p-nx, cc-sk
                            if fwd < rev:
                                _two_opt_edges(tour, pos, cc, sk, s1, dd)  # cc-s1, sk-dd
                            for z in (p, nx, s1, sk, cc, dd):
                                _push(queue, inq, ht, z)
                            return gain
    return 0.0


@nb.njit(**_JIT)
def _local_search(tour, pos, D, nb_, queue, inq, ht, fixed, eps):
    """2-opt + Or-opt from the queued points until none improves; returns the total gain."""
    N = tour.shape[0]
    total = 0.0
    while ht[0] < ht[1]:
        a = queue[ht[0] % N]
        ht[0] += 1
        inq[a] = False
        while True:
            g = _try_two_opt(tour, pos, D, nb_, a, queue, inq, ht, eps)
            if g <= 0.0:
                g = _try_or_opt(tour, pos, D, nb_, a, fixed, queue, inq, ht, eps)
            if g <= 0.0:
                break
            total += g
    return total


@nb.njit(**_JIT)
def _tour_length(tour, D):
    N = tour.shape[0]
    s = 0.0
    for i in range(N):
        s += D[tour[i], tour[(i + 1) % N]]
    return s


@nb.njit(**_JIT)
def _greedy_edges(D, nb_, order):
    """Greedy-edge tour from the candidate edges (nearest neighbours; edge ``i * K + q`` joins
    ``i`` and ``nb_[i, q]``, taken in ``order``), completed by joining fragment ends
    nearest-first."""
    N = D.shape[0]
    K = nb_.shape[1]
    M = N * K
    deg = np.zeros(N, np.int64)
    adj = np.full((N, 2), -1, np.int64)
    parent = np.arange(N)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    edges = 0
    for t in range(M):
        i = order[t] // K
        j = nb_[i, order[t] % K]
        if deg[i] >= 2 or deg[j] >= 2:
            continue
        ri, rj = find(i), find(j)
        if ri == rj:
            continue
        parent[ri] = rj
        adj[i, deg[i]] = j
        adj[j, deg[j]] = i
        deg[i] += 1
        deg[j] += 1
        edges += 1
    # join fragments: walk from an end, then jump to the nearest free end of another fragment
    tour = np.empty(N, np.int64)
    seen = np.zeros(N, np.bool_)
    start = 0
    for i in range(N):
        if deg[i] < 2:
            start = i
            break
    cur = start
    for t in range(N):
        tour[t] = cur
        seen[cur] = True
        nxt = -1
        for s in range(deg[cur]):
            if not seen[adj[cur, s]]:
                nxt = adj[cur, s]
        if nxt == -1 and t < N - 1:       # fragment end: nearest unseen fragment end (or point)
            best = np.inf
            for j in range(N):
                if not seen[j] and deg[j] < 2 and D[cur, j] < best:
                    best = D[cur, j]
                    nxt = j
            if nxt == -1:
                for j in range(N):
                    if not seen[j] and D[cur, j] < best:
                        best = D[cur, j]
                        nxt = j
        cur = nxt
    return tour


@nb.njit(**_JIT)
def _ils(D, nb_, tour, seed, kicks, window, eps, fixed):
    """2-opt + Or-opt of ``tour`` in place, then ``kicks`` kicks (each kept if the tour gets
    shorter); ``fixed``: a point Or-opt leaves in place (-1: none)."""
    N = tour.shape[0]
    pos = np.empty(N, np.int64)
    for i in range(N):
        pos[tour[i]] = i
    queue = np.empty(N, np.int64)
    inq = np.zeros(N, np.bool_)
    ht = np.zeros(2, np.int64)
    for c in range(N):
        _push(queue, inq, ht, tour[c])
    _local_search(tour, pos, D, nb_, queue, inq, ht, fixed, eps)
    if N < 8:
        return tour
    length = _tour_length(tour, D)
    np.random.seed(seed)
    saved = tour.copy()
    W = min(window, N // 2)
    for _ in range(kicks):
        # segment swap A B C D -> A C B D with B, C short and adjacent (local double bridge)
        i = np.random.randint(0, N)
        lb = 1 + np.random.randint(0, max(1, W // 2))
        lc = 1 + np.random.randint(0, max(1, W // 2))
        if lb + lc + 2 > N:
            continue
        a_ = tour[(i - 1) % N]
        b0 = tour[i]
        b1 = tour[(i + lb - 1) % N]
        c0 = tour[(i + lb) % N]
        c1 = tour[(i + lb + lc - 1) % N]
        d_ = tour[(i + lb + lc) % N]
        delta = (D[a_, c0] + D[c1, b0] + D[b1, d_]) - (D[a_, b0] + D[b1, c0] + D[c1, d_])
        for t in range(N):        # loops, not slice copies: those compile numba's shape-error
            saved[t] = tour[t]    # message (~3 s of the first run)
        buf = np.empty(lb + lc, np.int64)
        for t in range(lc):
            buf[t] = tour[(i + lb + t) % N]
        for t in range(lb):
            buf[lc + t] = tour[(i + t) % N]
        for t in range(lb + lc):
            p_ = (i + t) % N
            tour[p_] = buf[t]
            pos[buf[t]] = p_
        for z in (a_, b0, b1, c0, c1, d_):
            _push(queue, inq, ht, z)
        gain = _local_search(tour, pos, D, nb_, queue, inq, ht, fixed, eps)
        if delta - gain < -eps:
            length += delta - gain
        else:                              # not better: undo
            for t in range(N):
                tour[t] = saved[t]
                pos[tour[t]] = t
    return tour


def tsp_tour(dist: np.ndarray, nbrs: np.ndarray, *, seed: int = 0, kicks: int = 0,
             window: int = 50, eps: float = 1e-9) -> np.ndarray:
    """A short tour through every point (int64 array, a cycle): greedy edges, 2-opt + Or-opt,
    then ``kicks`` iterated-local-search kicks (each kept only if the tour gets shorter)."""
    D = np.ascontiguousarray(dist, np.float64)
    nbrs = np.ascontiguousarray(nbrs, np.int64)
    if D.shape[0] <= 3:
        return np.arange(D.shape[0], dtype=np.int64)
    # the candidate edges shortest first, ties by index (a stable sort, here rather than in
    # numba: compiling numba's merge sort took ~2.5 s of the first run)
    order = np.argsort(np.take_along_axis(D, nbrs, axis=1).ravel(), kind="stable")
    tour = _greedy_edges(D, nbrs, order)
    return _ils(D, nbrs, tour, int(seed), int(kicks), int(window), float(eps), -1)


# --- routes --------------------------------------------------------------------------------------
def improve_route(route, dist: np.ndarray, depot: int, *, eps: float = 1e-9) -> list[int]:
    """2-opt + Or-opt one route (guards, depot excluded); never longer. The local neighbour
    lists are the route's own points (all of them up to 24, else the 16 nearest)."""
    r = np.asarray(route, np.int64)
    if len(r) < 4:
        from gridplan.kernels.two_opt import two_opt_route
        return two_opt_route(list(route), dist, depot)
    pts = np.concatenate([[depot], r])
    sub = np.ascontiguousarray(dist[np.ix_(pts, pts)], np.float64)
    nb_ = neighbours(sub, min(len(pts) - 1, 16 if len(pts) > 24 else len(pts) - 1))
    tour = np.arange(len(pts), dtype=np.int64)
    _ils(sub, nb_, tour, 0, 0, 1, float(eps), 0)      # no kicks; the depot (point 0) stays put
    at = int(np.flatnonzero(tour == 0)[0])
    tour = np.roll(tour, -at)[1:]
    out = pts[tour]
    # keep the orientation closest to the input's (same first guard when possible)
    if len(out) and out[-1] == r[0] and out[0] != r[0]:
        out = out[::-1]
    return out.tolist()


# --- split ---------------------------------------------------------------------------------------
@nb.njit(**_JIT)
def _reach(seq, D, depot, L, reach, prefix):
    """``reach[i]``: the most guards an arc from ``i`` takes with a closed length <= L. Not
    assumed monotone (rounding, or a non-metric matrix): scanned until the path alone is
    longer than L (path lengths never shrink)."""
    n = seq.shape[0]
    for i in range(n):
        best = 0
        r = 0
        while r < n:
            j = i + r
            path = prefix[j] - prefix[i]
            if path > L:
                break
            if D[depot, seq[i % n]] + path + D[seq[j % n], depot] <= L:
                best = r + 1
            r += 1
        reach[i] = best


@nb.njit(**_JIT)
def _feasible(reach, m):
    n = reach.shape[0]
    for s in range(n):
        covered = 0
        p = s
        for _ in range(m):
            step = reach[p % n]
            if step == 0:
                break
            covered += step
            p += step
            if covered >= n:
                return s
    return -1


@nb.njit(**_JIT)
def _split(seq, D, depot, m, rel_tol):
    n = seq.shape[0]
    prefix = np.zeros(2 * n + 1)
    for j in range(1, 2 * n + 1):
        prefix[j] = prefix[j - 1] + D[seq[(j - 1) % n], seq[j % n]]
    lo = 0.0
    for i in range(n):
        lo = max(lo, 2 * D[depot, seq[i]])
    hi = D[depot, seq[0]] + prefix[n - 1] + D[seq[n - 1], depot]
    reach = np.zeros(n, np.int64)
    _reach(seq, D, depot, lo, reach, prefix)
    s = _feasible(reach, m)
    if s >= 0:
        return lo, s, reach
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        _reach(seq, D, depot, mid, reach, prefix)
        if _feasible(reach, m) >= 0:
            hi = mid
        else:
            lo = mid
    _reach(seq, D, depot, hi, reach, prefix)
    return hi, _feasible(reach, m), reach


def split_tour(tour, dist: np.ndarray, depot: int, m: int, *, rel_tol: float = 1e-9):
    """``tour``: every point once (a cycle); returns ``m`` routes (guards, depot excluded, the
    last ones maybe empty) of consecutive arcs of the tour, minimising the longest."""
    t = np.asarray(tour, np.int64)
    seq = t[t != depot]
    if len(seq) == 0:
        return [[] for _ in range(m)]
    at = int(np.flatnonzero(t == depot)[0]) if (t == depot).any() else 0
    # start the cycle of guards just after the depot (so a one-robot split is the tour itself)
    seq = np.concatenate([t[at + 1:], t[:at]]) if (t == depot).any() else seq
    D = np.ascontiguousarray(dist, np.float64)
    _, s, reach = _split(seq, D, int(depot), int(m), float(rel_tol))
    n = len(seq)
    if s < 0:          # cannot happen (the whole cycle from 0 is feasible at the upper end)
        return [seq.tolist()] + [[] for _ in range(m - 1)]
    routes, p, covered = [], s, 0
    for _ in range(m):
        step = min(int(reach[p % n]), n - covered)
        routes.append([int(seq[(p + q) % n]) for q in range(step)])
        covered += step
        p += step
    return routes


# --- lower bound ---------------------------------------------------------------------------------
@nb.njit(**_JIT)
def _lt(x, y):
    return x < y or (np.isnan(y) and not np.isnan(x))    # numba's float order: NaN last


@nb.njit(**_JIT)
def _argsort(a):
    """``np.argsort(a)`` of a float array as numba compiles it (its quicksort: median of three,
    insertion sort below 15 items, the larger part stacked), written out: the same order, ties
    included, in two functions where numba compiles seven (~1.5 s less compilation)."""
    n = a.shape[0]
    R = np.arange(n)
    stack = np.empty((100, 2), np.int64)
    stack[0, 0], stack[0, 1] = 0, n - 1
    top = 1 if n >= 2 else 0
    while top > 0:
        top -= 1
        low, high = stack[top, 0], stack[top, 1]
        while high - low >= 15:
            mid = (low + high) >> 1                      # partition around a median of three
            if _lt(a[R[mid]], a[R[low]]):
                R[low], R[mid] = R[mid], R[low]
            if _lt(a[R[high]], a[R[mid]]):
                R[high], R[mid] = R[mid], R[high]
            if _lt(a[R[mid]], a[R[low]]):
                R[low], R[mid] = R[mid], R[low]
            pivot = a[R[mid]]
            R[high], R[mid] = R[mid], R[high]
            i, j = low, high - 1
            while True:
                while i < high and _lt(a[R[i]], pivot):
                    i += 1
                while j >= low and _lt(pivot, a[R[j]]):
                    j -= 1
                if i >= j:
                    break
                R[i], R[j] = R[j], R[i]
                i += 1
                j -= 1
            R[i], R[high] = R[high], R[i]
            if high - i > i - low:
                if high > i:
                    stack[top, 0], stack[top, 1] = i + 1, high
                    top += 1
                high = i - 1
            else:
                if i > low:
                    stack[top, 0], stack[top, 1] = low, i - 1
                    top += 1
                low = i + 1
        for i in range(low + 1, high + 1):               # insertion sort of low..high
            k = R[i]
            v = a[k]
            j = i
            while j > low and _lt(v, a[R[j - 1]]):
                R[j] = R[j - 1]
                j -= 1
            R[j] = k
    return R


@nb.njit(**_JIT)
def _bound_at(D, G, depot, m, pi, deg, guards):
    """``min_k B_k(pi) / k`` and the degrees (subgradient + 2) at the minimising k."""
    n = guards.shape[0]
    # Prim on the guards with w(i, j) = G[i, j] + pi[i] + pi[j] (G: the guards' block of D),
    # keys updated and the next minimum found in one pass
    key = np.full(n, np.inf)
    par = np.full(n, -1, np.int64)
    done = np.zeros(n, np.bool_)
    ew = np.empty(max(n - 1, 1))
    eu = np.empty(max(n - 1, 1), np.int64)
    ev = np.empty(max(n - 1, 1), np.int64)
    cnt = 0
    u = 0
    done[0] = True
    for _ in range(n - 1):
        row = G[u]
        pu = pi[u]
        nxt = -1
        best = np.inf
        for i in range(n):
            if not done[i]:
                w = row[i] + pu + pi[i]
                if w < key[i]:
                    key[i] = w
                    par[i] = u
                if key[i] < best:
                    best = key[i]
                    nxt = i
        u = nxt
        done[u] = True
        ew[cnt] = best
        eu[cnt] = u
        ev[cnt] = par[u]
        cnt += 1
    mst = 0.0
    for e in range(cnt):
        mst += ew[e]
    desc = _argsort(-ew[:cnt])
    dep = np.empty(n)
    for i in range(n):
        dep[i] = D[depot, guards[i]] + pi[i]
    asc = _argsort(dep)
    spi = 0.0
    for i in range(n):
        spi += pi[i]
    best_val = np.inf
    best_k = 1
    removed = 0.0
    slots = 0.0
    kmax = min(m, n)
    for k in range(1, kmax + 1):
        if k >= 2:
            removed += ew[desc[k - 2]]
        slots += 2 * dep[asc[k - 1]]     # the 2k cheapest ends: each guard's end twice
        val = (mst - removed + slots - 2 * spi) / k
        if val < best_val:
            best_val = val
            best_k = k
    deg[:] = 0
    for e in range(cnt):
        deg[eu[e]] += 1
        deg[ev[e]] += 1
    for q in range(best_k - 1):
        e = desc[q]
        deg[eu[e]] -= 1
        deg[ev[e]] -= 1
    for q in range(best_k):
        deg[asc[q]] += 2
    return best_val, best_k


@nb.njit(**_JIT)
def _guards_block(D, depot):
    N = D.shape[0]
    guards = np.empty(N - 1, np.int64)
    c = 0
    for i in range(N):
        if i != depot:
            guards[c] = i
            c += 1
    n = N - 1
    G = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            G[i, j] = D[guards[i], guards[j]]
    return guards, G


@nb.njit(**_JIT)
def _bound_steps(D, G, guards, depot, m, ub, pi, g_prev, deg, state, steps):
    """``steps`` subgradient steps from ``state`` = (iteration, best, lam, since) and ``pi``,
    ``g_prev`` (all updated in place, so steps may be cut into calls); returns True when the
    ascent has ended (a zero subgradient or a vanished step)."""
    n = guards.shape[0]
    for _ in range(steps):
        val, k = _bound_at(D, G, depot, m, pi, deg, guards)
        if state[0] == 0 or val > state[1] + 1e-12 * abs(state[1]):
            state[1] = val
            state[3] = 0
        else:
            state[3] += 1
            if state[3] >= 10:
                state[2] *= 0.5
                state[3] = 0
        state[0] += 1
        norm = 0.0
        for i in range(n):
            g = (deg[i] - 2) / k
            g = 0.7 * g + 0.3 * g_prev[i]
            g_prev[i] = g
            norm += g * g
        if norm == 0.0 or state[2] < 1e-5:
            return True
        target = ub if ub > val else val * 1.01
        step = state[2] * (target - val) / norm
        for i in range(n):
            pi[i] += step * g_prev[i]
    return False


def minmax_lower_bound(dist: np.ndarray, depot: int, m: int, *, upper: float | None = None,
                       iters: int = 300, deadline: float | None = None) -> float:
    """A lower bound on the longest of ``m`` closed routes from ``depot`` covering all points
    (see the module text); ``upper``: a known longest route (the step target). ``deadline``:
    a ``time.perf_counter()`` value after which no further steps start (steps run in chunks of
    ``BOUND_CHUNK``; the bound so far is valid)."""
    import time

    D = np.ascontiguousarray(dist, np.float64)
    if D.shape[0] <= 1:
        return 0.0
    ub = float(upper) if upper is not None else -1.0
    guards, G = _guards_block(D, int(depot))
    n = guards.shape[0]
    pi, g_prev, deg = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    state = np.array([0.0, -np.inf, 2.0, 0.0])      # iteration, best, lam, since
    left = int(iters)
    while left > 0:
        steps = min(left, BOUND_CHUNK if deadline is not None else left)
        if _bound_steps(D, G, guards, int(depot), int(m), ub, pi, g_prev, deg, state, np.int64(steps)):
            break
        left -= steps
        if deadline is not None and time.perf_counter() >= deadline:
            break
    return float(state[1])
