"""The self-organising map (SOM) of the paper for MinMax mTSP (Somhom et al. 1999), in JAX.

``m`` rings of ``M = ceil(2 n / m)`` neurons, one per robot, start on small loops through the
depot. Each epoch visits the guards in a random order; for guard ``x`` the winner is the
not-yet-inhibited neuron minimising ``(L_r / L_avg)**4 * dist(x, neuron)`` (``L_r`` the length
of ring ``r`` through the depot); the winner and its ring neighbours at ring distance
``delta < 0.2 M`` move toward ``x`` by ``mu * exp(-delta**2 / G**2)`` of the way; the gain
decays, ``G <- (1 - alpha) G``. The run stops when every guard's winner lies within
``stop_distance`` of it, or after ``max_epochs``. The route of robot ``r`` is the depot, the
guards won by ring ``r`` in ring order, the depot.

Two spaces share the loop (``mode``):

- ``"euclidean"``: neurons are plain 2-D points (classic Somhom).
- ``"graph"``: only the (N, N) shortest-path matrix ``D`` is trusted (map mode). A neuron lives
  ON a shortest path: edge ``(a, b)`` and a fraction ``t`` along it, so
  ``dist(neuron, x) = min(t D[a,b] + D[a,x], (1-t) D[a,b] + D[b,x])``; moving toward ``x``
  walks along that path (past ``a``, the neuron continues on the path ``a -> x``), so neurons
  never cut through walls. Neuron-to-neuron lengths go through the edges' end points (an
  upper bound on the geodesic where two paths share a stretch).

The kernel is pure and knows nothing of ``jit``/``vmap``: :func:`som_winners` maps a PRNG key to
each guard's winning neuron; ``gridplan.routing`` jits it once and vmaps it over seeds.

Padding (one compilation for many sizes): :func:`make_problem` can pad a problem to ``pad_to``
guards. The real guard count ``n`` is then a traced value: only the ``n`` real guards are
presented (a loop with a traced trip count), the real ``M = ceil(2 n / m)`` neurons per ring
are used and the padded ones are inhibited for good, never move and never enter a ring length.
The guard order of an epoch is a stable sort of ``n_pad`` random 32-bit words with the padded
guards' words set to the largest value; the words are a prefix-consistent function of the key,
so a padded run presents the same guards in the same order as the unpadded run and gives the
same winners (up to float summation order in the ring lengths).

Example (Euclidean, 4 guards around a depot at the origin, 2 robots)::

    >>> import jax, jax.numpy as jnp
    >>> xy = jnp.array([[0., 0.], [1, 0], [0, 1], [-1, 0], [0, -1]])
    >>> prob = make_problem(xy, None, depot=0)
    >>> out = som_winners(jax.random.key(0), prob, m=2, params=SOMParams(), mode="euclidean")
    >>> out.winner.shape    # one flat neuron index (ring * M + slot) per guard
    (4,)
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gridplan.kernels.som_params import SOMParams  # noqa: F401  (light module: no JAX)

MODES = ("euclidean", "graph")


class SOMProblem(NamedTuple):
    """Arrays of one instance (all points, depot included, indexed 0..N-1), maybe padded.

    Padded: ``guards`` has ``n_pad`` entries, the first ``n_guards`` are the real guards (the
    rest point at the depot and are never presented); padded points after the real ones have
    zero distances and are referenced by nothing.
    """

    xy: jax.Array        # (N, 2) coordinates: the Euclidean space; start directions in graph mode
    dist: jax.Array      # (N, N) symmetric shortest-path lengths (graph mode; Euclidean in
                         # euclidean mode): row ``x`` holds every point's distance to ``x``
    guards: jax.Array    # (n_pad,) int32 point indices of the guards (every point but the docks)
    depot: jax.Array     # () int32: the depot, or the first dock
    docks: jax.Array     # (1,) int32 one depot shared by every ring, or (m,) ring r's own dock
    scale: jax.Array     # () largest depot-to-point distance
    stop_distance: jax.Array  # () termination distance
    n_guards: jax.Array  # () int32 real guards (the first n_guards of ``guards``)


class EdgeNeurons(NamedTuple):
    """Graph-mode neurons: a fraction ``t`` along the shortest path ``a -> b`` of length ``length``."""

    a: jax.Array
    b: jax.Array
    t: jax.Array
    length: jax.Array


class SOMOutput(NamedTuple):
    winner: jax.Array     # (n_pad,) flat neuron index ring * M_pad + slot of each guard's last winner
    epochs: jax.Array     # () epochs run
    converged: jax.Array  # () bool: stopped by the distance rule, not by max_epochs


class _State(NamedTuple):
    neurons: PointNeurons | EdgeNeurons   # fields (m, M_pad)
    ring_length: jax.Array             # (m,)
    gain: jax.Array                    # ()
    key: jax.Array
    epoch: jax.Array                   # ()
    winner: jax.Array                  # (n_pad,)
    sequence: jax.Array                # (n_pad,) winners in presentation order (scratch)
    converged: jax.Array               # () bool


def make_problem(xy, dist, *, depot, stop_distance=None, stop_fraction: float = 1e-3,
                 pad_to: int | None = None) -> SOMProblem:
    """Pack validated host arrays into a :class:`SOMProblem` (float32). ``dist=None``: Euclidean;
    a matrix must be symmetric (``solve_minmax`` checks it).

    ``depot``: one point index (every ring passes through it), or one dock per ring (a
    sequence of ``m``; the docks are no guards). ``pad_to``: pad to this many guards (at least
    the real count) so that problems of different sizes share one compiled kernel.
    """
    host = host_problem(xy, dist, depot=depot, stop_distance=stop_distance,
                        stop_fraction=stop_fraction, pad_to=pad_to)
    return SOMProblem(*(jnp.asarray(a) for a in host))


def host_problem(xy, dist, *, depot, stop_distance=None, stop_fraction: float = 1e-3,
                 pad_to: int | None = None) -> SOMProblem:
    """:func:`make_problem` as NumPy arrays (what the CPU kernel, ``kernels/som_numba.py``, reads)."""
    xy = np.asarray(xy, np.float64)
    if dist is None:
        dist = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    dist = np.asarray(dist, np.float64)
    docks = np.atleast_1d(np.asarray(depot, np.int32))
    if (docks == docks[0]).all():
        docks = docks[:1]
    depot = int(docks[0])
    is_dock = np.zeros(xy.shape[0], bool)
    is_dock[docks] = True
    n_points = xy.shape[0]
    n = n_points - int(is_dock.sum())
    n_pad = n if pad_to is None else int(pad_to)
    if n_pad < n:
        raise ValueError(f"pad_to={n_pad} is below the {n} guards")
    N = n_pad + (n_points - n)          # the guards, padded, and the docks
    xy_p = np.empty((N, 2), np.float32)
    xy_p[:n_points] = xy
    xy_p[n_points:] = xy[depot]
    dist_p = np.zeros((N, N), np.float32)
    dist_p[:n_points, :n_points] = dist
    guards = np.full(n_pad, depot, np.int32)
    guards[:n] = np.flatnonzero(~is_dock)
    scale = max(float(np.float32(dist_p[docks].max())), 1e-12)
    stop = stop_fraction * np.float32(scale) if stop_distance is None else stop_distance
    return SOMProblem(xy_p, dist_p, guards, np.int32(depot), docks, np.float32(scale),
                      np.float32(stop), np.int32(n))


# --- the Euclidean space: neurons are points, one array per coordinate (fast under vmap) ------
class PointNeurons(NamedTuple):
    """Euclidean-mode neurons: coordinates ``x`` and ``y`` (separate arrays, not ``(..., 2)``)."""

    x: jax.Array
    y: jax.Array


def _last(nr, index):
    """Neuron ``index`` (a traced scalar) of the last axis, with that axis removed."""
    return jax.tree.map(lambda z: jnp.take(z, index, axis=-1), nr)


def _shift(nr):
    """``q[..., k] = nr[..., k + 1]`` (the last one wraps; it is masked by the caller)."""
    return jax.tree.map(lambda z: jnp.roll(z, -1, axis=-1), nr)


def _ring_length(space, prob, ring, M, dock, ends=None):
    """Length dock -> ring[..., 0] -> ... -> ring[..., M-1] -> dock (the first M slots);
    ``dock``: a scalar, or one per ring of ``ring``'s leading axis; ``ends``: the links' end
    point distances, :meth:`_Graph.link_ends` of ``(ring, _shift(ring))`` (graph mode)."""
    inner = space.between(prob, ring, _shift(ring), ends)
    slots = jnp.arange(inner.shape[-1])
    inner = jnp.where(slots < M - 1, inner, 0.0).sum(-1)
    first = jax.tree.map(lambda z: z[..., 0], ring)
    return inner + (space.dist_to(prob, first, dock) + space.dist_to(prob, _last(ring, M - 1), dock))


def _ring_docks(prob, m):
    """The dock of each of the ``m`` rings: the shared depot (a scalar), or ``(m,)`` own docks."""
    return prob.depot if prob.docks.shape[0] == 1 else prob.docks


class _Euclidean:
    @staticmethod
    def init(key, prob: SOMProblem, m: int, M_pad: int, M, n, radius):
        theta0 = jax.random.uniform(key, (), maxval=2 * jnp.pi)
        theta = theta0 + 2 * jnp.pi * jnp.arange(m) / m                      # (m,) ring directions
        dock = _ring_docks(prob, m)
        cx = prob.xy[dock, 0] + radius * jnp.cos(theta)
        cy = prob.xy[dock, 1] + radius * jnp.sin(theta)
        phi = theta[:, None] + jnp.pi + 2 * jnp.pi * (jnp.arange(M_pad) + 1) / (M + 1).astype(jnp.float32)
        return PointNeurons(cx[:, None] + radius * jnp.cos(phi), cy[:, None] + radius * jnp.sin(phi))

    @staticmethod
    def toward(prob, nr, x):
        """What winner search and move need of each neuron w.r.t. point ``x``."""
        dx, dy = prob.xy[x, 0] - nr.x, prob.xy[x, 1] - nr.y
        return dx, dy, jnp.sqrt(dx**2 + dy**2)

    @staticmethod
    def dist_to(prob, nr, x):
        return _Euclidean.toward(prob, nr, x)[2]

    @staticmethod
    def move(prob, nr, x, frac, toward):
        dx, dy, _ = toward
        return PointNeurons(nr.x + frac * dx, nr.y + frac * dy)

    @staticmethod
    def link_ends(prob, p, q):
        return None

    @staticmethod
    def relink_ends(prob, old_p, old_q, ends, p, q, x):
        return None

    @staticmethod
    def between(prob, p, q, ends=None):
        return jnp.sqrt((q.x - p.x) ** 2 + (q.y - p.y) ** 2)


# --- the graph space: neurons on shortest paths between points ----------------------------------
def _safe(x):
    return jnp.where(x > 0, x, 1.0)


class _Graph:
    @staticmethod
    def init(key, prob: SOMProblem, m: int, M_pad: int, M, n, radius):
        if prob.docks.shape[0] > 1:
            return _Graph.init_docks(key, prob, m, M_pad, M, n, radius)
        n_pad = prob.guards.shape[0]
        rel = prob.xy[prob.guards] - prob.xy[prob.depot]
        angle = jnp.where(jnp.arange(n_pad) < n, jnp.arctan2(rel[:, 1], rel[:, 0]), jnp.inf)
        by_angle = prob.guards[jnp.argsort(angle)]
        offset = jax.random.randint(key, (), 0, n)
        q = jnp.arange(m)[:, None] * M + jnp.arange(M_pad)                 # (m, M_pad)
        target = by_angle[(q * n // (m * M) + offset) % n]
        return _Graph.start_on_paths(prob, jnp.full((m, M_pad), prob.depot, jnp.int32), target, radius)

    @staticmethod
    def init_docks(key, prob: SOMProblem, m: int, M_pad: int, M, n, radius):
        """Several docks: ring ``r`` starts as a small loop around its own dock, its neurons on
        the paths toward the guards in angular order around that dock."""
        n_pad = prob.guards.shape[0]
        rel = prob.xy[prob.guards][None] - prob.xy[prob.docks][:, None]      # (m, n_pad, 2)
        angle = jnp.where(jnp.arange(n_pad) < n, jnp.arctan2(rel[..., 1], rel[..., 0]), jnp.inf)
        by_angle = prob.guards[jnp.argsort(angle, axis=1)]                     # (m, n_pad)
        offset = jax.random.randint(key, (m, 1), 0, n)
        target = jnp.take_along_axis(by_angle, (jnp.arange(M_pad) * n // M + offset) % n, axis=1)
        a = jnp.broadcast_to(prob.docks[:, None], (m, M_pad)).astype(jnp.int32)
        return _Graph.start_on_paths(prob, a, target, radius)

    @staticmethod
    def start_on_paths(prob: SOMProblem, a, target, radius):
        """Neurons ``radius`` along the paths ``a -> target`` (at most half way)."""
        length = prob.dist[a, target]
        t = jnp.where(length > 0, jnp.minimum(radius / _safe(length), 0.5), 0.0)
        return EdgeNeurons(a, target.astype(jnp.int32), t, length)

    @staticmethod
    def toward(prob, nr, x):
        if jnp.ndim(x) == 0:      # one point: a contiguous row (dist is symmetric)
            to_x = prob.dist[x]
            d_ax, d_bx = to_x[nr.a], to_x[nr.b]
        else:                     # one point per neuron
            d_ax, d_bx = prob.dist[nr.a, x], prob.dist[nr.b, x]
        da = nr.t * nr.length + d_ax
        db = (1 - nr.t) * nr.length + d_bx
        return da, db, jnp.minimum(da, db), d_ax, d_bx

    @staticmethod
    def dist_to(prob, nr, x):
        return _Graph.toward(prob, nr, x)[2]

    @staticmethod
    def move(prob, nr, x, frac, toward):
        da, db, dmin, d_ax, d_bx = toward
        via_a = da <= db
        step = frac * dmin
        off = jnp.where(via_a, nr.t * nr.length, (1 - nr.t) * nr.length)   # neuron -> end point
        end = jnp.where(via_a, nr.a, nr.b)
        stay = step <= off
        t_same = nr.t + jnp.where(via_a, -step, step) / _safe(nr.length)
        d_end = jnp.where(via_a, d_ax, d_bx)                                # dist[end, x]
        t_next = jnp.clip((step - off) / _safe(d_end), 0.0, 1.0)
        return EdgeNeurons(
            a=jnp.where(stay, nr.a, end),
            b=jnp.where(stay, nr.b, x).astype(nr.b.dtype),
            t=jnp.where(stay, jnp.clip(t_same, 0.0, 1.0), t_next),
            length=jnp.where(stay, nr.length, d_end),
        )

    @staticmethod
    def link_ends(prob, p: EdgeNeurons, q: EdgeNeurons):
        """``(D[p.a, q.a], D[p.a, q.b], D[p.b, q.a], D[p.b, q.b])``: what :meth:`between` reads
        of the distance matrix (random 2-D gathers: the SOM's costliest reads, so a ring's are
        kept between presentations and renewed by :meth:`relink_ends`)."""
        return tuple(prob.dist[ep, eq] for ep in (p.a, p.b) for eq in (q.a, q.b))

    @staticmethod
    def relink_ends(prob, old_p: EdgeNeurons, old_q: EdgeNeurons, ends, p: EdgeNeurons,
                    q: EdgeNeurons, x):
        """:meth:`link_ends` of ``(p, q)`` from ``ends``, those of ``(old_p, old_q)``, after a move
        toward ``x``: each end point of a moved neuron is an old one or ``x`` (:meth:`move`), so
        the values come from ``ends`` or from the row of ``x`` (contiguous); the same numbers."""
        row = prob.dist[x]          # D[x, v] and, dist being symmetric, D[u, x] = row[u]
        aa, ab, ba, bb = ends

        def one(u, v):
            kept = jnp.where(u == old_p.a, jnp.where(v == old_q.a, aa, ab),
                             jnp.where(v == old_q.a, ba, bb))
            return jnp.where(u == x, row[v], jnp.where(v == x, row[u], kept))
        return tuple(one(u, v) for u in (p.a, p.b) for v in (q.a, q.b))

    @staticmethod
    def between(prob, p: EdgeNeurons, q: EdgeNeurons, ends=None):
        ends = _Graph.link_ends(prob, p, q) if ends is None else ends
        off_p = (p.t * p.length, (1 - p.t) * p.length)
        off_q = (q.t * q.length, (1 - q.t) * q.length)
        best = jnp.full(p.t.shape, jnp.inf, p.t.dtype)
        for i, op in enumerate(off_p):
            for j, oq in enumerate(off_q):
                best = jnp.minimum(best, op + ends[2 * i + j] + oq)
        same = (p.a == q.a) & (p.b == q.b)
        flipped = (p.a == q.b) & (p.b == q.a)
        best = jnp.where(same, jnp.minimum(best, jnp.abs(p.t - q.t) * p.length), best)
        return jnp.where(flipped, jnp.minimum(best, jnp.abs(p.t - (1 - q.t)) * p.length), best)


_SPACES = {"euclidean": _Euclidean, "graph": _Graph}


def _table(values, dtype):
    return jnp.asarray(np.asarray(values, dtype))


def som_winners(key: jax.Array, prob: SOMProblem, *, m: int, params: SOMParams, mode: str) -> SOMOutput:
    """Run the SOM for one PRNG key; return each guard's winning neuron (flat ``ring * M_pad + slot``).

    ``m``, ``params`` and ``mode`` are static; ``M_pad`` is the neuron count per ring of the
    padded guard count. Guard ``prob.guards[i]`` (``i < n_guards``) gets ``out.winner[i]``;
    sorting guards by winner gives the routes (ring ``winner // M_pad``, in slot order).
    """
    space = _SPACES[mode]
    if prob.docks.shape[0] not in (1, m):
        raise ValueError(f"{prob.docks.shape[0]} docks for {m} rings")
    n_pad = prob.guards.shape[0]
    M_pad = params.neurons_per_ring(n_pad, m)
    n = prob.n_guards
    # the host's integer / float64 rules, as tables indexed by the traced sizes
    M = _table([params.neurons_per_ring(k, m) for k in range(n_pad + 1)], np.int32)[n]
    reach = _table([params.reach_slots(k) for k in range(M_pad + 1)], np.int32)[M]
    gain0 = _table([params.initial_gain(k) for k in range(n_pad + 1)], np.float32)[n]
    slots = jnp.arange(M_pad)
    rings = jnp.arange(m)
    padded_neuron = jnp.broadcast_to(slots >= M, (m, M_pad))
    docks = _ring_docks(prob, m)

    def present(i, carry):
        neurons, ends, length, inhibited, sequence, gain, order, ring_order, ring_rank = carry
        x = prob.guards[order[i]]
        weight = (length / jnp.maximum(jnp.mean(length), 1e-30)) ** params.weight_power
        score = jnp.where(inhibited, jnp.inf, weight[:, None] * space.dist_to(prob, neurons, x))
        # argmin by plain min-reductions (XLA's CPU argmin is ~5x slower): one pass over all
        # neurons gives each ring's minimum; ties go to the ring first in this epoch's random
        # order, then to the lower slot (searched in the winning ring's row only).
        ring_best = jnp.min(score, axis=1)
        best = jnp.min(ring_best)
        r = ring_order[jnp.min(jnp.where(ring_best == best, ring_rank, m))]
        j = jnp.min(jnp.where(score[r] == best, slots, M_pad))
        # the neighbourhood: ring distance delta <= reach on ring r, as a mask (no scatter)
        diff = jnp.abs(slots - j)
        delta = jnp.minimum(diff, M - diff)
        # only ring r moves: its row is gathered, moved and written back (the other rings are
        # not touched by the move's arithmetic)
        old, old_ends = jax.tree.map(lambda z: z[r], (neurons, ends))
        moving = (delta <= reach) & (slots < M)
        frac = jnp.where(moving, params.mu * jnp.exp(-(delta**2) / gain**2), 0.0)
        moved = space.move(prob, old, x, frac, space.toward(prob, old, x))
        ring = jax.tree.map(lambda new, o: jnp.where(moving, new, o), moved, old)
        ring_ends = space.relink_ends(prob, old, _shift(old), old_ends, ring, _shift(ring), x)
        # row r written back in place (a scatter under vmap: ~2x cheaper than a masked select
        # over every ring)
        neurons, ends = jax.tree.map(lambda z, row: z.at[r].set(row), (neurons, ends),
                                     (ring, ring_ends))
        dock = docks if docks.ndim == 0 else docks[r]
        length = jnp.where(rings == r, _ring_length(space, prob, ring, M, dock, ring_ends), length)
        win = r * M_pad + j
        sequence = jax.lax.dynamic_update_index_in_dim(sequence, win, i, 0)
        return (neurons, ends, length, inhibited.at[r, j].set(True), sequence, gain, order,
                ring_order, ring_rank)

    def epoch(s: _State) -> _State:
        key, k_guards, k_rings = jax.random.split(s.key, 3)
        words = jax.random.bits(k_guards, (n_pad,), jnp.uint32)
        words = jnp.where(jnp.arange(n_pad) < n, words, jnp.uint32(0xFFFFFFFF))
        order = jnp.argsort(words, stable=True)          # the real guards first
        ring_order = jax.random.permutation(k_rings, m)
        ring_rank = jnp.argsort(ring_order)
        ends = space.link_ends(prob, s.neurons, _shift(s.neurons))
        carry = (s.neurons, ends, s.ring_length, padded_neuron, s.sequence, s.gain, order,
                 ring_order, ring_rank)
        neurons, _, length, _, sequence, *_ = jax.lax.fori_loop(0, n, present, carry)
        winner = s.winner.at[order].set(sequence)
        won = jax.tree.map(lambda z: z.reshape(-1)[winner], neurons)
        gap = jnp.where(jnp.arange(n_pad) < n, space.dist_to(prob, won, prob.guards), 0.0)
        return _State(neurons, length, (1 - params.alpha) * s.gain, key, s.epoch + 1, winner,
                      sequence, jnp.max(gap) <= prob.stop_distance)

    k_init, key = jax.random.split(key)
    neurons = space.init(k_init, prob, m, M_pad, M, n, params.init_radius_fraction * prob.scale)
    length = _ring_length(space, prob, neurons, M, docks)
    zeros = jnp.zeros(n_pad, jnp.int32)
    state = _State(neurons, length, gain0, key, jnp.int32(0), zeros, zeros, jnp.bool_(False))
    state = jax.lax.while_loop(lambda s: (s.epoch < params.max_epochs) & ~s.converged, epoch, state)
    return SOMOutput(state.winner, state.epoch, state.converged)


class InitDraws(NamedTuple):
    """The random numbers of :func:`som_winners`'s starting rings for one key, for the CPU kernel
    (``kernels/som_numba.py``), which draws the epochs' orders itself."""

    theta0: jax.Array    # () float32: the Euclidean rings' first direction
    offset: jax.Array    # () int32: graph mode, one depot: the first target in angular order
    offsets: jax.Array   # (m,) int32: graph mode, one dock per ring: each ring's first target


def init_draws(key: jax.Array, n_guards, *, m: int) -> InitDraws:
    """The draws of :meth:`_Euclidean.init` / :meth:`_Graph.init` from ``k_init`` of ``key``
    (``n_guards`` may be traced: one compilation per ``m``)."""
    k_init, _ = jax.random.split(key)
    n = jnp.asarray(n_guards, jnp.int32)
    return InitDraws(jax.random.uniform(k_init, (), maxval=2 * jnp.pi),
                     jax.random.randint(k_init, (), 0, n),
                     jax.random.randint(k_init, (m, 1), 0, n)[:, 0])
