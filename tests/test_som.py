"""The JAX SOM kernel: equal to the NumPy reference, vmap == single runs, no recompilation."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gridplan.kernels.som import EdgeNeurons, SOMParams, _Graph, make_problem, som_winners
from gridplan.routing.som_batch import bucket_size, som_batch, som_batch_parallel, som_routes
from som_reference import som_reference

SHORT = SOMParams(max_epochs=12)   # few epochs: float32 and float64 runs have no near-ties yet
som_one = jax.jit(som_winners, static_argnames=("m", "params", "mode"))


def _instance(n=9, seed=1):
    """Points and distances rounded to float32 (what the kernel sees), as float64."""
    xy = np.random.default_rng(seed).random((n, 2)) * 10
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    return xy.astype(np.float32).astype(float), d.astype(np.float32).astype(float)


@pytest.mark.parametrize("gain0", [SHORT.gain0, None], ids=["default_gain", "somhom_gain"])
@pytest.mark.parametrize("mode", ["euclidean", "graph"])
def test_som_matches_numpy_reference(mode, gain0):
    """Same key -> same winners and epoch count as the loop-by-loop float64 reference, with the
    default initial gain and with Somhom's ``12.41 n + 0.06``.

    Both get the same float32-representable inputs (with raw float64 inputs, near-ties that
    the input rounding breaks differently do occur in graph mode)."""
    xy, d = _instance()
    dist = None if mode == "euclidean" else d
    params = dataclasses.replace(SHORT, gain0=gain0)
    for seed in range(3):
        ref_winner, ref_epochs = som_reference(jax.random.key(seed), xy, dist, 0, 2, params, mode)
        out = som_one(jax.random.key(seed), make_problem(xy, dist, depot=0), m=2,
                      params=params, mode=mode)
        assert np.asarray(out.winner).tolist() == [int(w) for w in ref_winner]
        assert int(out.epochs) == ref_epochs


@pytest.mark.parametrize("mode", ["euclidean", "graph"])
def test_som_vmap_equals_single_seed(mode):
    """A batch of seeds gives each seed's single-run result."""
    xy, d = _instance()
    prob = make_problem(xy, None if mode == "euclidean" else d, depot=0)
    keys = jax.vmap(jax.random.key)(jnp.arange(4, dtype=jnp.uint32))
    batch = som_batch(keys, prob, m=2, params=SHORT, mode=mode)
    for s in range(4):
        one = som_one(jax.random.key(s), prob, m=2, params=SHORT, mode=mode)
        np.testing.assert_array_equal(batch.winner[s], one.winner)
        assert batch.epochs[s] == one.epochs


def test_parallel_slices_equal_one_batch():
    """Seeds split over threads (5 seeds, 2 slices of 3, the last padded) give the batch's results."""
    xy, d = _instance()
    prob = make_problem(xy, d, depot=0)
    keys = jax.vmap(jax.random.key)(jnp.arange(5, dtype=jnp.uint32))
    batch = som_batch(keys, prob, m=2, params=SHORT, mode="graph")
    split = som_batch_parallel(keys, prob, m=2, params=SHORT, mode="graph", workers=2)
    for field in ("winner", "epochs", "converged"):
        np.testing.assert_array_equal(getattr(split, field), getattr(batch, field))


def test_som_second_call_does_not_recompile():
    """New seeds with the same shapes reuse the compiled SOM."""
    xy, _ = _instance(20, seed=4)
    som_routes(xy, None, depot=0, m=3, seeds=[0, 1, 2, 3], backend="jax")
    compiled = som_batch._cache_size()
    som_routes(xy + 1.0, None, depot=0, m=3, seeds=[7, 8, 9, 10], backend="jax")
    assert som_batch._cache_size() == compiled


def test_som_converges_and_assigns_distinct_neurons():
    """On a small instance the distance rule stops the run; each guard has its own neuron
    (padded to its bucket, as ``som_routes`` runs it)."""
    xy, _ = _instance(20, seed=5)
    out = som_batch(jax.vmap(jax.random.key)(jnp.arange(4, dtype=jnp.uint32)),
                    make_problem(xy, None, depot=0, pad_to=bucket_size(19)), m=3,
                    params=SOMParams(), mode="euclidean")
    assert bool(out.converged.all()) and int(out.epochs.max()) < SOMParams().max_epochs
    assert all(len(set(w[:19])) == 19 for w in np.asarray(out.winner).tolist())


def test_graph_move_walks_along_the_path():
    """A graph-mode neuron moved by fraction f toward x is (1 - f) of its distance from x."""
    rng = np.random.default_rng(6)
    xy, d = _instance(8, seed=6)
    prob = make_problem(xy, d, depot=0)
    shape = (50,)
    a = jnp.asarray(rng.integers(0, 8, shape), jnp.int32)
    b = jnp.asarray(rng.integers(0, 8, shape), jnp.int32)
    nr = EdgeNeurons(a, b, jnp.asarray(rng.random(shape), jnp.float32), prob.dist[a, b])
    frac = jnp.asarray(rng.random(shape), jnp.float32)
    for x in range(8):
        before = _Graph.dist_to(prob, nr, x)
        after = _Graph.dist_to(prob, _Graph.move(prob, nr, x, frac, _Graph.toward(prob, nr, x)), x)
        np.testing.assert_allclose(after, (1 - frac) * before, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("mode", ["euclidean", "graph"])
def test_padded_problem_gives_the_unpadded_winners(mode):
    """Padding guards and neurons (masked) to the bucket size changes no seed's winners or
    epochs (the unpadded run is the one of the vmap test: same shapes, one compilation)."""
    xy, d = _instance()
    dist = None if mode == "euclidean" else d
    keys = jax.vmap(jax.random.key)(jnp.arange(4, dtype=jnp.uint32))
    plain = som_batch(keys, make_problem(xy, dist, depot=0), m=2, params=SHORT, mode=mode)
    pad_to = bucket_size(8)
    out = som_batch(keys, make_problem(xy, dist, depot=0, pad_to=pad_to), m=2, params=SHORT,
                    mode=mode)
    M, M_pad = SHORT.neurons_per_ring(8, 2), SHORT.neurons_per_ring(pad_to, 2)
    w = np.asarray(out.winner)[:, :8]           # flat ring * M_pad + slot -> ring * M + slot
    np.testing.assert_array_equal(w // M_pad * M + w % M_pad, plain.winner)
    np.testing.assert_array_equal(out.epochs, plain.epochs)


def test_guard_counts_of_one_bucket_share_one_compilation():
    """Two guard counts in the same bucket compile once and give valid routes."""
    assert bucket_size(20) == bucket_size(27) == 32
    rng = np.random.default_rng(8)
    som_routes(rng.random((21, 2)), None, depot=0, m=3, seeds=[0, 1, 2, 3], backend="jax")
    compiled = som_batch._cache_size()
    routes = som_routes(rng.random((28, 2)), None, depot=0, m=3, seeds=[4, 5, 6, 7], backend="jax")
    assert som_batch._cache_size() == compiled
    for seed_routes in routes:
        assert sorted(g for r in seed_routes for g in r) == list(range(1, 28))


def test_initial_gain_default_and_somhom_rule():
    """``gain0`` defaults to 10; ``gain0=None`` keeps Somhom's ``12.41 n + 0.06``."""
    assert SOMParams().initial_gain(100) == 10.0
    assert SOMParams(gain0=None).initial_gain(100) == pytest.approx(1241.06)
