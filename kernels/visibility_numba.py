"""The ray-casting visibility kernel of ``kernels/visibility.py``, compiled with numba for CPUs.

Same rays, same tables (``octant_tables``), same rule, so the same windows bit for bit
(``tests/test_visibility.py`` checks it against the JAX kernel); only the layout differs: the
batch is packed 64 viewpoints to a uint64 word, words first, ``(n_words, S, S)`` with
``S = 2R + 1``, and the whole call (window extraction, packing, the rays, the gains as
popcounts against a count mask) is one compiled loop nest that reads the host arrays in place.

Why numba and not the JAX kernel on a CPU: a placement asks for ~780 gains of 64 candidates
at R = 100 on willow-full-0.05; XLA spends ~5 of its ~7 ms per call extracting and packing the
batch of windows (a gather it does not vectorise) and a further ~1 ms moving the uncovered
mask and the windows between host and device. Here the packing is 64 x 64 bit transposes of the
row-packed map and a dead ray stops reading the map, so a call costs ~1 ms (``bench/visibility.py``).

>>> import numpy as np
>>> t = numba_tables(3, 3.0)
>>> free_bits = row_bits(np.pad(np.ones((5, 5), bool), 3))
>>> int(np.count_nonzero(windows(free_bits, np.array([[2, 2]]), t)[0]))
25
"""
from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numba as nb
import numpy as np

from gridplan.kernels.visibility import octant_tables

_JIT = dict(cache=True, nogil=True)
ALL64 = np.uint64(0xFFFFFFFFFFFFFFFF)


class NumbaTables(NamedTuple):
    """``OctantTables`` in window coordinates, per octant: ``ray_lo``/``ray_hi`` (8, n_rays, R)
    flat window cells (``i * S + j``) crossed by ray j in columns 1..R; ``cells`` (8, n) the
    flat window cells of the octant triangle within range, ``bracket_lo``/``bracket_hi`` (n,)
    their rows of the ray-alive table (``j * (R + 1) + a``), the same for every octant."""

    ray_lo: np.ndarray
    ray_hi: np.ndarray
    cells: np.ndarray
    bracket_lo: np.ndarray
    bracket_hi: np.ndarray
    radius_px: int


def _octant_to_window(R: int) -> np.ndarray:
    """(8, (R+1)^2) flat window cell of each octant cell ``a * (R + 1) + b``, in the order of
    ``kernels.visibility._octants`` (quadrants down-right, down-left, up-right, up-left; major
    axis the rows, then the columns)."""
    side, S = R + 1, 2 * R + 1
    a = np.repeat(np.arange(side), side)
    b = np.tile(np.arange(side), side)
    out = []
    for sr, sc in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        for x, y in ((a, b), (b, a)):
            out.append((R + sr * x) * S + (R + sc * y))
    return np.stack(out).astype(np.int32)


@lru_cache(maxsize=16)
def numba_tables(radius_px: int, range_px: float) -> NumbaTables:
    """``NumbaTables`` of ``kernels.visibility.octant_tables(radius_px, range_px)``."""
    tables = octant_tables(radius_px, range_px)
    R = radius_px
    to_win = _octant_to_window(R)
    keep = np.flatnonzero(tables.in_octant)
    return NumbaTables(
        np.ascontiguousarray(to_win[:, tables.ray_lo]),
        np.ascontiguousarray(to_win[:, tables.ray_hi]),
        np.ascontiguousarray(to_win[:, keep]),
        np.ascontiguousarray(tables.bracket_lo[keep]),
        np.ascontiguousarray(tables.bracket_hi[keep]),
        R,
    )


