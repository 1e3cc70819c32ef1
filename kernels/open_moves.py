"""numba: the best MinMax moves from the longest open path into the others
(``gridplan.routing.open_routes.improve_open_routes``).

Paths are given flat: path ``q`` is ``flat[offs[q]:offs[q + 1]]`` = ``[start, g_1 .. g_k, end]``
with cost ``costs[q]``; ``w`` is the longest. Each function returns the best move's
``(score, total, q, i, j, ...)``: ``score`` the longer of the two changed paths, ``total`` their
sum (the tie-break), ``q = -1`` when there is none. Ties go to the first ``q``, then ``i``,
then ``j``.

- relocation: guard ``i`` of ``w`` (``path[i + 1]``) into gap ``j`` of ``q`` (after its point ``j``);
- exchange: guard ``i`` of ``w`` and guard ``j`` of ``q`` swapped, each to its cheapest place;
- tail exchange (2-opt*): the tails after point ``i`` of ``w`` and point ``j`` of ``q``
  swapped, each driven to its new end as it is or reversed (``flip_w``, ``flip_q``).
"""
from __future__ import annotations

import numba as nb
import numpy as np

_JIT = dict(cache=True, nogil=True)


@nb.njit(**_JIT)
def _better(s, t, bs, bt):
    return s < bs or (s == bs and t < bt)


@nb.njit(**_JIT)
def best_relocation(flat, offs, costs, w, cost):
    w0 = offs[w]
    ka = offs[w + 1] - w0 - 2
    bs, bt, bq, bi, bj = np.inf, np.inf, -1, -1, -1
    for q in range(offs.shape[0] - 1):
        if q == w:
            continue
        q0, q1 = offs[q], offs[q + 1]
        for i in range(ka):
            prv, a, nxt = flat[w0 + i], flat[w0 + i + 1], flat[w0 + i + 2]
            new_w = costs[w] + cost[prv, nxt] - cost[prv, a] - cost[a, nxt]
            ins, gap = np.inf, -1
            for t in range(q1 - q0 - 1):
                u, v = flat[q0 + t], flat[q0 + t + 1]
                d = cost[u, a] + cost[a, v] - cost[u, v]
                if d < ins:
                    ins, gap = d, t
            new_q = costs[q] + ins
            s = max(new_w, new_q)
            if _better(s, new_w + new_q, bs, bt):
                bs, bt, bq, bi, bj = s, new_w + new_q, q, i, gap
    return bs, bt, bq, bi, bj


@nb.njit(**_JIT)
def _top3(flat, p0, k, others, cost):
    """For each point of ``others``: its three cheapest gaps in the path at ``p0`` with ``k``
    guards (indices, -1 past the gaps) and their insertion costs."""
    n = others.shape[0]
    idx = np.full((n, 3), -1, np.int64)
    val = np.full((n, 3), np.inf)
    for b in range(n):
        g = others[b]
        for t in range(k + 1):
            u, v = flat[p0 + t], flat[p0 + t + 1]
            d = cost[u, g] + cost[g, v] - cost[u, v]
            if d < val[b, 2]:
                pos = 2
                while pos > 0 and d < val[b, pos - 1]:
                    val[b, pos], idx[b, pos] = val[b, pos - 1], idx[b, pos - 1]
                    pos -= 1
                val[b, pos], idx[b, pos] = d, t
    return idx, val


@nb.njit(**_JIT)
def _insert_without(flat, p0, i, g, top_idx, top_val, b, cost):
    """Cheapest insertion of ``g`` into the path at ``p0`` with its guard ``i`` taken out."""
    best = np.inf
    for s in range(3):
        t = top_idx[b, s]
        if t >= 0 and t != i and t != i + 1:
            best = top_val[b, s]
            break
    u, v = flat[p0 + i], flat[p0 + i + 2]
    return min(best, cost[u, g] + cost[g, v] - cost[u, v])


