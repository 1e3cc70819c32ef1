"""Run the SOM kernel for many seeds in one jitted, vmapped call and read the routes out.

On the CPU the numba kernel (``kernels/som_numba.py``, the same runs) takes the seeds instead
(:func:`som_backend`); the rest of this docstring is the JAX path's.

``jax.jit`` is applied once here (the kernel knows nothing of it); a second call with new seeds
and the same shapes reuses the compiled code. Problems are padded to a few bucket sizes
(:func:`bucket_size`), so that guard counts of one bucket share one compilation; the padded
guards and neurons are masked in the kernel and never appear in a route. Many seeds are split
into one slice per CPU core, run at once from threads (:func:`som_batch_parallel`).

Example::

    >>> import numpy as np
    >>> xy = np.array([[0., 0.], [1, 0], [0, 1], [-1, 0], [0, -1]])
    >>> routes = som_routes(xy, None, depot=0, m=2, seeds=(0, 1))
    >>> len(routes), len(routes[0])          # seeds x robots
    (2, 2)
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import jax
import jax.numpy as jnp
import numpy as np

from gridplan.kernels import som_numba
from gridplan.kernels.som import SOMParams, host_problem, init_draws, make_problem, som_winners

BUCKET_STEP_MIN = 32


def bucket_size(n_guards: int) -> int:
    """The padded guard count of ``n_guards``: a multiple of ``max(32, 2**(floor(log2 n) - 3))``,
    so at most 8 buckets per doubling and at most 12.5 % padding above 256 guards."""
    n = max(int(n_guards), 1)
    step = max(BUCKET_STEP_MIN, 1 << max(n.bit_length() - 4, 0))
    return -(-n // step) * step


def _batch(keys, prob, m, params, mode):
    return jax.vmap(lambda k: som_winners(k, prob, m=m, params=params, mode=mode))(keys)


som_batch = jax.jit(_batch, static_argnames=("m", "params", "mode"))
"""``som_batch(keys, prob, m=, params=, mode=)``: :func:`som_winners` vmapped over keys, jitted."""


def cpu_workers() -> int:
    """The CPU cores this process may use (threads of the seed-parallel stages)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def som_batch_parallel(keys, prob, *, m: int, params: SOMParams, mode: str,
                       workers: int | None = None):
    """:func:`som_batch` on ``workers`` equal slices of ``keys`` run at once (one thread each).

    XLA-CPU runs one batched SOM on one core; the seeds are independent, so slices on all
    cores give the same winners. ``workers=None``: the CPU cores on the CPU backend, one
    slice on a GPU. The last slice is filled up with copies of the last key
    (results dropped), so every slice has one shape: one compilation per seed count.
    """
    S = keys.shape[0]
    if workers is None:     # an accelerator takes the whole batch at once
        workers = cpu_workers() if jax.default_backend() == "cpu" else 1
    workers = min(workers, S)
    if workers == 1:
        return som_batch(keys, prob, m=m, params=params, mode=mode)
    size = -(-S // workers)
    keys = jnp.concatenate([keys, jnp.repeat(keys[-1:], size * workers - S, axis=0)])
    # each thread waits for its own slice: left to JAX's asynchronous dispatch, the two
    # executions often took twice the CPU for the same work (64 seeds x 1000 points: 8-9 s
    # wall, 15-16 s CPU, against 4 s and 8 s)
    run = lambda k: jax.block_until_ready(som_batch(k, prob, m=m, params=params, mode=mode))
    with ThreadPoolExecutor(workers) as pool:
        outs = list(pool.map(run, [keys[w * size:(w + 1) * size] for w in range(workers)]))
    return jax.tree.map(lambda *z: jnp.concatenate(z)[:S], *outs)


_init_draws = jax.jit(lambda keys, n, m: jax.vmap(lambda k: init_draws(k, n, m=m))(keys),
                      static_argnames="m")


def som_backend() -> str:
    """The SOM kernel :func:`som_routes` runs by default: ``"jax"`` (``kernels/som.py``) when JAX
    has an accelerator, ``"numba"`` (``kernels/som_numba.py``, the same runs) on the CPU."""
    return "jax" if jax.default_backend() != "cpu" else "numba"


def som_numba_parallel(keys, prob, *, m: int, params: SOMParams, mode: str,
                       workers: int | None = None):
    """``kernels/som_numba.py`` for each key, one slice of keys per CPU core (threads; the
    kernel releases the GIL); ``prob`` unpadded (:func:`host_problem`). Returns ``winner (S, n)``
    (flat ``ring * M + slot``), ``epochs (S,)``, ``converged (S,)``."""
    draws = [np.asarray(a) for a in _init_draws(keys, int(prob.n_guards), m=m)]
    key_data = np.asarray(jax.random.key_data(keys), np.uint32)
    S = len(key_data)
    workers = min(workers or cpu_workers(), S)
    size = -(-S // workers)
    run = lambda sl: som_numba.som_seeds(prob, key_data[sl], [a[sl] for a in draws], m=m,
                                         mode=mode, params=params)
    with ThreadPoolExecutor(workers) as pool:
        outs = list(pool.map(run, [slice(i, i + size) for i in range(0, S, size)]))
    return tuple(np.concatenate(z) for z in zip(*outs))


def som_routes(xy, dist, *, depot, m: int, seeds, params: SOMParams = SOMParams(),
               mode: str | None = None, pad: bool = True,
               backend: str | None = None) -> list[list[list[int]]]:
    """SOM routes for each seed: ``[seed][robot] -> point indices`` (docks excluded).

    ``dist=None`` runs the Euclidean SOM on ``xy``; with a matrix, ``mode`` defaults to
    ``"graph"`` (neurons on shortest paths). ``depot``: one point, or one dock per robot
    (ring ``r`` closed at ``depot[r]``). ``pad``: pad to :func:`bucket_size` guards (JAX only).
    ``backend``: ``"jax"`` or ``"numba"``; ``None``: :func:`som_backend`.
    """
    mode = mode or ("euclidean" if dist is None else "graph")
    backend = backend or som_backend()
    n = len(xy) - len(set(np.atleast_1d(depot).tolist()))
    keys = jax.vmap(jax.random.key)(jnp.asarray(seeds, jnp.uint32))
    problem = dict(depot=depot, stop_distance=params.stop_distance, stop_fraction=params.stop_fraction)
    if backend == "numba":
        prob = host_problem(xy, dist, **problem)
        winner = som_numba_parallel(keys, prob, m=m, params=params, mode=mode)[0]
    elif backend == "jax":
        prob = make_problem(xy, dist, **problem, pad_to=bucket_size(n) if pad else None)
        winner = np.asarray(som_batch_parallel(keys, prob, m=m, params=params, mode=mode).winner)
    else:
        raise ValueError(f"backend={backend!r}: 'jax' or 'numba'")
    winner = winner[:, :n]
    guards = np.asarray(prob.guards)[:n]
    M_pad = params.neurons_per_ring(len(prob.guards), m)
    routes = []
    for w in winner:
        order = np.argsort(w, kind="stable")
        ring = w[order] // M_pad
        routes.append([guards[order[ring == r]].tolist() for r in range(m)])
    return routes
