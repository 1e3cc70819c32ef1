"""Packed coverage bitsets against plain boolean arrays."""
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings, strategies as st

from gridplan.kernels.bitset import gains, pack_batch, popcount_per_element, subtract, union, unpack_batch


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), words=st.integers(1, 3))
def test_bitset_ops_match_boolean_arrays(seed, words):
    """Pack/unpack round-trips; OR, AND-NOT and popcounts equal their boolean versions."""
    rng = np.random.default_rng(seed)
    a = rng.random((32 * words, 5, 7)) > 0.5
    b = rng.random((32 * words, 5, 7)) > 0.3
    pa, pb = pack_batch(jnp.asarray(a)), pack_batch(jnp.asarray(b))
    assert (np.asarray(unpack_batch(pa)) == a).all()
    assert (np.asarray(unpack_batch(union(pa, pb))) == (a | b)).all()
    assert (np.asarray(unpack_batch(subtract(pa, pb))) == (a & ~b)).all()
    assert (np.asarray(popcount_per_element(pa)) == a.reshape(len(a), -1).sum(1)).all()
    assert (np.asarray(gains(pa, pb)) == (a & b).reshape(len(a), -1).sum(1)).all()