@nb.njit(**_JIT)
def best_exchange(flat, offs, costs, w, cost):
    w0 = offs[w]
    ka = offs[w + 1] - w0 - 2
    a_pts = flat[w0 + 1:w0 + 1 + ka].copy()
    bs, bt, bq, bi, bj = np.inf, np.inf, -1, -1, -1
    for q in range(offs.shape[0] - 1):
        q0 = offs[q]
        kb = offs[q + 1] - q0 - 2
        if q == w or kb < 1:
            continue
        b_pts = flat[q0 + 1:q0 + 1 + kb].copy()
        into_a_idx, into_a_val = _top3(flat, w0, ka, b_pts, cost)
        into_b_idx, into_b_val = _top3(flat, q0, kb, a_pts, cost)
        for i in range(ka):
            prv, a, nxt = flat[w0 + i], flat[w0 + i + 1], flat[w0 + i + 2]
            rem_a = cost[prv, nxt] - cost[prv, a] - cost[a, nxt]
            for j in range(kb):
                pb, b, nb_ = flat[q0 + j], flat[q0 + j + 1], flat[q0 + j + 2]
                rem_b = cost[pb, nb_] - cost[pb, b] - cost[b, nb_]
                new_w = costs[w] + rem_a + _insert_without(flat, w0, i, b, into_a_idx, into_a_val, j, cost)
                new_q = costs[q] + rem_b + _insert_without(flat, q0, j, a, into_b_idx, into_b_val, i, cost)
                s = max(new_w, new_q)
                if _better(s, new_w + new_q, bs, bt):
                    bs, bt, bq, bi, bj = s, new_w + new_q, q, i, j
    return bs, bt, bq, bi, bj


@nb.njit(**_JIT)
def _prefix(flat, p0, k, cost):
    acc = np.zeros(k + 1)
    for t in range(k):
        acc[t + 1] = acc[t] + cost[flat[p0 + t], flat[p0 + t + 1]]
    return acc


@nb.njit(**_JIT)
def _joined(head_last, head_cost, flat, o0, ko, acc_o, j, end, cost):
    """``(cost, flipped)``: a head (cost ``head_cost``, ending at ``head_last``) followed by the
    other path's tail after its point ``j``, to ``end``."""
    if j >= ko:
        return head_cost + cost[head_last, end], False
    first, last = flat[o0 + j + 1], flat[o0 + ko]
    tail = acc_o[ko] - acc_o[j + 1]
    fwd = head_cost + cost[head_last, first] + tail + cost[last, end]
    bwd = head_cost + cost[head_last, last] + tail + cost[first, end]
    return (bwd, True) if bwd < fwd else (fwd, False)


@nb.njit(**_JIT)
def best_tail_exchange(flat, offs, costs, w, cost):
    w0 = offs[w]
    ka = offs[w + 1] - w0 - 2
    end_w = flat[offs[w + 1] - 1]
    acc_w = _prefix(flat, w0, ka, cost)
    bs, bt, bq, bi, bj, bfw, bfq = np.inf, np.inf, -1, -1, -1, False, False
    for q in range(offs.shape[0] - 1):
        if q == w:
            continue
        q0 = offs[q]
        kb = offs[q + 1] - q0 - 2
        end_q = flat[offs[q + 1] - 1]
        acc_q = _prefix(flat, q0, kb, cost)
        for i in range(ka + 1):
            for j in range(kb + 1):
                new_w, fw = _joined(flat[w0 + i], acc_w[i], flat, q0, kb, acc_q, j, end_w, cost)
                new_q, fq = _joined(flat[q0 + j], acc_q[j], flat, w0, ka, acc_w, i, end_q, cost)
                s = max(new_w, new_q)
                if _better(s, new_w + new_q, bs, bt):
                    bs, bt, bq, bi, bj, bfw, bfq = s, new_w + new_q, q, i, j, fw, fq
    return bs, bt, bq, bi, bj, bfw, bfq
