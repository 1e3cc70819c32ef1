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


@pytest.mark.parametrize("mode", ["euclidean", "graph"])
def test_block_bounded_winner_is_the_full_scans(mode):
    """``_winner`` scans only the blocks whose bound is not above the best score: it finds the
    full scan's winner (lowest score, ties to the lowest ring rank, then the lowest slot) on
    random states with inhibited neurons and exact ties across rings and blocks."""
    rng = np.random.default_rng(5)
    m, M, N = 3, 50, 40                       # 4 blocks a ring, the last one partial
    xy = (rng.random((N, 2)) * 10).astype(np.float32)
    euclid = np.linalg.norm(xy[:, None].astype(float) - xy[None], axis=-1)
    detour = rng.random((N, N))
    dist = (euclid * (1 + 0.5 * (detour + detour.T))).astype(np.float32)   # >= Euclidean
    prob = host_problem(xy.astype(float), dist.astype(float), depot=0)
    c_lb, slack = som_numba.bound_terms(prob, mode)
    graph = mode == "graph"
    ia, ib = rng.integers(0, N, (m, M)).astype(np.int32), rng.integers(0, N, (m, M)).astype(np.int32)
    fx, fy = rng.random((m, M)).astype(np.float32), rng.random((m, M)).astype(np.float32) * 10
    if graph:
        fy = prob.dist[ia, ib]
        fx[0, 3:8] = 1                        # at their end points ib: distance 0 from there
    fx[1, 30:35], fy[1, 30:35], ia[1, 30:35], ib[1, 30:35] = fx[0, 3:8], fy[0, 3:8], ia[0, 3:8], ib[0, 3:8]
    fx[0, 40:45], fy[0, 40:45], ia[0, 40:45], ib[0, 40:45] = fx[0, 3:8], fy[0, 3:8], ia[0, 3:8], ib[0, 3:8]
    gx, gy = (np.zeros((m, M), np.float32), np.zeros((m, M), np.float32)) if graph else (fx, fy)
    nblk = -(-M // som_numba._BLOCK)
    box = [np.zeros((m, nblk), np.float32) for _ in range(4)]
    for r in range(m):
        if graph:
            som_numba._proxies(prob.xy, ia, ib, fx, r, 0, M, gx, gy)
        som_numba._rebox(gx, gy, r, 0, M, *box)
    score = np.zeros((m, M), np.float32)
    lb = np.zeros(m * nblk, np.int32)
    tied = 0
    for trial in range(60):
        x = int(rng.integers(0, N))
        px, py = prob.xy[x]
        if trial % 3 == 0:                    # a copied neuron's place: a tie at score 0
            s = 3 + trial % 5
            x = int(ib[0, s])
            px, py = (prob.xy[x, 0], prob.xy[x, 1]) if graph else (fx[0, s], fy[0, s])
        penalty = np.where(rng.random((m, M)) < 0.3, np.float32(np.inf), np.float32(0))
        weight = rng.choice([0.5, 1, 2], m).astype(np.float32) if trial % 4 == 1 else np.ones(m, np.float32)
        rank_of = rng.permutation(m).astype(np.int64)
        r, j = som_numba._winner(graph, px, py, prob.dist, x, fx, fy, ia, ib, penalty, weight,
                                 score, score.view(np.int32), rank_of, c_lb, slack, *box, lb,
                                 lb.view(np.float32))
        full = np.zeros((m, M), np.float32)      # every neuron's score by the kernel's arithmetic
        for q in range(m):
            if graph:
                som_numba._graph_block(prob.dist, x, ia, ib, fx, fy, penalty, weight[q], q, 0, M,
                                       full, full.view(np.int32))
            else:
                som_numba._point_block(px, py, fx, fy, penalty, weight[q], q, 0, M, full,
                                       full.view(np.int32))
        ties = np.argwhere(full == full.min())
        tied += len(ties) > 1
        assert (r, j) == min(((int(a), int(b)) for a, b in ties), key=lambda t: (rank_of[t[0]], t[1]))
    assert tied >= 10
