"""Batched visibility windows and candidate gains: the layer over the numba kernel
(``gridplan.kernels.visibility_numba``, used on the CPU) and the JAX kernel it reproduces bit
for bit (``gridplan.kernels.visibility`` with ``gridplan.kernels.bitset``, jit-compiled here).

>>> import numpy as np
>>> free = np.ones((5, 5), bool)
>>> visibility_windows(free, np.array([[2, 2]]), 2.0).shape
(1, 5, 5)
"""
from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from gridplan.errors import ParamError
from gridplan.kernels.bitset import WORD_BITS, pack_batch, subtract, unpack_batch
from gridplan.kernels.visibility import octant_tables, visibility_words
from gridplan.kernels.visibility_numba import gains as nb_gains
from gridplan.kernels.visibility_numba import numba_tables, row_bits
from gridplan.kernels.visibility_numba import unpack as nb_unpack
from gridplan.kernels.visibility_numba import unpack_one as nb_unpack_one
from gridplan.kernels.visibility_numba import windows as nb_windows


def window_radius(range_px: float) -> int:
    """Half-size R of a visibility window for a range in cells: floor(range_px)."""
    if not np.isfinite(range_px) or range_px < 1.0:
        raise ParamError(f"range must be at least one cell, got {range_px!r} cells")
    return int(np.floor(range_px))


def _extract(padded: jnp.ndarray, viewpoints_rc: jnp.ndarray, size: int) -> jnp.ndarray:
    # padded has R cells of margin on every side, so the window of (r, c) starts at (r, c)
    return jax.vmap(lambda rc: jax.lax.dynamic_slice(padded, (rc[0], rc[1]), (size, size)))(
        viewpoints_rc
    )


def _visible_words(padded_free, viewpoints_rc, range_px):
    R = window_radius(range_px)
    wins = _extract(padded_free, viewpoints_rc, 2 * R + 1)
    return visibility_words(pack_batch(wins), octant_tables(R, float(range_px)))


@partial(jax.jit, static_argnames=("range_px",))
def _windows(padded_free, viewpoints_rc, range_px):
    return unpack_batch(_visible_words(padded_free, viewpoints_rc, range_px))


@partial(jax.jit, donate_argnums=0)  # in place: 0.84 -> 0.30 ms per guard on a willow-sized map
def _subtract_window(padded_uncovered, corner_rc, window):
    size = window.shape[0]
    current = jax.lax.dynamic_slice(padded_uncovered, (corner_rc[0], corner_rc[1]), (size, size))
    return jax.lax.dynamic_update_slice(
        padded_uncovered, subtract(current, window), (corner_rc[0], corner_rc[1])
    )


def padded_batch_size(n: int) -> int:
    """The size a batch of ``n`` viewpoints is padded to: a power of two (at least one 32-bit
    word), to bound compilations; the slots past ``n`` are free for other viewpoints."""
    return max(WORD_BITS, 1 << max(0, int(n - 1).bit_length()))


