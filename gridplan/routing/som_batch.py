"""Run the SOM kernel for many seeds in one jitted, vmapped call and read the routes out.

``jax.jit`` is applied once here (the kernel knows nothing of it); a second call with new seeds
and the same shapes reuses the compiled code.

Example::

    >>> import numpy as np
    >>> xy = np.array([[0., 0.], [1, 0], [0, 1], [-1, 0], [0, -1]])
    >>> routes = som_routes(xy, None, depot=0, m=2, seeds=(0, 1))
    >>> len(routes), len(routes[0])          # seeds x robots
    (2, 2)
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from gridplan.kernels.som import SOMParams, make_problem, som_winners


def _batch(keys, prob, m, params, mode):
    return jax.vmap(lambda k: som_winners(k, prob, m=m, params=params, mode=mode))(keys)


som_batch = jax.jit(_batch, static_argnames=("m", "params", "mode"))
"""``som_batch(keys, prob, m=, params=, mode=)``: :func:`som_winners` vmapped over keys, jitted."""


def som_routes(xy, dist, *, depot: int, m: int, seeds, params: SOMParams = SOMParams(),
               mode: str | None = None) -> list[list[list[int]]]:
    """SOM routes for each seed: ``[seed][robot] -> point indices`` (depot excluded).

    ``dist=None`` runs the Euclidean SOM on ``xy``; with a matrix, ``mode`` defaults to
    ``"graph"`` (neurons on shortest paths).
    """
    mode = mode or ("euclidean" if dist is None else "graph")
    prob = make_problem(xy, dist, depot=depot, stop_distance=params.stop_distance,
                        stop_fraction=params.stop_fraction)
    keys = jax.vmap(jax.random.key)(jnp.asarray(seeds, jnp.uint32))
    out = som_batch(keys, prob, m=m, params=params, mode=mode)
    winner = np.asarray(out.winner)
    guards = np.asarray(prob.guards)
    M = params.neurons_per_ring(len(guards), m)
    routes = []
    for w in winner:
        order = np.argsort(w, kind="stable")
        ring = w[order] // M
        routes.append([guards[order[ring == r]].tolist() for r in range(m)])
    return routes
