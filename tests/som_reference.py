"""A slow, loop-by-loop NumPy reference of the SOM (kernels/som.py), for the tests.

It draws its random numbers with the same ``jax.random`` calls as the kernel (so the same key
gives the same permutations) and does all arithmetic in float64 NumPy, one neuron at a time.
"""
from __future__ import annotations

import math

import jax
import numpy as np

from gridplan.kernels.som import SOMParams


def _graph_dist(D, nr, x):
    a, b, t, length = nr
    return min(t * length + D[a, x], (1 - t) * length + D[b, x])


def _graph_between(D, p, q):
    best = math.inf
    for ep, op in ((p[0], p[2] * p[3]), (p[1], (1 - p[2]) * p[3])):
        for eq, oq in ((q[0], q[2] * q[3]), (q[1], (1 - q[2]) * q[3])):
            best = min(best, op + D[ep, eq] + oq)
    if p[0] == q[0] and p[1] == q[1]:
        best = min(best, abs(p[2] - q[2]) * p[3])
    if p[0] == q[1] and p[1] == q[0]:
        best = min(best, abs(p[2] - (1 - q[2])) * p[3])
    return best


def _graph_move(D, nr, x, frac):
    a, b, t, length = nr
    da, db = t * length + D[a, x], (1 - t) * length + D[b, x]
    step = frac * min(da, db)
    via_a = da <= db
    off, end = (t * length, a) if via_a else ((1 - t) * length, b)
    if step <= off:
        t = t - step / length if via_a else t + step / length
        return (a, b, min(max(t, 0.0), 1.0), length)
    return (end, x, min(max((step - off) / D[end, x], 0.0), 1.0), D[end, x])


def som_reference(key, xy, dist, depot, m, params: SOMParams, mode):
    """Return (winner per guard, epochs run) exactly as the kernel defines them."""
    xy = np.asarray(xy, float)
    D = np.linalg.norm(xy[:, None] - xy[None], axis=-1) if dist is None else np.asarray(dist, float)
    guards = [i for i in range(len(xy)) if i != depot]
    n = len(guards)
    M = params.neurons_per_ring(n, m)
    scale = D[depot].max()
    stop = params.stop_fraction * scale if params.stop_distance is None else params.stop_distance
    radius = params.init_radius_fraction * scale
    k_init, key = jax.random.split(key)

    if mode == "euclidean":
        theta0 = float(jax.random.uniform(k_init, (), maxval=2 * np.pi))
        rings = []
        for r in range(m):
            th = theta0 + 2 * np.pi * r / m
            c = xy[depot] + radius * np.array([np.cos(th), np.sin(th)])
            rings.append([c + radius * np.array([np.cos(th + np.pi + 2 * np.pi * (j + 1) / (M + 1)),
                                                 np.sin(th + np.pi + 2 * np.pi * (j + 1) / (M + 1))])
                          for j in range(M)])
        dist_to = lambda nr, x: float(np.linalg.norm(nr - xy[x]))
        between = lambda p, q: float(np.linalg.norm(p - q))
        move = lambda nr, x, f: nr + f * (xy[x] - nr)
        depot_nr = xy[depot]
    else:
        ang = [math.atan2(xy[g, 1] - xy[depot, 1], xy[g, 0] - xy[depot, 0]) for g in guards]
        by_angle = [guards[i] for i in np.argsort(np.array(ang, np.float32), kind="stable")]
        offset = int(jax.random.randint(k_init, (), 0, n))
        rings = []
        for r in range(m):
            ring = []
            for j in range(M):
                g = by_angle[((r * M + j) * n // (m * M) + offset) % n]
                length = D[depot, g]
                ring.append((depot, g, min(radius / length, 0.5) if length > 0 else 0.0, length))
            rings.append(ring)
        dist_to = lambda nr, x: _graph_dist(D, nr, x)
        between = lambda p, q: _graph_between(D, p, q)
        move = lambda nr, x, f: _graph_move(D, nr, x, f)
        depot_nr = (depot, depot, 0.0, 0.0)

    def ring_length(ring):
        pts = [depot_nr, *ring, depot_nr]
        return sum(between(pts[i], pts[i + 1]) for i in range(len(pts) - 1))

    lengths = [ring_length(r) for r in rings]
    gain = params.initial_gain(n)
    winner = [0] * n
    for epoch in range(params.max_epochs):
        key, k_guards, k_rings = jax.random.split(key, 3)
        words = np.asarray(jax.random.bits(k_guards, (n,), 'uint32'))
        order = np.argsort(words, kind="stable")     # the kernel's guard order
        ring_order = np.asarray(jax.random.permutation(k_rings, m))
        inhibited = np.zeros((m, M), bool)
        for pos in order:
            x = guards[pos]
            avg = sum(lengths) / m
            best, best_rj = math.inf, None
            for r in ring_order:
                w = (lengths[r] / avg) ** params.weight_power
                for j in range(M):
                    if not inhibited[r, j] and w * dist_to(rings[r][j], x) < best:
                        best, best_rj = w * dist_to(rings[r][j], x), (r, j)
            r, j = best_rj
            inhibited[r, j] = True
            winner[pos] = r * M + j
            for k in range(M):
                delta = min(abs(k - j), M - abs(k - j))
                if delta < params.neighbourhood_fraction * M:
                    f = params.mu * math.exp(-(delta**2) / gain**2)
                    rings[r][k] = move(rings[r][k], x, f)
            lengths[r] = ring_length(rings[r])
        gain *= 1 - params.alpha
        gap = max(dist_to(rings[w // M][w % M], guards[i]) for i, w in enumerate(winner))
        if gap <= stop:
            return winner, epoch + 1
    return winner, params.max_epochs
