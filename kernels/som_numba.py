"""The SOM of ``kernels/som.py``, compiled with numba for CPUs: the same algorithm, both modes,
the same presentation order.

The JAX kernel is the reference (``tests/test_som_numba.py`` holds the two together); this one
runs when JAX has no accelerator. Same rings, same winner rule and ties (the lowest-ranked ring
of the epoch's random ring order, then the lowest slot), same neighbourhood, gain decay and stop
rule, float32 state. The same random numbers: the epochs' guard orders and ring orders are
drawn here with JAX's own threefry2x32 (``jax.random.split`` / ``bits`` / ``permutation`` with
``jax_threefry_partitionable``, JAX's default), from the key data of the seed, so a seed
presents the guards in the JAX kernel's order; the starting rings' few draws
(:func:`gridplan.kernels.som.init_draws`) come from JAX. The winners are the JAX kernel's
where float rounding (XLA's sums and transcendental functions against LLVM's) breaks no
near-tie; over whole runs that chaos leaves the same distribution of route lengths. XLA-CPU
fuses ``a * b + c`` into FMAs, so this kernel lets LLVM contract them too (``_JIT``): without
that the runs part in the first epoch (the starting neurons all lie ``radius`` from the
depot, a tie only the rounding breaks).

Why numba on a CPU: XLA runs a vmapped presentation as ~140 small ops (~22 us per seed and
presentation on willow 945); here a presentation costs what it must touch:

- the winner: each ring is cut in blocks of ``_BLOCK`` slots with a bounding box of their
  neurons (graph mode: of proxies, :func:`_proxies`, valid for any ``D >= c |xy_i - xy_j|``,
  ``c`` from :func:`bound_terms`); a block whose score bound is above the best score so far is
  not scanned. The search is exact: the full scan's winner, ties included (``_winner``;
  ``tests/test_som_numba.py`` checks it against every neuron's score);
- the move: neighbours whose fraction ``mu exp(-d^2 / G^2)`` underflows to 0 do not move (the
  window shrinks with the gain), and only the neurons that changed bit for bit renew their
  links, boxes and the ring length; graph link end distances are kept between presentations
  as in the JAX kernel.

Seeds run one after another in one call; callers run one slice of seeds per core from threads
(``nogil``). One compiled signature (every scalar a Python ``int`` / ``float``).

>>> import numpy as np
>>> from gridplan.kernels.som import host_problem
>>> prob = host_problem(np.array([[0., 0.], [1, 0], [0, 1], [-1, 0], [0, -1]]), None, depot=0)
>>> keys = np.array([[0, 0]], np.uint32)                  # jax.random.key_data(key(0))
>>> draws = (np.zeros(1, np.float32), np.zeros(1, np.int32), np.zeros((1, 2), np.int32))
>>> winner, epochs, converged = som_seeds(prob, keys, draws, m=2, mode="euclidean")
>>> winner.shape                      # one flat neuron index (ring * M + slot) per guard
(1, 4)
"""
from __future__ import annotations

import numba as nb
import numpy as np

from gridplan.kernels.som_params import SOMParams

_JIT = dict(cache=True, nogil=True, fastmath={"contract"})   # a * b + c as one FMA, as XLA does
_M32 = np.uint64(0xFFFFFFFF)
_PARITY = np.uint64(0x1BD11BDA)
_ROTATIONS = np.array([13, 15, 26, 6, 17, 29, 16, 24], np.uint64)
_F32_INF = np.float32(np.inf)
_INF_BITS = np.int32(0x7F800000)     # float32 inf as int32 bits
_SCANNED = np.int32(0x7FFFFFFF)      # above every bound: a block already scanned
_BLOCK = 16                          # neurons per block of the winner search's bounds


