"""Checks at the boundary of ``solve_minmax``: each bad value raises ``ParamError`` naming it."""
from __future__ import annotations

import numbers

import numpy as np

from gridplan.errors import ParamError


def check_points(points) -> np.ndarray:
    xy = np.asarray(points, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 1:
        raise ParamError(f"points must have shape (n, 2) with n >= 1, got {xy.shape}")
    bad = np.flatnonzero(~np.isfinite(xy).all(axis=1))
    if bad.size:
        raise ParamError(f"points[{bad[0]}] = {xy[bad[0]].tolist()} is not finite")
    return xy


def check_int(name: str, value, *, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParamError(f"{name} must be an integer, got {value!r}")
    if value < low or (high is not None and value > high):
        upper = "" if high is None else f" and <= {high}"
        raise ParamError(f"{name} must be >= {low}{upper}, got {value}")
    return int(value)


def check_seeds(seeds) -> tuple[int, ...]:
    """``seeds``: a count (``seeds=4`` -> seeds 0..3) or a sequence of distinct ints >= 0."""
    if isinstance(seeds, numbers.Integral) and not isinstance(seeds, bool):
        return tuple(range(check_int("seeds", seeds, low=1)))
    try:
        out = tuple(check_int("seed", s, low=0, high=2**31 - 1) for s in seeds)
    except TypeError:
        raise ParamError(f"seeds must be a count or a sequence of ints, got {seeds!r}") from None
    if not out or len(set(out)) != len(out):
        raise ParamError(f"seeds must be non-empty and distinct, got {seeds!r}")
    return out


def check_docks(depot, n: int, m: int) -> np.ndarray:
    """``(m,)`` int64 docks from one depot index or a sequence of ``m`` (one per robot)."""
    if np.ndim(depot) == 0:
        return np.full(m, check_int("depot", depot, low=0, high=n - 1), np.int64)
    docks = list(depot)
    if len(docks) != m:
        raise ParamError(f"depot must be one point or one dock per robot: got {len(docks)} docks for {m} robots")
    return np.array([check_int(f"depot[{r}]", d, low=0, high=n - 1) for r, d in enumerate(docks)], np.int64)


def check_distances(distances, n: int, docks) -> np.ndarray:
    d = np.asarray(distances, dtype=float)
    if d.shape != (n, n):
        raise ParamError(f"distances must have shape ({n}, {n}) to match points, got {d.shape}")
    for what, mask in (("NaN", np.isnan(d)), ("negative", d < 0)):
        if mask.any():
            i, j = np.argwhere(mask)[0]
            raise ParamError(f"distances[{i}, {j}] = {d[i, j]} is {what}")
    for depot in dict.fromkeys(np.atleast_1d(docks).tolist()):
        unreachable = np.flatnonzero(np.isinf(d[depot]) | np.isinf(d[:, depot]))
        if unreachable.size:
            raise ParamError(f"point {unreachable[0]} is unreachable from the depot {depot} "
                             f"(infinite distance)")
    if np.isinf(d).any():
        i, j = np.argwhere(np.isinf(d))[0]
        raise ParamError(f"distances[{i}, {j}] is infinite although both are reachable from the depot")
    scale = max(float(d.max(initial=0.0)), 1.0)
    if np.abs(np.diag(d)).max(initial=0.0) > 1e-9 * scale:
        i = int(np.abs(np.diag(d)).argmax())
        raise ParamError(f"distances[{i}, {i}] = {d[i, i]} must be 0")
    if np.abs(d - d.T).max(initial=0.0) > 1e-6 * scale:
        i, j = np.unravel_index(np.abs(d - d.T).argmax(), d.shape)
        raise ParamError(f"distances must be symmetric: [{i}, {j}] = {d[i, j]} but [{j}, {i}] = {d[j, i]}")
    return d
