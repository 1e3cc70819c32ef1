"""Range-limited visibility windows by vectorised ray casting, in JAX.

The window of a viewpoint is split into 8 octants. In octant coordinates ``(a, b)``
(``a`` = offset along the major axis, ``0 <= b <= a`` along the minor one) a fan of
``n_rays = 3R // 2 + 3`` rays of slopes ``j / (n_rays - 1)`` leaves the viewpoint's centre. Ray ``j``
crosses at most two cells of each column ``a`` (slope <= 1); it is alive up to column ``a``
while all the cells it crossed so far are free. A free cell is visible when both rays that
bracket its centre line are alive up to the column before its own.

Why that is safe: the bracketing rays are less than one cell apart anywhere in the window,
so any cell square whose interior the centre-to-centre segment crosses is also crossed by one
of them; a blocked cell on the segment therefore kills a bracketing ray before the target's
column (inside its own column the segment only crosses the target cell). The kernel never
calls a blocked line of sight visible; it misses cells whose centre line passes within a
ray spacing of an obstacle corner (shadow edges). ``bench/visibility.py`` measures both rates
against ``gridplan.certify``.

Layout: the batch is packed into the bits of uint32 words on the minor axis (32 viewpoints a
word), so every static table look-up moves a contiguous row of words and the ray logic is
plain bitwise AND. Pure functions; ``jax.jit`` is applied by the caller (``gridplan.visibility``).
"""
from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from gridplan.kernels.bitset import ALL_SET, pack_batch, unpack_batch



class OctantTables(NamedTuple):
    """Static index tables for one window radius ``R``, over the octant's flat cells
    ``a * (R + 1) + b``.

    ``ray_lo``/``ray_hi``: (n_rays, R) flat cells ray ``j`` crosses in columns ``a = 1..R``;
    ``bracket_lo``/``bracket_hi``: ((R+1)^2,) rows ``j * R + (a - 1)`` of the ray-alive table
    for the two rays bracketing each cell's centre line (the centre cell points at a row that
    is always alive); ``in_octant``: ((R+1)^2,) cells of the octant triangle within the range.
    """

    ray_lo: np.ndarray
    ray_hi: np.ndarray
    bracket_lo: np.ndarray
    bracket_hi: np.ndarray
    in_octant: np.ndarray


@lru_cache(maxsize=16)
def octant_tables(radius_px: int, range_px: float) -> OctantTables:
    """Build the ray tables for windows of radius ``radius_px`` (= floor(range_px)).

    >>> t = octant_tables(3, 3.0)
    >>> t.ray_lo.shape, t.bracket_lo.shape
    ((9, 3), (16,))
    """
    R = radius_px
    side = R + 1
    n_rays = (3 * R) // 2 + 3  # spacing < 2/3 cell: safe (< 1) and recall >= 0.985 (bench)
    steps = n_rays - 1
    slopes = np.arange(n_rays) / steps
    cols = np.arange(1, R + 1)
    # within column a the ray spans x in [a - 0.5, a + 0.5]: the rows it crosses
    lo = np.floor(slopes[:, None] * (cols[None, :] - 0.5) + 0.5).astype(np.int64)
    hi = np.ceil(slopes[:, None] * (cols[None, :] + 0.5) - 0.5).astype(np.int64)
    lo = np.clip(lo, 0, R)
    hi = np.clip(np.maximum(hi, lo), 0, R)
    ray_lo = (cols[None, :] * side + lo).astype(np.int32)
    ray_hi = (cols[None, :] * side + hi).astype(np.int32)
    a = np.repeat(np.arange(side), side)
    b = np.tile(np.arange(side), side)
    # centre line of (a, b): slope b / a = t / steps, bracketed by rays floor(t) and ceil(t)
    den = np.maximum(a, 1)
    j_lo = np.clip((b * steps) // den, 0, n_rays - 1)
    j_hi = np.clip(-((-b * steps) // den), 0, n_rays - 1)
    # alive-table row (j, a - 1); column a = 1 reads row (j, 0) of a column-0 that is all alive
    row_lo = j_lo * side + np.maximum(a - 1, 0)
    row_hi = j_hi * side + np.maximum(a - 1, 0)
    in_octant = (b <= a) & (a * a + b * b <= range_px * range_px)
    return OctantTables(
        ray_lo, ray_hi, row_lo.astype(np.int32), row_hi.astype(np.int32), in_octant
    )


def _octants(words: jnp.ndarray, R: int) -> jnp.ndarray:
    """(2R+1, 2R+1, W) -> ((R+1)^2, 8, W): octant views [major, minor] from the centre."""
    quads = [words[R:, R:], words[R:, R::-1], words[R::-1, R:], words[R::-1, R::-1]]
    octs = []
    for q in quads:
        octs.append(q)  # major = row offset
        octs.append(jnp.swapaxes(q, 0, 1))  # major = col offset
    return jnp.stack(octs, axis=2).reshape((R + 1) ** 2, 8, -1)


def _from_octants(octs: jnp.ndarray, R: int) -> jnp.ndarray:
    """Inverse of ``_octants``: OR the octants back into (2R+1, 2R+1, W) windows."""
    side = R + 1
    octs = octs.reshape(side, side, 8, -1)
    quads = [octs[:, :, 2 * i] | jnp.swapaxes(octs[:, :, 2 * i + 1], 0, 1) for i in range(4)]
    down = jnp.concatenate([quads[1][:, :0:-1], quads[0]], axis=1)  # rows R.., cols 0..2R
    up = jnp.concatenate([quads[3][:, :0:-1], quads[2]], axis=1)  # rows R, R-1, .., 0
    centre_row = down[0] | up[0]
    return jnp.concatenate([up[:0:-1], centre_row[None], down[1:]], axis=0)


def _and_scan(x: jnp.ndarray, axis: int) -> jnp.ndarray:
    return jax.lax.associative_scan(jnp.bitwise_and, x, axis=axis)


def visibility_words(free_words: jnp.ndarray, tables: OctantTables) -> jnp.ndarray:
    """Visibility on batch-packed windows: uint32 (2R+1, 2R+1, W) free -> visible, same shape."""
    R = tables.ray_lo.shape[1]
    octs = _octants(free_words, R)  # ((R+1)^2, 8, W)
    crossed_free = octs[tables.ray_lo] & octs[tables.ray_hi]  # (n_rays, R, 8, W)
    alive = _and_scan(crossed_free, axis=1)
    all_alive = jnp.full_like(alive[:, :1], jnp.uint32(ALL_SET))
    alive = jnp.concatenate([all_alive, alive], axis=1)  # column 0 first: (n_rays, R+1, 8, W)
    alive = alive.reshape((-1,) + alive.shape[2:])
    # keep XLA from fusing the scan into the gathers below (it would recompute it per cell)
    alive, octs = jax.lax.optimization_barrier((alive, octs))
    mask = jnp.where(tables.in_octant, jnp.uint32(ALL_SET), jnp.uint32(0))[:, None, None]
    visible = octs & alive[tables.bracket_lo] & alive[tables.bracket_hi] & mask
    return _from_octants(visible, R)


def visibility_from_windows(free_windows: jnp.ndarray, tables: OctantTables) -> jnp.ndarray:
    """Visibility of each window's centre, given the free cells of each window.

    ``free_windows``: bool (B, 2R+1, 2R+1), B a multiple of 32, cells outside the map False.
    Returns bool (B, 2R+1, 2R+1): cells of range-limited visibility from the centre cell.
    """
    return unpack_batch(visibility_words(pack_batch(free_windows), tables))