# --- JAX's threefry2x32 PRNG (jax/_src/random/threefry2x32.py), uint32 words in uint64 ----------
@nb.njit(**_JIT)
def _threefry(k0, k1, c0, c1):
    """threefry2x32 of counter ``(c0, c1)`` under key ``(k0, k1)`` (all < 2**32, uint64)."""
    ks0, ks1, ks2 = k0, k1, k0 ^ k1 ^ _PARITY
    x0 = (c0 + ks0) & _M32
    x1 = (c1 + ks1) & _M32
    for g in range(5):
        for i in range(4):
            rot = _ROTATIONS[(g % 2) * 4 + i]
            x0 = (x0 + x1) & _M32
            x1 = (((x1 << rot) | (x1 >> (np.uint64(32) - rot))) & _M32) ^ x0
        g1, g2 = (g + 1) % 3, (g + 2) % 3
        x0 = (x0 + (ks0 if g1 == 0 else ks1 if g1 == 1 else ks2)) & _M32
        x1 = (x1 + (ks0 if g2 == 0 else ks1 if g2 == 1 else ks2) + np.uint64(g + 1)) & _M32
    return x0, x1


@nb.njit(**_JIT)
def _split(k0, k1, i):
    """Key ``i`` of ``jax.random.split(key, num)`` (any ``num > i``)."""
    return _threefry(k0, k1, np.uint64(0), np.uint64(i))


@nb.njit(**_JIT)
def _bits(k0, k1, out):
    """``jax.random.bits(key, (len(out),), uint32)`` into ``out`` (uint32)."""
    for i in range(out.shape[0]):
        x0, x1 = _threefry(k0, k1, np.uint64(0), np.uint64(i))
        out[i] = np.uint32(x0 ^ x1)


@nb.njit(**_JIT)
def _permutation(k0, k1, words, out):
    """``jax.random.permutation(key, len(out))`` (one sort round below 2**10 items) into ``out``."""
    if out.shape[0] == 1:
        out[0] = 0
        return
    s0, s1 = _split(k0, k1, 1)
    _bits(s0, s1, words)
    out[:] = np.argsort(words, kind="mergesort")


# --- the two spaces -------------------------------------------------------------------------------
@nb.njit(**_JIT)
def _graph_between(pa, pb, pt, pl, qa, qb, qt, ql, aa, ab, ba, bb):
    """``_Graph.between`` of two neurons from their end point distances ``D[p?, q?]``."""
    one = np.float32(1)
    op0, op1 = pt * pl, (one - pt) * pl
    oq0, oq1 = qt * ql, (one - qt) * ql
    best = min(min(op0 + aa + oq0, op0 + ab + oq1), min(op1 + ba + oq0, op1 + bb + oq1))
    if pa == qa and pb == qb:
        best = min(best, abs(pt - qt) * pl)
    if pa == qb and pb == qa:
        best = min(best, abs(pt - (one - qt)) * pl)
    return best


@nb.njit(**_JIT)
def _relinked(u, v, opa, oqa, aa, ab, ba, bb, dist, x):
    """``_Graph.relink_ends``'s one ``(u, v)``: ``D[u, v]`` from the old ends or the row of ``x``."""
    if u == x:
        return dist[x, v]
    if v == x:
        return dist[x, u]
    if u == opa:
        return aa if v == oqa else ab
    return ba if v == oqa else bb


@nb.njit(**_JIT)
def _to_dock(graph, fx, fy, ia, ib, r, k, xy, dist, dock):
    """Distance of neuron ``(r, k)`` to point ``dock``."""
    if graph:
        t, ln = fx[r, k], fy[r, k]
        return min(t * ln + dist[dock, ia[r, k]], (np.float32(1) - t) * ln + dist[dock, ib[r, k]])
    dx, dy = xy[dock, 0] - fx[r, k], xy[dock, 1] - fy[r, k]
    return np.sqrt(dx * dx + dy * dy)


@nb.njit(**_JIT)
def _link(graph, fx, fy, ia, ib, ends, r, k):
    """Length of the link from neuron ``(r, k)`` to ``(r, k + 1)``."""
    q = k + 1
    if graph:
        return _graph_between(ia[r, k], ib[r, k], fx[r, k], fy[r, k], ia[r, q], ib[r, q], fx[r, q],
                              fy[r, q], ends[r, k, 0], ends[r, k, 1], ends[r, k, 2], ends[r, k, 3])
    dx, dy = fx[r, q] - fx[r, k], fy[r, q] - fy[r, k]
    return np.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True, nogil=True, fastmath={"contract", "reassoc"})
