"""Coverage bitsets: batches of boolean windows packed into the bits of uint32 words.

A batch of B windows is packed along the batch axis: bit ``i`` of word ``w`` holds element
``32 w + i``. Set operations are then word-wise (``|`` to accumulate, ``& ~`` to subtract),
and the gains of a whole batch of candidates are one popcount per bit position.

>>> import jax.numpy as jnp
>>> x = jnp.zeros((32, 2, 2), bool).at[3, 0, 1].set(True)
>>> words = pack_batch(x)
>>> words.shape, int(words[0, 1, 0])
((2, 2, 1), 8)
>>> bool((unpack_batch(words) == x).all())
True
"""
from __future__ import annotations

import jax.numpy as jnp

WORD_BITS = 32
ALL_SET = 0xFFFFFFFF


def _shifts(ndim_after: int) -> jnp.ndarray:
    return jnp.arange(WORD_BITS, dtype=jnp.uint32).reshape((1, WORD_BITS) + (1,) * ndim_after)


def pack_batch(x: jnp.ndarray) -> jnp.ndarray:
    """Bool (B, ...) with B a multiple of 32 -> uint32 (..., B // 32)."""
    B = x.shape[0]
    words = x.reshape((B // WORD_BITS, WORD_BITS) + x.shape[1:]).astype(jnp.uint32)
    packed = jnp.sum(words << _shifts(x.ndim - 1), axis=1, dtype=jnp.uint32)  # disjoint bits
    return jnp.moveaxis(packed, 0, -1)


def unpack_batch(packed: jnp.ndarray) -> jnp.ndarray:
    """Inverse of ``pack_batch``: uint32 (..., W) -> bool (32 W, ...)."""
    words = jnp.moveaxis(packed, -1, 0)
    bits = (words[:, None] >> _shifts(words.ndim - 1)) & jnp.uint32(1)
    return bits.reshape((-1,) + words.shape[1:]).astype(bool)


def union(a: jnp.ndarray, b: jnp.ndarray) -> jnp.ndarray:
    """Cells set in either bitset."""
    return a | b


def subtract(a: jnp.ndarray, b: jnp.ndarray) -> jnp.ndarray:
    """Cells of ``a`` not in ``b`` (AND-NOT)."""
    return a & ~b


def popcount_per_element(packed: jnp.ndarray) -> jnp.ndarray:
    """Number of set cells of each batch element: uint32 (..., W) -> int32 (32 W,)."""
    words = packed.reshape(-1, packed.shape[-1])  # (cells, W)
    bits = (words[:, None, :] >> _shifts(1)[0][None]) & jnp.uint32(1)  # (cells, 32, W)
    counts = jnp.sum(bits, axis=0, dtype=jnp.int32)  # (32, W)
    return counts.T.reshape(-1)


def gains(visible: jnp.ndarray, uncovered: jnp.ndarray) -> jnp.ndarray:
    """Newly covered cells of each candidate: popcount(visible & uncovered) per element."""
    return popcount_per_element(visible & uncovered)