def row_bits(mask: np.ndarray) -> np.ndarray:
    """Bool (h, w) -> uint64 (h, ceil(w / 64) + 2): bit ``c % 64`` of word ``c // 64`` of row r
    is ``mask[r, c]``; two zero words of margin at the end of each row for ``_gather``."""
    mask = np.asarray(mask, dtype=bool)
    h, w = mask.shape
    n_words = -(-w // 64) + 2
    out = np.zeros((h, n_words * 8), dtype=np.uint8)
    out[:, : -(-w // 8)] = np.packbits(mask, axis=1, bitorder="little")
    return out.view("<u8").astype(np.uint64, copy=False)


@nb.njit(inline="always")
def _transpose_stage(x, j, m):
    sj = np.uint64(j)
    for kk in range(32):
        k = ((kk & ~(j - 1)) << 1) | (kk & (j - 1))
        t = ((x[k] >> sj) ^ x[k + j]) & m
        x[k] ^= t << sj
        x[k + j] ^= t


@nb.njit(**_JIT)
def _transpose64(x):
    """In place: bit j of x[i] <-> bit i of x[j] (a 64 x 64 bit matrix, LSB = column 0)."""
    _transpose_stage(x, 32, np.uint64(0x00000000FFFFFFFF))
    _transpose_stage(x, 16, np.uint64(0x0000FFFF0000FFFF))
    _transpose_stage(x, 8, np.uint64(0x00FF00FF00FF00FF))
    _transpose_stage(x, 4, np.uint64(0x0F0F0F0F0F0F0F0F))
    _transpose_stage(x, 2, np.uint64(0x3333333333333333))
    _transpose_stage(x, 1, np.uint64(0x5555555555555555))


@nb.njit(**_JIT)
def _gather(flat, stride, r0, c0, vps, S, out):
    """out (n_words, S * S): bit b of out[b // 64, i * S + j] = cell (vps[b] - (r0, c0) + (i, j))
    of the row-packed bitmap ``flat`` (``row_bits``, flattened: ``stride`` words a row); every
    window must lie inside its rows and columns. 64 x 64 bit transposes of row chunks, one per
    (word, window row, 64 columns)."""
    n = vps.shape[0]
    x = np.empty(64, dtype=np.uint64)
    base = np.empty(64, dtype=np.int64)
    col = np.empty(64, dtype=np.int64)
    for w in range(out.shape[0]):
        lo = 64 * w
        m = min(n - lo, 64)
        for b in range(m):
            base[b] = (vps[lo + b, 0] - r0) * stride
            col[b] = vps[lo + b, 1] - c0
        for b in range(m, 64):
            x[b] = 0
        dst = out[w]
        for i in range(S):
            for q in range(0, S, 64):
                any_set = np.uint64(0)
                for b in range(m):
                    pos = col[b] + q
                    at = base[b] + (pos >> 6)
                    s = np.uint64(pos & 63)
                    v = flat[at] >> s
                    if s:
                        v |= flat[at + 1] << (np.uint64(64) - s)
                    x[b] = v
                    any_set |= v
                row = i * S + q
                if any_set == 0:  # blocked or covered there in every window
                    for jj in range(min(64, S - q)):
                        dst[row + jj] = 0
                    continue
                _transpose64(x)
                for jj in range(min(64, S - q)):
                    dst[row + jj] = x[jj]
            for b in range(m):
                base[b] += stride


@nb.njit(**_JIT)
def _rays(free_words, ray_lo, ray_hi, cells, bracket_lo, bracket_hi, R, vis):
    """vis (n_words, S*S) |= the visible cells of free_words (n_words, S*S), octant by octant."""
    n_rays = ray_lo.shape[1]
    side = R + 1
    alive = np.empty(n_rays * side, dtype=np.uint64)
    for w in range(free_words.shape[0]):
        fw = free_words[w]
        vw = vis[w]
        for o in range(8):
            lo, hi = ray_lo[o], ray_hi[o]
            for jr in range(n_rays):
                acc = ALL64
                base = jr * side
                alive[base] = acc
                for t in range(R):
                    if acc:
                        acc &= fw[lo[jr, t]] & fw[hi[jr, t]]
                    alive[base + t + 1] = acc
            oc = cells[o]
            for k in range(oc.shape[0]):
                cell = oc[k]
                vw[cell] |= fw[cell] & alive[bracket_lo[k]] & alive[bracket_hi[k]]


@nb.njit(inline="always")
def _popcount64(v):
    v = v - ((v >> np.uint64(1)) & np.uint64(0x5555555555555555))
    v = (v & np.uint64(0x3333333333333333)) + ((v >> np.uint64(2)) & np.uint64(0x3333333333333333))
    v = (v + (v >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return (v * np.uint64(0x0101010101010101)) >> np.uint64(56)


@nb.njit(**_JIT)
def _popcounts(words, masked, n):
    """Per batch element b < n: the number of cells whose bit b is set in words & masked (both
    (n_words, cells)). Blocks of 64 cells are transposed (bit b of cell word c -> bit c of word
    b) and counted."""
    counts = np.zeros(n, dtype=np.int64)
    x = np.empty(64, dtype=np.uint64)
    for w in range(words.shape[0]):
        a = words[w]
        m = masked[w]
        size = a.shape[0]
        lo = 64 * w
        top = min(64, n - lo)
        for start in range(0, size, 64):
            stop = min(start + 64, size)
            any_set = np.uint64(0)
            for c in range(start, stop):
                v = a[c] & m[c]
                x[c - start] = v
                any_set |= v
            if any_set == 0:
                continue
            for c in range(stop - start, 64):
                x[c] = 0
            _transpose64(x)
            for b in range(top):
                counts[lo + b] += _popcount64(x[b])
    return counts


@nb.njit(**_JIT)
def unpack(words, n, out):
    """out bool (n, S, S): window b = bit b % 64 of words[b // 64] (uint64 (n_words, S, S))."""
    S = words.shape[1]
    for b in range(n):
        w = b >> 6
        shift = np.uint64(b & 63)
        src = words[w]
        dst = out[b]
        for i in range(S):
            for j in range(S):
                dst[i, j] = (src[i, j] >> shift) & np.uint64(1)


@nb.njit(**_JIT)
def unpack_one(words, b, out):
    """out bool (S, S): window b of ``words``."""
    src = words[b >> 6]
    shift = np.uint64(b & 63)
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            out[i, j] = (src[i, j] >> shift) & np.uint64(1)


def visible_words(free_bits: np.ndarray, viewpoints_rc: np.ndarray, tables: NumbaTables, out: np.ndarray) -> None:
    """Visibility windows of the viewpoints into ``out`` (uint64 (ceil(B / 64), S, S), zeroed);
    ``free_bits``: ``row_bits`` of the map padded with R blocked cells, so that the window of
    map cell (r, c) starts at padded cell (r, c)."""
    R = tables.radius_px
    S = 2 * R + 1
    free_words = np.empty((len(out), S * S), dtype=np.uint64)
    _gather(free_bits.ravel(), free_bits.shape[1], 0, 0, viewpoints_rc, S, free_words)
    _rays(free_words, tables.ray_lo, tables.ray_hi, tables.cells, tables.bracket_lo,
          tables.bracket_hi, R, out.reshape(len(out), S * S))


def windows(free_bits, viewpoints_rc, tables: NumbaTables) -> np.ndarray:
    """Windows uint64 (ceil(B / 64), S, S) of the viewpoints (int (B, 2), map cells)."""
    vps = np.ascontiguousarray(viewpoints_rc, dtype=np.int64).reshape(-1, 2)
    S = 2 * tables.radius_px + 1
    out = np.zeros((max(1, -(-len(vps) // 64)), S, S), dtype=np.uint64)
    visible_words(free_bits, vps, tables, out)
    return out


def gains(free_bits, viewpoints_rc, tables: NumbaTables, mask_bits, mask_origin=(0, 0)):
    """(counts int64 (B,), windows uint64 (ceil(B / 64), S, S)): the visible cells of each
    viewpoint that are set in the mask; ``mask_bits``: ``row_bits`` of a mask whose cell (0, 0)
    is padded cell ``mask_origin`` and which holds every viewpoint's window."""
    vps = np.ascontiguousarray(viewpoints_rc, dtype=np.int64).reshape(-1, 2)
    out = windows(free_bits, vps, tables)
    cells = out.shape[1] * out.shape[2]
    masked = np.empty((len(out), cells), dtype=np.uint64)
    _gather(mask_bits.ravel(), mask_bits.shape[1], int(mask_origin[0]), int(mask_origin[1]), vps, out.shape[1],
            masked)
    return _popcounts(out.reshape(len(out), cells), masked, len(vps)), out