def _ring_length(graph, fx, fy, ia, ib, link, r, M, xy, dist, dock):
    """Ring ``r``'s length dock -> slots 0..M-1 -> dock (``link``: its links, summed in float64)."""
    inner = 0.0
    for k in range(M - 1):
        inner += link[r, k]
    ends = (_to_dock(graph, fx, fy, ia, ib, r, 0, xy, dist, dock)
            + _to_dock(graph, fx, fy, ia, ib, r, M - 1, xy, dist, dock))
    return np.float32(inner) + ends


_SCAN = dict(cache=True, nogil=True, fastmath={"contract", "nnan", "nsz"})   # exact here


@nb.njit(**_JIT, inline="always")
def _min_int(bits):
    """The smallest of int32 ``bits`` (vectorised)."""
    low = bits[0]
    for j in range(1, bits.shape[0]):
        low = bits[j] if bits[j] < low else low
    return low


# The winner search and the move read rows of (m, M) arrays by ring index ``r`` (no row views:
# each view is a reference count taken and given back, most of a short helper's cost), and
# their helpers are inlined into the presentation loop (numba's IR inlining: 1.3x Euclidean;
# the graph block scan stays a call, inlined it was no faster). Scores are compared
# as their int32 bits (``bits``, a view of ``score``), which order non-negative floats, inf
# included, as the floats: an integer min, which LLVM vectorises (a float min it does not).
@nb.njit(**_SCAN, inline="always")
def _point_block(px, py, fx, fy, penalty, w, r, lo, hi, score, bits):
    """``score[r, lo:hi] = w * |(px, py) - neuron| + penalty``; returns their smallest bits."""
    for j in range(lo, hi):
        dx, dy = px - fx[r, j], py - fy[r, j]
        score[r, j] = w * np.sqrt(dx * dx + dy * dy) + penalty[r, j]
    low = bits[r, lo]
    for j in range(lo + 1, hi):
        low = bits[r, j] if bits[r, j] < low else low
    return low


@nb.njit(**_SCAN)
def _graph_block(dist, x, ia, ib, fx, fy, penalty, w, r, lo, hi, score, bits):
    """:func:`_point_block` of graph neurons (distances to the point ``x``)."""
    one = np.float32(1)
    for j in range(lo, hi):
        t, ln = fx[r, j], fy[r, j]
        d = min(t * ln + dist[x, ia[r, j]], (one - t) * ln + dist[x, ib[r, j]])
        score[r, j] = w * d + penalty[r, j]
    low = bits[r, lo]
    for j in range(lo + 1, hi):
        low = bits[r, j] if bits[r, j] < low else low
    return low


@nb.njit(**_SCAN, inline="always")
def _block_bounds(px, py, weight, c_lb, slack, bx0, bx1, by0, by1, lbf):
    """Each block's score bound ``weight * c_lb * (|(px, py) - box| - slack)`` into ``lbf``
    (float32, flat ``ring * blocks + block``)."""
    m, nblk = bx0.shape
    zero = np.float32(0)
    for r in range(m):
        w = weight[r] * c_lb
        for q in range(nblk):
            dx = max(max(bx0[r, q] - px, px - bx1[r, q]), zero)
            dy = max(max(by0[r, q] - py, py - by1[r, q]), zero)
            lbf[r * nblk + q] = w * max(np.sqrt(dx * dx + dy * dy) - slack, zero)


