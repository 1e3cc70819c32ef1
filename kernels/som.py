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

Example (Euclidean, 4 guards around a depot at the origin, 2 robots)::

    >>> import jax, jax.numpy as jnp
    >>> xy = jnp.array([[0., 0.], [1, 0], [0, 1], [-1, 0], [0, -1]])
    >>> prob = make_problem(xy, None, depot=0)
    >>> out = som_winners(jax.random.key(0), prob, m=2, params=SOMParams(), mode="euclidean")
    >>> out.winner.shape    # one flat neuron index (ring * M + slot) per guard
    (4,)
"""
from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

MODES = ("euclidean", "graph")


@dataclasses.dataclass(frozen=True)
class SOMParams:
    """The SOM's hyperparameters; defaults are the paper's (Somhom et al.) values.

    ``gain0=None`` means Somhom's ``12.41 n + 0.06`` (``n`` guards). ``stop_distance=None``
    means ``stop_fraction`` times the largest depot-to-point distance; otherwise it is in the
    units of the distances. ``init_radius_fraction`` sizes the starting loops the same way.
    """

    mu: float = 0.6
    alpha: float = 0.1
    gain0: float | None = None
    neighbourhood_fraction: float = 0.2
    weight_power: float = 4.0
    neurons_per_guard: float = 2.0
    max_epochs: int = 300
    stop_distance: float | None = None
    stop_fraction: float = 1e-3
    init_radius_fraction: float = 0.05

    def neurons_per_ring(self, n_guards: int, m: int) -> int:
        """``M = ceil(neurons_per_guard * n / m)``, at least 1."""
        return max(1, math.ceil(self.neurons_per_guard * n_guards / m))

    def initial_gain(self, n_guards: int) -> float:
        return 12.41 * n_guards + 0.06 if self.gain0 is None else float(self.gain0)


class SOMProblem(NamedTuple):
    """Arrays of one instance (all points, depot included, indexed 0..N-1)."""

    xy: jax.Array        # (N, 2) coordinates: the Euclidean space; start directions in graph mode
    dist: jax.Array      # (N, N) shortest-path lengths (graph mode; Euclidean in euclidean mode)
    guards: jax.Array    # (n,) int32 point indices of the guards (every point but the depot)
    depot: jax.Array     # () int32
    scale: jax.Array     # () largest depot-to-point distance
    stop_distance: jax.Array  # () termination distance


class EdgeNeurons(NamedTuple):
    """Graph-mode neurons: a fraction ``t`` along the shortest path ``a -> b`` of length ``length``."""

    a: jax.Array
    b: jax.Array
    t: jax.Array
    length: jax.Array


class SOMOutput(NamedTuple):
    winner: jax.Array     # (n,) flat neuron index ring * M + slot of each guard's last winner
    epochs: jax.Array     # () epochs run
    converged: jax.Array  # () bool: stopped by the distance rule, not by max_epochs


class _State(NamedTuple):
    neurons: PointNeurons | EdgeNeurons   # fields (m, M)
    ring_length: jax.Array             # (m,)
    gain: jax.Array                    # ()
    key: jax.Array
    epoch: jax.Array                   # ()
    winner: jax.Array                  # (n,)
    converged: jax.Array               # () bool


def make_problem(xy, dist, *, depot: int, stop_distance=None, stop_fraction: float = 1e-3) -> SOMProblem:
    """Pack validated host arrays into a :class:`SOMProblem` (float32). ``dist=None``: Euclidean."""
    xy = jnp.asarray(xy, jnp.float32)
    if dist is None:
        dist = jnp.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    dist = jnp.asarray(dist, jnp.float32)
    n_points = xy.shape[0]
    guards = jnp.array([i for i in range(n_points) if i != depot], jnp.int32)
    scale = jnp.maximum(jnp.max(dist[depot]), 1e-12)
    stop = stop_fraction * scale if stop_distance is None else jnp.float32(stop_distance)
    return SOMProblem(xy, dist, guards, jnp.int32(depot), scale, jnp.asarray(stop, jnp.float32))


# --- the Euclidean space: neurons are points, one array per coordinate (fast under vmap) ------
class PointNeurons(NamedTuple):
    """Euclidean-mode neurons: coordinates ``x`` and ``y`` (separate arrays, not ``(..., 2)``)."""

    x: jax.Array
    y: jax.Array


class _Euclidean:
    @staticmethod
    def init(key, prob: SOMProblem, m: int, M: int, radius):
        theta0 = jax.random.uniform(key, (), maxval=2 * jnp.pi)
        theta = theta0 + 2 * jnp.pi * jnp.arange(m) / m                      # (m,) ring directions
        cx = prob.xy[prob.depot, 0] + radius * jnp.cos(theta)
        cy = prob.xy[prob.depot, 1] + radius * jnp.sin(theta)
        phi = theta[:, None] + jnp.pi + 2 * jnp.pi * (jnp.arange(M) + 1) / (M + 1)  # (m, M)
        return PointNeurons(cx[:, None] + radius * jnp.cos(phi), cy[:, None] + radius * jnp.sin(phi))

    @staticmethod
    def dist_to(prob, nr, x):
        return jnp.sqrt((nr.x - prob.xy[x, 0]) ** 2 + (nr.y - prob.xy[x, 1]) ** 2)

    @staticmethod
    def move(prob, nr, x, frac):
        return PointNeurons(nr.x + frac * (prob.xy[x, 0] - nr.x), nr.y + frac * (prob.xy[x, 1] - nr.y))

    @staticmethod
    def ring_length(prob, ring):
        """Length depot -> ring[..., 0] -> ... -> ring[..., -1] -> depot, over the last axis."""
        inner = jnp.sqrt(jnp.diff(ring.x, axis=-1) ** 2 + jnp.diff(ring.y, axis=-1) ** 2).sum(-1)
        ends = _Euclidean.dist_to(prob, jax.tree.map(lambda z: z[..., jnp.array([0, -1])], ring),
                                  prob.depot)
        return inner + ends.sum(-1)


# --- the graph space: neurons on shortest paths between points ----------------------------------
def _safe(x):
    return jnp.where(x > 0, x, 1.0)


class _Graph:
    @staticmethod
    def init(key, prob: SOMProblem, m: int, M: int, radius):
        n = prob.guards.shape[0]
        rel = prob.xy[prob.guards] - prob.xy[prob.depot]
        by_angle = prob.guards[jnp.argsort(jnp.arctan2(rel[:, 1], rel[:, 0]))]
        offset = jax.random.randint(key, (), 0, n)
        q = jnp.arange(m * M)
        target = by_angle[(q * n // (m * M) + offset) % n].reshape(m, M)
        length = prob.dist[prob.depot, target]
        t = jnp.where(length > 0, jnp.minimum(radius / _safe(length), 0.5), 0.0)
        a = jnp.full((m, M), prob.depot, jnp.int32)
        return EdgeNeurons(a, target.astype(jnp.int32), t, length)

    @staticmethod
    def _via(prob, nr, x):
        da = nr.t * nr.length + prob.dist[nr.a, x]
        db = (1 - nr.t) * nr.length + prob.dist[nr.b, x]
        return da, db

    @staticmethod
    def dist_to(prob, nr, x):
        da, db = _Graph._via(prob, nr, x)
        return jnp.minimum(da, db)

    @staticmethod
    def move(prob, nr, x, frac):
        da, db = _Graph._via(prob, nr, x)
        via_a = da <= db
        step = frac * jnp.minimum(da, db)
        off = jnp.where(via_a, nr.t * nr.length, (1 - nr.t) * nr.length)   # neuron -> end point
        end = jnp.where(via_a, nr.a, nr.b)
        stay = step <= off
        t_same = nr.t + jnp.where(via_a, -step, step) / _safe(nr.length)
        d_end = prob.dist[end, x]
        t_next = jnp.clip((step - off) / _safe(d_end), 0.0, 1.0)
        return EdgeNeurons(
            a=jnp.where(stay, nr.a, end),
            b=jnp.where(stay, nr.b, x).astype(nr.b.dtype),
            t=jnp.where(stay, jnp.clip(t_same, 0.0, 1.0), t_next),
            length=jnp.where(stay, nr.length, d_end),
        )

    @staticmethod
    def _between(prob, p: EdgeNeurons, q: EdgeNeurons):
        ends_p = ((p.a, p.t * p.length), (p.b, (1 - p.t) * p.length))
        ends_q = ((q.a, q.t * q.length), (q.b, (1 - q.t) * q.length))
        best = jnp.full(p.t.shape, jnp.inf, p.t.dtype)
        for ep, op in ends_p:
            for eq, oq in ends_q:
                best = jnp.minimum(best, op + prob.dist[ep, eq] + oq)
        same = (p.a == q.a) & (p.b == q.b)
        flipped = (p.a == q.b) & (p.b == q.a)
        best = jnp.where(same, jnp.minimum(best, jnp.abs(p.t - q.t) * p.length), best)
        return jnp.where(flipped, jnp.minimum(best, jnp.abs(p.t - (1 - q.t)) * p.length), best)

    @staticmethod
    def ring_length(prob, ring: EdgeNeurons):
        """Length depot -> ring[..., 0] -> ... -> ring[..., -1] -> depot, over the last axis."""
        inner = _Graph._between(prob, jax.tree.map(lambda z: z[..., :-1], ring),
                                jax.tree.map(lambda z: z[..., 1:], ring))
        ends = jax.tree.map(lambda z: z[..., jnp.array([0, -1])], ring)
        return inner.sum(-1) + _Graph.dist_to(prob, ends, prob.depot).sum(-1)


_SPACES = {"euclidean": _Euclidean, "graph": _Graph}


def _flat(neurons):
    return jax.tree.map(lambda z: z.reshape(-1), neurons)


def som_winners(key: jax.Array, prob: SOMProblem, *, m: int, params: SOMParams, mode: str) -> SOMOutput:
    """Run the SOM for one PRNG key; return each guard's winning neuron (flat ``ring * M + slot``).

    ``m``, ``params`` and ``mode`` are static. Guard ``prob.guards[i]`` gets ``out.winner[i]``;
    sorting guards by winner gives the routes (ring ``winner // M``, in slot order).
    """
    space = _SPACES[mode]
    n = prob.guards.shape[0]
    M = params.neurons_per_ring(n, m)
    slots = jnp.arange(M)

    flat_index = jnp.arange(m * M).reshape(m, M)
    reach_slots = min(math.ceil(params.neighbourhood_fraction * M) - 1, (M - 1) // 2)
    offsets = jnp.arange(-reach_slots, reach_slots + 1)      # the slots with delta < 0.2 M

    def present(carry, x_pos):
        neurons, length, inhibited, winner, gain, ring_order, ring_rank = carry
        x = prob.guards[x_pos]
        weight = (length / jnp.maximum(jnp.mean(length), 1e-30)) ** params.weight_power
        score = jnp.where(inhibited, jnp.inf, weight[:, None] * space.dist_to(prob, neurons, x))
        # argmin by two plain min-reductions (XLA's CPU argmin is ~5x slower); ties go to the
        # ring first in this epoch's random order, then to the lower slot.
        tied = score == jnp.min(score)
        code = jnp.min(jnp.where(tied, ring_rank[:, None] * M + slots, m * M))
        r, j = ring_order[code // M], code % M
        window = (j + offsets) % M                           # only these neurons move
        frac = params.mu * jnp.exp(-(offsets**2) / gain**2)
        moved = space.move(prob, jax.tree.map(lambda z: z[r, window], neurons), x, frac)
        neurons = jax.tree.map(lambda z, w: z.at[r, window].set(w), neurons, moved)
        length = length.at[r].set(space.ring_length(prob, jax.tree.map(lambda z: z[r], neurons)))
        carry = (neurons, length, inhibited | (flat_index == r * M + j),
                 winner.at[x_pos].set(r * M + j), gain, ring_order, ring_rank)
        return carry, None

    def epoch(s: _State) -> _State:
        key, k_guards, k_rings = jax.random.split(s.key, 3)
        order = jax.random.permutation(k_guards, n)
        ring_order = jax.random.permutation(k_rings, m)
        ring_rank = jnp.argsort(ring_order)
        inhibited = jnp.zeros((m, M), bool)
        carry = (s.neurons, s.ring_length, inhibited, s.winner, s.gain, ring_order, ring_rank)
        (neurons, length, _, winner, *_), _ = jax.lax.scan(present, carry, order)
        won = jax.tree.map(lambda z: z[winner], _flat(neurons))
        gap = space.dist_to(prob, won, prob.guards)
        return _State(neurons, length, (1 - params.alpha) * s.gain, key, s.epoch + 1, winner,
                      jnp.max(gap) <= prob.stop_distance)

    k_init, key = jax.random.split(key)
    neurons = space.init(k_init, prob, m, M, params.init_radius_fraction * prob.scale)
    length = space.ring_length(prob, neurons)
    state = _State(neurons, length, jnp.float32(params.initial_gain(n)), key, jnp.int32(0),
                   jnp.zeros(n, jnp.int32), jnp.bool_(False))
    state = jax.lax.while_loop(lambda s: (s.epoch < params.max_epochs) & ~s.converged, epoch, state)
    return SOMOutput(state.winner, state.epoch, state.converged)
