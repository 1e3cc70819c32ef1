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
presentation on willow 945); here a presentation is one pass over the ``m x M`` neurons for the
winner and a pass over the moved window (``2 reach + 1`` neurons) and its links, with the
graph mode's link end distances kept between presentations as in the JAX kernel.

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
def _graph_dist(row, a, b, t, length):
    """Distance of the neuron ``t`` along path ``a -> b`` to the point whose distance row is ``row``."""
    return min(t * length + row[a], (np.float32(1) - t) * length + row[b])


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
def _relinked(u, v, opa, oqa, aa, ab, ba, bb, row_x, x):
    """``_Graph.relink_ends``'s one ``(u, v)``: ``D[u, v]`` from the old ends or the row of ``x``."""
    if u == x:
        return row_x[v]
    if v == x:
        return row_x[u]
    if u == opa:
        return aa if v == oqa else ab
    return ba if v == oqa else bb


@nb.njit(**_JIT)
def _to_dock(graph, fx, fy, ia, ib, r, k, xy, dist, dock):
    """Distance of neuron ``(r, k)`` to point ``dock``."""
    if graph:
        return _graph_dist(dist[dock], ia[r, k], ib[r, k], fx[r, k], fy[r, k])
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
    """Ring ``r``'s length dock -> slots 0..M-1 -> dock (links summed in float64)."""
    inner = 0.0
    for k in range(M - 1):
        inner += link[r, k]
    ends = (_to_dock(graph, fx, fy, ia, ib, r, 0, xy, dist, dock)
            + _to_dock(graph, fx, fy, ia, ib, r, M - 1, xy, dist, dock))
    return np.float32(inner) + ends


_SCAN = dict(cache=True, nogil=True, fastmath={"contract", "nnan", "nsz"})   # exact here


@nb.njit(**_JIT)
def _min_bits(scores):
    """The smallest of non-negative float32 ``scores`` as its int32 bit pattern (which orders
    non-negative floats, inf included, as the floats): an integer min, which LLVM vectorises
    (a float min reduction it does not)."""
    bits = scores.view(np.int32)
    low = bits[0]
    for j in range(1, bits.shape[0]):
        low = bits[j] if bits[j] < low else low
    return low


@nb.njit(**_SCAN)
def _point_scores(px, py, x, y, penalty, w, out):
    """``out = w * |(px, py) - neuron| + penalty`` over one ring's neurons; returns the minimum
    (:func:`_min_bits`)."""
    for j in range(out.shape[0]):
        dx, dy = px - x[j], py - y[j]
        out[j] = w * np.sqrt(dx * dx + dy * dy) + penalty[j]
    return _min_bits(out)


@nb.njit(**_SCAN)
def _graph_scores(row_x, a, b, t, length, penalty, w, out):
    """:func:`_point_scores` of graph neurons (the point's distance row ``row_x``)."""
    one = np.float32(1)
    for j in range(out.shape[0]):
        d = min(t[j] * length[j] + row_x[a[j]], (one - t[j]) * length[j] + row_x[b[j]])
        out[j] = w * d + penalty[j]
    return _min_bits(out)


@nb.njit(**_JIT)
def _move_points(x, y, px, py, frac_window, k0):
    """Euclidean move: slot ``k0 + e`` (mod the ring) by ``frac_window[e]`` of the way to
    ``(px, py)``, as two contiguous (vectorised) stretches."""
    M, W = x.shape[0], frac_window.shape[0]
    hi = min(k0 + W, M)
    for k in range(k0, hi):
        f = frac_window[k - k0]
        x[k] += f * (px - x[k])
        y[k] += f * (py - y[k])
    for k in range(k0 + W - hi):
        f = frac_window[hi - k0 + k]
        x[k] += f * (px - x[k])
        y[k] += f * (py - y[k])


