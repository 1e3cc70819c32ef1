"""The numba SOM (kernels/som_numba.py) against the JAX kernel, the reference: JAX's random
numbers drawn in numba, the same routes seed for seed, both modes, one depot and docks."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gridplan.kernels import som_numba
from gridplan.kernels.som import SOMParams, host_problem
from gridplan.routing.som_batch import som_backend, som_numba_parallel, som_routes


def _key_data(key):
    return [np.uint64(v) for v in np.asarray(jax.random.key_data(key))]


@pytest.mark.parametrize("seed", [0, 7, 123456789])
def test_threefry_split_bits_permutation_equal_jax(seed):
    """``_split``, ``_bits`` and ``_permutation`` give ``jax.random``'s keys, words and orders."""
    key = jax.random.key(seed)
    k0, k1 = _key_data(key)
    for i, sub in enumerate(jax.random.split(key, 3)):
        assert [int(v) for v in som_numba._split(k0, k1, i)] == np.asarray(jax.random.key_data(sub)).tolist()
    words = np.zeros(37, np.uint32)
    som_numba._bits(k0, k1, words)
    np.testing.assert_array_equal(words, jax.random.bits(key, (37,), jnp.uint32))
    for m in (1, 2, 3, 5, 8):
        order = np.zeros(m, np.int64)
        som_numba._permutation(k0, k1, np.zeros(m, np.uint32), order)
        np.testing.assert_array_equal(order, jax.random.permutation(key, m))


def _instance(n, seed):
    """Points and distances rounded to float32 (what both kernels see)."""
    xy = np.random.default_rng(seed).random((n, 2)) * 10
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    return xy.astype(np.float32).astype(float), d.astype(np.float32).astype(float)


def _longest(routes, d, docks):
    """Longest closed route, route ``r`` at ``docks[r]`` (or the one depot)."""
    closed = [np.r_[docks[r % len(docks)], route, docks[r % len(docks)]] for r, route in enumerate(routes)]
    return max(d[c[:-1], c[1:]].sum() for c in closed)


@pytest.mark.parametrize("depot", [0, [0, 1, 2]], ids=["depot", "docks"])
@pytest.mark.parametrize("mode", ["euclidean", "graph"])
def test_numba_routes_equal_jax_routes(mode, depot):
    """Whole runs (the default parameters, to convergence), 16 seeds: the numba kernel's routes
    are the JAX kernel's seed for seed (a float near-tie may part a seed: at most 4 allowed), and
    the longest routes have the same mean within 1 %."""
    xy, d = _instance(45, seed=3)
    dist = None if mode == "euclidean" else d
    seeds = range(16)
    jax_routes = som_routes(xy, dist, depot=depot, m=3, seeds=seeds, backend="jax")
    numba_routes = som_routes(xy, dist, depot=depot, m=3, seeds=seeds, backend="numba")
    same = sum(a == b for a, b in zip(jax_routes, numba_routes))
    assert same >= 12         # measured here: 16, 16, 14, 16 of 16
    docks = np.atleast_1d(depot)
    for routes in numba_routes:
        assert sorted(g for r in routes for g in r) == [i for i in range(45) if i not in docks]
    mean = lambda rs: np.mean([_longest(r, d, docks) for r in rs])
    assert mean(numba_routes) == pytest.approx(mean(jax_routes), rel=0.01)


def test_seed_slices_on_threads_equal_one_slice():
    """Seeds split over two threads give the one-slice results; a seed's run does not depend
    on its batch."""
    xy, d = _instance(30, seed=4)
    prob = host_problem(xy, d, depot=0)
    keys = jax.vmap(jax.random.key)(jnp.arange(5, dtype=jnp.uint32))
    one = som_numba_parallel(keys, prob, m=2, params=SOMParams(), mode="graph", workers=1)
    two = som_numba_parallel(keys, prob, m=2, params=SOMParams(), mode="graph", workers=2)
    alone = som_numba_parallel(keys[3:4], prob, m=2, params=SOMParams(), mode="graph", workers=1)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(alone[0][0], one[0][3])
    assert bool(one[2].all()) and int(one[1].max()) < SOMParams().max_epochs


def test_cpu_runs_numba_and_bad_backend_is_refused():
    """On the CPU backend the numba kernel is the default; an unknown backend is refused."""
    assert som_backend() == ("numba" if jax.default_backend() == "cpu" else "jax")
    with pytest.raises(ValueError, match="backend"):
        som_routes(np.random.default_rng(0).random((6, 2)), None, depot=0, m=2, seeds=[0],
                   backend="torch")