def _aligned_columns(c0: int, c1: int, width: int) -> tuple[int, int]:
    """Columns [c0, c1) widened to whole bytes of a row of ``width`` cells."""
    return (c0 // 8) * 8, min(-(-c1 // 8) * 8, width)


class Coverage:
    """The uncovered target cells on the host with the window margin: a bool mask and the same
    cells packed along the rows (``row_bits``, what the numba kernel reads), updated together.

    >>> cov = Coverage(np.ones((3, 3), bool), radius_px=1)
    >>> cov.count
    9
    """

    def __init__(self, targets: np.ndarray, radius_px: int):
        self.radius_px = radius_px
        self.shape = targets.shape
        self._mask = np.pad(np.asarray(targets, bool), radius_px)
        self.bits = row_bits(self._mask)
        self._device = None

    @property
    def padded(self) -> jnp.ndarray:
        """The padded mask on the device (the JAX kernel's input), kept up to date from here on."""
        if self._device is None:
            self._device = jnp.asarray(self._mask)
        return self._device

    @property
    def uncovered(self) -> np.ndarray:
        """Bool (H, W): targets not yet covered."""
        R = self.radius_px
        H, W = self.shape
        return self._mask[R : R + H, R : R + W].copy()

    @property
    def count(self) -> int:
        return int(np.count_nonzero(self._mask))

    def subtract(self, viewpoint_rc, window: np.ndarray) -> None:
        """Remove the cells of ``window`` (centred on ``viewpoint_rc``) from the uncovered set."""
        r, c = int(viewpoint_rc[0]), int(viewpoint_rc[1])
        window = np.asarray(window, bool)
        size = window.shape[0]
        self._mask[r : r + size, c : c + size] &= ~window
        c0, c1 = _aligned_columns(c, c + size, self._mask.shape[1])
        packed = np.packbits(self._mask[r : r + size, c0:c1], axis=1, bitorder="little")
        self.bits.view(np.uint8)[r : r + size, c0 // 8 : c0 // 8 + packed.shape[1]] = packed
        if self._device is not None:
            corner = jnp.asarray(np.array([r, c], dtype=np.int32))
            self._device = _subtract_window(self._device, corner, jnp.asarray(window))


class VisibilityKernel:
    """Visibility windows on one map and range: the numba kernel
    (``gridplan.kernels.visibility_numba``, the JAX kernel's rays bit for bit) over the map
    padded with R blocked cells and packed along its rows, kept on the host.

    ``free``: bool (H, W), True where sight passes (free cells; unknown and walls block).

    >>> k = VisibilityKernel(np.ones((4, 6), bool), 2.0)
    >>> k.windows(np.array([[0, 0], [3, 5]])).shape
    (2, 5, 5)
    """

    def __init__(self, free: np.ndarray, range_px: float):
        free = np.asarray(free, dtype=bool)
        if free.ndim != 2:
            raise ParamError(f"free must be a 2-D bool array, got shape {free.shape}")
        self.range_px = float(range_px)
        self.radius_px = window_radius(self.range_px)
        self.shape = free.shape
        self._free_bits = row_bits(np.pad(free, self.radius_px, constant_values=False))
        self._tables = numba_tables(self.radius_px, self.range_px)

    @property
    def window_size(self) -> int:
        return 2 * self.radius_px + 1

    def _viewpoints(self, viewpoints_rc) -> np.ndarray:
        vps = np.asarray(viewpoints_rc, dtype=np.int64).reshape(-1, 2)
        H, W = self.shape
        if (vps < 0).any() or (vps[:, 0] >= H).any() or (vps[:, 1] >= W).any():
            raise ParamError(f"viewpoints outside the {H}x{W} map")
        return vps

    def windows(self, viewpoints_rc) -> np.ndarray:
        """Bool (B, 2R+1, 2R+1): window b centred on viewpoints_rc[b]."""
        if len(viewpoints_rc) == 0:
            return np.zeros((0, self.window_size, self.window_size), dtype=bool)
        vps = self._viewpoints(viewpoints_rc)
        words = nb_windows(self._free_bits, vps, self._tables)
        out = np.empty((len(vps),) + words.shape[1:], dtype=bool)
        nb_unpack(words, len(vps), out)
        return out

    __call__ = windows

    def gains(self, viewpoints_rc, coverage: Coverage) -> tuple[np.ndarray, "PackedWindows"]:
        """Newly covered target cells of each candidate (int (B,)) and their windows, packed."""
        vps = self._viewpoints(viewpoints_rc)
        counts, words = nb_gains(self._free_bits, vps, self._tables, coverage.bits)
        return counts, PackedWindows(words, len(vps))

    def gains_in(self, viewpoints_rc, mask: np.ndarray, corner_rc) -> tuple[np.ndarray, "PackedWindows"]:
        """Like ``gains``, counting the visible cells of ``mask`` (bool (h, w), a crop whose
        top-left is map cell ``corner_rc``) instead of the uncovered set: the cost grows with
        the candidates' windows, not with the map."""
        vps = self._viewpoints(viewpoints_rc)
        S = self.window_size
        if len(vps) == 0:
            return np.zeros(0, dtype=np.int64), PackedWindows(np.zeros((1, S, S), np.uint64), 0)
        top, left = vps.min(axis=0)  # padded cells of the candidates' windows: [top, bottom + S)
        bottom, right = vps.max(axis=0) + S
        crop = np.zeros((bottom - top, right - left), dtype=bool)
        r0 = int(corner_rc[0]) + self.radius_px - top
        c0 = int(corner_rc[1]) + self.radius_px - left
        h, w = mask.shape
        rs = slice(max(r0, 0), min(r0 + h, crop.shape[0]))
        cs = slice(max(c0, 0), min(c0 + w, crop.shape[1]))
        if rs.start < rs.stop and cs.start < cs.stop:
            crop[rs, cs] = mask[rs.start - r0 : rs.stop - r0, cs.start - c0 : cs.stop - c0]
        counts, words = nb_gains(self._free_bits, vps, self._tables, row_bits(crop), (top, left))
        return counts, PackedWindows(words, len(vps))


class PackedWindows:
    """Visibility windows of a batch, packed along the batch into uint64 words (W, S, S):
    bit ``b % 64`` of word ``b // 64``."""

    def __init__(self, words: np.ndarray, n: int):
        self.words = words
        self.n = n

    def __getitem__(self, b: int) -> np.ndarray:
        """Bool (S, S): window of batch element b."""
        if not 0 <= b < self.n:
            raise IndexError(b)
        out = np.empty(self.words.shape[1:], dtype=bool)
        nb_unpack_one(self.words, int(b), out)
        return out


def visibility_windows(free: np.ndarray, viewpoints_rc: np.ndarray, range_px: float) -> np.ndarray:
    """Range-limited visibility from a batch of viewpoints at once.

    Returns bool (B, 2R+1, 2R+1), R = floor(range_px); window b is centred on viewpoint b,
    cells outside the map are False and a free viewpoint sees its own cell.
    """
    return VisibilityKernel(free, range_px).windows(viewpoints_rc)


def visibility_windows_jax(free: np.ndarray, viewpoints_rc: np.ndarray, range_px: float) -> np.ndarray:
    """``visibility_windows`` by the JAX kernel (``gridplan.kernels.visibility``): the same
    windows; the reference the numba kernel is tested against, and the kernel for an
    accelerator."""
    R = window_radius(float(range_px))
    vps = np.asarray(viewpoints_rc, dtype=np.int32).reshape(-1, 2)
    if len(vps) == 0:
        return np.zeros((0, 2 * R + 1, 2 * R + 1), dtype=bool)
    H, W = np.shape(free)
    if (vps < 0).any() or (vps[:, 0] >= H).any() or (vps[:, 1] >= W).any():
        raise ParamError(f"viewpoints outside the {H}x{W} map")
    batch = np.zeros((padded_batch_size(len(vps)), 2), dtype=np.int32)
    batch[: len(vps)] = vps
    padded = jnp.asarray(np.pad(np.asarray(free, bool), R, constant_values=False))
    return np.asarray(_windows(padded, jnp.asarray(batch), float(range_px)))[: len(vps)]