@nb.njit(cache=True, nogil=True, fastmath={"contract", "reassoc"})
def _point_ring_length(x, y, dock_x, dock_y):
    """Euclidean ring length dock -> slots -> dock, every link recomputed (one vectorised pass:
    cheaper than tracking the moved window's links)."""
    inner = 0.0
    for k in range(x.shape[0] - 1):
        dx, dy = x[k + 1] - x[k], y[k + 1] - y[k]
        inner += np.sqrt(dx * dx + dy * dy)
    fx, fy, lx, ly = dock_x - x[0], dock_y - y[0], dock_x - x[-1], dock_y - y[-1]
    return np.float32(inner) + (np.sqrt(fx * fx + fy * fy) + np.sqrt(lx * lx + ly * ly))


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
              reach, mu, alpha, gain0, power, radius, stop, max_epochs, winner):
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
    window = 2 * reach + 1
    old_a = np.zeros(window, np.int32)
    jumped = np.zeros(window, np.bool_)               # the move changed the neuron's path
    frac = np.zeros(reach + 1, np.float32)
    frac_window = np.zeros(window, np.float32)       # slot j - reach + e moves by frac_window[e]
    words = np.zeros(n, np.uint32)
    ring_words = np.zeros(m, np.uint32)
    ring_order = np.zeros(m, np.int64)
    weight = np.zeros(m, np.float32)
    penalty = np.zeros((m, M), np.float32)     # inf: inhibited this epoch
    score = np.zeros((m, M), np.float32)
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
        penalty[:] = 0
        for d in range(reach + 1):
            frac[d] = f32(mu) * np.exp(f32(-(d * d)) / (gain * gain))
        for e in range(window):
            frac_window[e] = frac[abs(e - reach)]
        for i in range(n):
            x = guards[order[i]]
            row_x = dist[x]
            px, py = xy[x, 0], xy[x, 1]
            mean = f32(0)
            for r in range(m):
                mean += length[r]
            mean = max(mean / f32(m), f32(1e-30))
            for r in range(m):
                weight[r] = (length[r] / mean) ** f32(power)
            # the winner: lowest score, ties to the first ring of ring_order, then the lowest slot
            best, br = _INF_BITS, 0
            for rank in range(m):
                r = ring_order[rank]
                if graph:
                    low = _graph_scores(row_x, ia[r], ib[r], fx[r], fy[r], penalty[r], weight[r],
                                        score[r])
                else:
                    low = _point_scores(px, py, fx[r], fy[r], penalty[r], weight[r], score[r])
                if low < best:
                    best, br = low, r
            r, j = br, 0
            bits = score[r].view(np.int32)
            while bits[j] != best:
                j += 1
            # the move: slots j - reach .. j + reach of ring r (no wrap onto itself)
            k0 = (j - reach) % M
            dock = docks[0] if docks.shape[0] == 1 else docks[r]
            if not graph:
                _move_points(fx[r], fy[r], px, py, frac_window, k0)
                length[r] = _point_ring_length(fx[r], fy[r], xy[dock, 0], xy[dock, 1])
                penalty[r, j] = _F32_INF
                sequence[i] = r * M + j
                continue
            for e in range(window):
                k = k0 + e if k0 + e < M else k0 + e - M
                f = frac_window[e]
                old_a[e] = ia[r, k]
                jumped[e] = False
                a, b, t, ln = ia[r, k], ib[r, k], fx[r, k], fy[r, k]
                d_ax, d_bx = row_x[a], row_x[b]
                da, db = t * ln + d_ax, (f32(1) - t) * ln + d_bx
                via_a = da <= db
                step = f * min(da, db)
                off = t * ln if via_a else (f32(1) - t) * ln
                if step <= off:
                    safe = ln if ln > 0 else f32(1)
                    fx[r, k] = min(max(t + (-step if via_a else step) / safe, f32(0)), f32(1))
                else:
                    d_end = d_ax if via_a else d_bx
                    safe = d_end if d_end > 0 else f32(1)
                    ia[r, k], ib[r, k] = a if via_a else b, x
                    jumped[e] = True
                    fx[r, k] = min(max((step - off) / safe, f32(0)), f32(1))
                    fy[r, k] = d_end
            # the links that touch a moved neuron (window - 1 inside it, one on each side, or
            # all of them when the window is the whole ring)
            whole = window == M
            for e in range(0 if whole else -1, window):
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
                    ends[r, k, 0] = _relinked(pa, qa, opa, oqa, aa, ab, ba, bb, row_x, x)
                    ends[r, k, 1] = _relinked(pa, qb, opa, oqa, aa, ab, ba, bb, row_x, x)
                    ends[r, k, 2] = _relinked(pb, qa, opa, oqa, aa, ab, ba, bb, row_x, x)
                    ends[r, k, 3] = _relinked(pb, qb, opa, oqa, aa, ab, ba, bb, row_x, x)
                link[r, k] = _link(graph, fx, fy, ia, ib, ends, r, k)
            length[r] = _ring_length(graph, fx, fy, ia, ib, link, r, M, xy, dist, dock)
            penalty[r, j] = _F32_INF
            sequence[i] = r * M + j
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
           mu, alpha, gain0, power, radius, stop, max_epochs, winner, epochs, converged):
    """:func:`_one_seed` for each row of ``keys`` (uint32 key data), into the output arrays."""
    for s in range(keys.shape[0]):
        e, c = _one_seed(graph, xy, dist, guards, docks, by_angle, np.uint64(keys[s, 0]),
                         np.uint64(keys[s, 1]), theta0[s], offset[s], offsets[s], m, M, reach,
                         mu, alpha, gain0, power, radius, stop, max_epochs, winner[s])
        epochs[s], converged[s] = e, c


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
           float(prob.stop_distance), int(params.max_epochs), winner, epochs, converged)
    return winner, epochs, converged