@nb.njit(**_SCAN, inline="always")
def _rebox(gx, gy, r, lo, hi, bx0, bx1, by0, by1):
    """The bounding boxes of ring ``r``'s blocks that hold slots ``lo..hi-1`` of the (proxy)
    positions ``gx, gy``."""
    M = gx.shape[1]
    for q in range(lo // _BLOCK, (hi - 1) // _BLOCK + 1):
        s, e = q * _BLOCK, min(q * _BLOCK + _BLOCK, M)
        x0, x1, y0, y1 = gx[r, s], gx[r, s], gy[r, s], gy[r, s]
        for k in range(s + 1, e):
            x0, x1 = min(x0, gx[r, k]), max(x1, gx[r, k])
            y0, y1 = min(y0, gy[r, k]), max(y1, gy[r, k])
        bx0[r, q], bx1[r, q], by0[r, q], by1[r, q] = x0, x1, y0, y1


@nb.njit(**_JIT, inline="always")
def _proxies(xy, ia, ib, fx, r, lo, hi, gx, gy):
    """Graph neurons' proxies, slots ``lo..hi-1`` of ring ``r``: ``p = xy[a] + t (xy[b] - xy[a])``.
    Where ``D >= c |xy_i - xy_j|`` (and the path length is ``D[a, b]``), the neuron's distance
    to any point ``x`` is at least ``c |p - xy[x]|``: a box around proxies bounds the scores."""
    for k in range(lo, hi):
        a, b, t = ia[r, k], ib[r, k], fx[r, k]
        gx[r, k] = xy[a, 0] + t * (xy[b, 0] - xy[a, 0])
        gy[r, k] = xy[a, 1] + t * (xy[b, 1] - xy[a, 1])


@nb.njit(**_JIT, inline="always")
def _renew(graph, xy, ia, ib, fx, gx, gy, r, k0, w, bx0, bx1, by0, by1):
    """Slots ``k0 .. k0 + w - 1`` (mod the ring) of ring ``r`` changed: their proxies (graph)
    and the boxes of their blocks renewed."""
    M = gx.shape[1]
    for lo, hi in ((k0, min(k0 + w, M)), (0, max(k0 + w - M, 0))):
        if hi > lo:
            if graph:
                _proxies(xy, ia, ib, fx, r, lo, hi, gx, gy)
            _rebox(gx, gy, r, lo, hi, bx0, bx1, by0, by1)


@nb.njit(**_JIT, inline="always")
def _winner(graph, px, py, dist, x, fx, fy, ia, ib, penalty, weight, score, bits, rank_of, c_lb,
            slack, bx0, bx1, by0, by1, lb, lbf):
    """The full scan's winner ``(ring, slot)``: the lowest score, ties to the lowest ring rank,
    then the lowest slot; exact, but only blocks whose bound (:func:`_block_bounds`, ``lbf``;
    ``lb`` its bits) is not above the best score so far are scanned, lowest bound first."""
    m, nblk = bx0.shape
    M = fx.shape[1]
    _block_bounds(px, py, weight, c_lb, slack, bx0, bx1, by0, by1, lbf)
    best, best_rank, br, bj = _INF_BITS, m, 0, 0
    while True:
        low = _min_int(lb)
        if low > best:                       # every block left is above the best (or scanned)
            return br, bj
        k = 0
        while lb[k] != low:
            k += 1
        lb[k] = _SCANNED
        r, q = k // nblk, k % nblk
        lo, hi = q * _BLOCK, min(q * _BLOCK + _BLOCK, M)
        if graph:
            low = _graph_block(dist, x, ia, ib, fx, fy, penalty, weight[r], r, lo, hi, score, bits)
        else:
            low = _point_block(px, py, fx, fy, penalty, weight[r], r, lo, hi, score, bits)
        if low > best or (low == best and rank_of[r] > best_rank):
            continue
        j = lo
        while bits[r, j] != low:
            j += 1
        if low < best or rank_of[r] < best_rank or j < bj:
            best, best_rank, br, bj = low, rank_of[r], r, j


@nb.njit(**_JIT, inline="always")
def _move_points(fx, fy, r, px, py, frac_window, k0):
    """Euclidean move: slot ``k0 + e`` (mod the ring) of ring ``r`` by ``frac_window[e]`` of the
    way to ``(px, py)``; returns the first and last ``e`` whose neuron changed (``last < first``:
    none)."""
    M = fx.shape[1]
    first, last = frac_window.shape[0], -1
    for e in range(frac_window.shape[0]):
        k = k0 + e if k0 + e < M else k0 + e - M
        f = frac_window[e]
        x, y = fx[r, k], fy[r, k]
        nx, ny = x + f * (px - x), y + f * (py - y)
        if nx != x or ny != y:
            first, last = min(first, e), e
        fx[r, k], fy[r, k] = nx, ny
    return first, last


@nb.njit(**_JIT, inline="always")
def _point_links(fx, fy, link, r, k0, window):
    """Euclidean links of ring ``r`` that touch slots ``k0 .. k0 + window - 1`` (mod the ring)
    renewed."""
    M = fx.shape[1]
    lo = k0 - 1 if k0 > 0 else M - 1          # link lo joins slots lo and lo + 1
    for k in range(lo, min(lo + window + 1, M - 1)):
        dx, dy = fx[r, k + 1] - fx[r, k], fy[r, k + 1] - fy[r, k]
        link[r, k] = np.sqrt(dx * dx + dy * dy)
    for k in range(max(lo + window + 1 - M, 0)):
        dx, dy = fx[r, k + 1] - fx[r, k], fy[r, k + 1] - fy[r, k]
        link[r, k] = np.sqrt(dx * dx + dy * dy)


# --- the kernel -------------------------------------------------------------------------------------
@nb.njit(**_JIT)
def _init_rings(graph, xy, dist, docks, by_angle, theta0, offset, offsets, m, M, n, radius,
                fx, fy, ia, ib):
    """The JAX kernel's starting rings (``_Euclidean.init``, ``_Graph.init`` / ``init_docks``)."""
    two_pi, pi = np.float32(2 * np.pi), np.float32(np.pi)
    for r in range(m):
        dock = docks[0] if docks.shape[0] == 1 else docks[r]
        if not graph:
            theta = theta0 + two_pi * np.float32(r) / np.float32(m)
            cx = xy[dock, 0] + radius * np.cos(theta)
            cy = xy[dock, 1] + radius * np.sin(theta)
            for j in range(M):
                phi = theta + pi + two_pi * np.float32(j + 1) / np.float32(M + 1)
                fx[r, j] = cx + radius * np.cos(phi)
                fy[r, j] = cy + radius * np.sin(phi)
            continue
        for j in range(M):
            if docks.shape[0] == 1:
                target = by_angle[0, ((r * M + j) * n // (m * M) + offset) % n]
            else:
                target = by_angle[r, (j * n // M + offsets[r]) % n]
            length = dist[dock, target]
            ia[r, j], ib[r, j], fy[r, j] = dock, target, length
            fx[r, j] = min(radius / length, np.float32(0.5)) if length > 0 else np.float32(0)


@nb.njit(**_JIT)
def _one_seed(graph, xy, dist, guards, docks, by_angle, k0, k1, theta0, offset, offsets, m, M,
              reach, mu, alpha, gain0, power, radius, stop, max_epochs, c_lb, slack, winner):
    """One seed's SOM run (the JAX kernel's ``som_winners``); ``winner`` filled; returns
    ``(epochs, converged)``. Euclidean neurons: ``fx, fy`` the coordinates; graph neurons:
    ``ia -> ib`` the path, ``fx`` the fraction ``t`` along it, ``fy`` its length."""
    n = guards.shape[0]
    f32 = np.float32
    radius = f32(radius)
    fx, fy = np.zeros((m, M), np.float32), np.zeros((m, M), np.float32)
    ia, ib = np.zeros((m, M), np.int32), np.zeros((m, M), np.int32)
    _init_rings(graph, xy, dist, docks, by_angle, theta0, offset, offsets, m, M, n, radius,
                fx, fy, ia, ib)
    ends = np.zeros((m, M, 4), np.float32)      # graph: D[p.a, q.a], D[p.a, q.b], D[p.b, q.a], D[p.b, q.b]
    link = np.zeros((m, M), np.float32)         # link k: slot k -> slot k + 1
    length = np.zeros(m, np.float32)
    for r in range(m):
        for k in range(M - 1):
            if graph:
                pa, pb, qa, qb = ia[r, k], ib[r, k], ia[r, k + 1], ib[r, k + 1]
                ends[r, k, 0], ends[r, k, 1] = dist[pa, qa], dist[pa, qb]
                ends[r, k, 2], ends[r, k, 3] = dist[pb, qa], dist[pb, qb]
            link[r, k] = _link(graph, fx, fy, ia, ib, ends, r, k)
        length[r] = _ring_length(graph, fx, fy, ia, ib, link, r, M, xy, dist,
                                 docks[0] if docks.shape[0] == 1 else docks[r])
    # the winner search's blocks: boxes around the neurons (Euclidean) or their proxies
    # (graph, :func:`_proxies`), a bound of each block's scores
    nblk = -(-M // _BLOCK)
    gx, gy = (np.zeros((m, M), np.float32), np.zeros((m, M), np.float32)) if graph else (fx, fy)
    bx0, bx1 = np.zeros((m, nblk), np.float32), np.zeros((m, nblk), np.float32)
    by0, by1 = np.zeros((m, nblk), np.float32), np.zeros((m, nblk), np.float32)
    lb = np.zeros(m * nblk, np.int32)
    lbf = lb.view(np.float32)
    for r in range(m):
        if graph:
            _proxies(xy, ia, ib, fx, r, 0, M, gx, gy)
        _rebox(gx, gy, r, 0, M, bx0, bx1, by0, by1)
    rank_of = np.zeros(m, np.int64)
    old_a = np.zeros(2 * reach + 1, np.int32)
    jumped = np.zeros(2 * reach + 1, np.bool_)        # the move changed the neuron's path
    frac = np.zeros(reach + 1, np.float32)
    frac_window = np.zeros(2 * reach + 1, np.float32)  # slot j - near + e moves by frac_window[e]
    words = np.zeros(n, np.uint32)
    ring_words = np.zeros(m, np.uint32)
    ring_order = np.zeros(m, np.int64)
    weight = np.zeros(m, np.float32)
    penalty = np.zeros((m, M), np.float32)     # inf: inhibited this epoch
    score = np.zeros((m, M), np.float32)
    bits = score.view(np.int32)
    sequence = np.zeros(n, np.int32)
    gain = f32(gain0)
    key0, key1 = _split(k0, k1, 1)                       # k_init, key = split(key)
    epoch, converged = 0, False
    while epoch < max_epochs and not converged:
        kg0, kg1 = _split(key0, key1, 1)
        kr0, kr1 = _split(key0, key1, 2)
        key0, key1 = _split(key0, key1, 0)
        _bits(kg0, kg1, words)
        order = np.argsort(words, kind="mergesort")
        _permutation(kr0, kr1, ring_words, ring_order)
        rank_of[ring_order] = np.arange(m)
        penalty[:] = 0
        for d in range(reach + 1):
            frac[d] = f32(mu) * np.exp(f32(-(d * d)) / (gain * gain))
        # the neighbours whose fraction underflows to 0 stay where they are, bit for bit: the
        # move is cut to the ring distance ``near`` of the last one that moves
        near = reach
        while near > 0 and frac[near] == 0:
            near -= 1
        window = 2 * near + 1
        for e in range(window):
            frac_window[e] = frac[abs(e - near)]
        moving = frac_window[:window]
        for i in range(n):
            x = guards[order[i]]
            px, py = xy[x, 0], xy[x, 1]
            mean = f32(0)
            for r in range(m):
                mean += length[r]
            mean = max(mean / f32(m), f32(1e-30))
            for r in range(m):
                weight[r] = (length[r] / mean) ** f32(power)
            r, j = _winner(graph, px, py, dist, x, fx, fy, ia, ib, penalty, weight, score, bits,
                           rank_of, c_lb, slack, bx0, bx1, by0, by1, lb, lbf)
            # the move: slots j - near .. j + near of ring r (no wrap onto itself)
            k0 = (j - near) % M
            dock = docks[0] if docks.shape[0] == 1 else docks[r]
            if not graph:
                first, last = _move_points(fx, fy, r, px, py, moving, k0)
                if last >= first:
                    c0, cw = (k0 + first) % M, last - first + 1
                    _renew(graph, xy, ia, ib, fx, fx, fy, r, c0, cw, bx0, bx1, by0, by1)
                    _point_links(fx, fy, link, r, c0, cw)
                    length[r] = _ring_length(graph, fx, fy, ia, ib, link, r, M, xy, dist, dock)
                penalty[r, j] = _F32_INF
                sequence[i] = r * M + j
                continue
            first, last = window, -1
            for e in range(window):
                k = k0 + e if k0 + e < M else k0 + e - M
                f = moving[e]
                old_a[e] = ia[r, k]
                jumped[e] = False
                a, b, t, ln = ia[r, k], ib[r, k], fx[r, k], fy[r, k]
                d_ax, d_bx = dist[x, a], dist[x, b]
                da, db = t * ln + d_ax, (f32(1) - t) * ln + d_bx
                via_a = da <= db
                step = f * min(da, db)
                off = t * ln if via_a else (f32(1) - t) * ln
                if step <= off:
                    safe = ln if ln > 0 else f32(1)
                    fx[r, k] = min(max(t + (-step if via_a else step) / safe, f32(0)), f32(1))
                    if fx[r, k] != t:
                        first, last = min(first, e), e
                else:
                    d_end = d_ax if via_a else d_bx
                    safe = d_end if d_end > 0 else f32(1)
                    ia[r, k], ib[r, k] = a if via_a else b, x
                    jumped[e] = True
                    fx[r, k] = min(max((step - off) / safe, f32(0)), f32(1))
                    fy[r, k] = d_end
                    first, last = min(first, e), e
            penalty[r, j] = _F32_INF
            sequence[i] = r * M + j
            if last < first:             # no neuron changed (every step below rounding)
                continue
            _renew(graph, xy, ia, ib, fx, gx, gy, r, (k0 + first) % M, last - first + 1, bx0, bx1,
                   by0, by1)
            # the links that touch a changed neuron (one on each side of them, or all of them
            # when the window is the whole ring)
            whole = window == M
            for e in range(0, window) if whole else range(first - 1, last + 1):
                k = k0 + e if k0 + e < M else k0 + e - M
                k = k + M if k < 0 else k
                if k == M - 1:
                    continue
                eq = e + 1 if e + 1 < window else (0 if whole else -1)
                if (e >= 0 and jumped[e]) or (eq >= 0 and jumped[eq]):
                    # an end point changed: old first end points of neurons k and k + 1
                    # (outside the window: unchanged)
                    opa = old_a[e] if e >= 0 else ia[r, k]
                    oqa = old_a[eq] if eq >= 0 else ia[r, k + 1]
                    aa, ab, ba, bb = ends[r, k, 0], ends[r, k, 1], ends[r, k, 2], ends[r, k, 3]
                    pa, pb, qa, qb = ia[r, k], ib[r, k], ia[r, k + 1], ib[r, k + 1]
                    ends[r, k, 0] = _relinked(pa, qa, opa, oqa, aa, ab, ba, bb, dist, x)
                    ends[r, k, 1] = _relinked(pa, qb, opa, oqa, aa, ab, ba, bb, dist, x)
                    ends[r, k, 2] = _relinked(pb, qa, opa, oqa, aa, ab, ba, bb, dist, x)
                    ends[r, k, 3] = _relinked(pb, qb, opa, oqa, aa, ab, ba, bb, dist, x)
                link[r, k] = _link(graph, fx, fy, ia, ib, ends, r, k)
            length[r] = _ring_length(graph, fx, fy, ia, ib, link, r, M, xy, dist, dock)
        gap = f32(0)
        for i in range(n):
            winner[order[i]] = sequence[i]
        for i in range(n):
            r, j = winner[i] // M, winner[i] % M
            gap = max(gap, _to_dock(graph, fx, fy, ia, ib, r, j, xy, dist, guards[i]))
        gain = f32(1 - alpha) * gain
        epoch += 1
        converged = gap <= stop
    return epoch, converged


@nb.njit(**_JIT)
def _seeds(graph, xy, dist, guards, docks, by_angle, keys, theta0, offset, offsets, m, M, reach,
           mu, alpha, gain0, power, radius, stop, max_epochs, c_lb, slack, winner, epochs,
           converged):
    """:func:`_one_seed` for each row of ``keys`` (uint32 key data), into the output arrays."""
    for s in range(keys.shape[0]):
        e, c = _one_seed(graph, xy, dist, guards, docks, by_angle, np.uint64(keys[s, 0]),
                         np.uint64(keys[s, 1]), theta0[s], offset[s], offsets[s], m, M, reach,
                         mu, alpha, gain0, power, radius, stop, max_epochs, c_lb, slack,
                         winner[s])
        epochs[s], converged[s] = e, c


@nb.njit(cache=True, nogil=True)
def _metric_scale(xy, dist):
    """The largest ``c`` with ``dist[i, j] >= c |xy[i] - xy[j]|`` for every pair (float64; 1 for
    Euclidean distances, about 1 for geodesic ones, 0 if some ``dist`` is 0 between two places)."""
    c = np.inf
    for i in range(xy.shape[0]):
        for j in range(xy.shape[0]):
            dx, dy = np.float64(xy[i, 0]) - xy[j, 0], np.float64(xy[i, 1]) - xy[j, 1]
            e = np.sqrt(dx * dx + dy * dy)
            if e > 0:
                c = min(c, dist[i, j] / e)
    return min(c, 1.0) if c >= 0 else 0.0


def bound_terms(prob, mode: str) -> tuple[float, float]:
    """``(c_lb, slack)`` of the winner search's block bounds (:func:`_block_bounds`): the metric
    scale (1 in Euclidean mode) less 1e-5 for float32 rounding, and 1e-5 of the largest
    coordinate for the rounding of the graph proxies."""
    xy = np.asarray(prob.xy)
    c = 1.0 if mode == "euclidean" else _metric_scale(xy, np.asarray(prob.dist))
    return float(np.float32(c * (1 - 1e-5))), float(np.float32(1e-5 * np.abs(xy).max(initial=0)))


def by_angle(prob) -> np.ndarray:
    """(docks, n) the guards in angular order around each dock (float32 ``arctan2``, stable),
    what ``_Graph.init`` sorts."""
    n = int(prob.n_guards)
    guards = np.asarray(prob.guards)[:n]
    xy = np.asarray(prob.xy)
    rel = xy[guards][None] - xy[np.asarray(prob.docks)][:, None]
    angle = np.arctan2(rel[..., 1], rel[..., 0])
    return np.ascontiguousarray(guards[np.argsort(angle, axis=1, kind="stable")], np.int32)


def som_seeds(prob, keys, draws, *, m: int, mode: str, params: SOMParams = SOMParams()):
    """Run the SOM for each seed: ``keys`` (S, 2) uint32 key data, ``draws`` the seeds'
    ``(theta0 (S,), offset (S,), offsets (S, m))`` of :func:`gridplan.kernels.som.init_draws`.

    ``prob``: an unpadded :func:`gridplan.kernels.som.host_problem`. Returns ``winner (S, n)``
    int32 flat neuron indices ``ring * M + slot``, ``epochs (S,)``, ``converged (S,)``.
    """
    n = int(prob.n_guards)
    if len(prob.guards) != n:
        raise ValueError("som_seeds takes an unpadded problem")
    if prob.docks.shape[0] not in (1, m):
        raise ValueError(f"{prob.docks.shape[0]} docks for {m} rings")
    M = params.neurons_per_ring(n, m)
    S = len(keys)
    winner = np.zeros((S, n), np.int32)
    epochs, converged = np.zeros(S, np.int32), np.zeros(S, np.bool_)
    theta0, offset, offsets = (np.ascontiguousarray(a) for a in draws)
    radius = float(np.float32(params.init_radius_fraction) * np.float32(prob.scale))
    _seeds(mode == "graph", prob.xy, prob.dist, prob.guards, prob.docks, by_angle(prob),
           np.ascontiguousarray(keys, np.uint32), theta0.astype(np.float32),
           offset.astype(np.int32), offsets.astype(np.int32).reshape(S, m), int(m), int(M),
           int(params.reach_slots(M)), float(params.mu), float(params.alpha),
           float(params.initial_gain(n)), float(params.weight_power), radius,
           float(prob.stop_distance), int(params.max_epochs), *bound_terms(prob, mode), winner,
           epochs, converged)
    return winner, epochs, converged
