"""Sizes checked against the map before work starts (issue 30): robots beyond the guards stay
at their docks without being routed, a range beyond the map's diagonal is clamped to it.

>>> routed_robots(None, robots=100_000, n_guards=20).tolist() == list(range(20))
True
>>> clamp_range_m(1e6, shape=(300, 400), resolution_m=0.01)
5.0
"""
from __future__ import annotations

import dataclasses
import math
import resource
import sys

import numpy as np

from gridplan.errors import ParamError


def check_sizes(grid, params) -> None:
    """Refuse (``ParamError``, one line) sizes that make no sense on this map before any work:
    a clean-up opening longer than the map both ways would leave no target (a resolution typo,
    e.g. 1e-6 for 1e-2, makes the default 0.15 m opening 150000 cells)."""
    from gridplan.cleanup import opening_side_px

    side = opening_side_px(params.map.clean_m, grid.resolution_m)
    H, W = grid.shape
    if side > max(H, W):    # (wider than the narrow side only: a strip, planned with no target as before)
        raise ParamError(
            f"{grid.source}: the clean-up opening clean_m={params.map.clean_m:g} m is {side} cells at "
            f"{grid.resolution_m:g} m/px, larger than the {W}x{H}-cell map ({W * grid.resolution_m:.3g} x "
            f"{H * grid.resolution_m:.3g} m): no cell would be a target; check the resolution, or lower "
            f"clean_m (--clean)")


def peak_rss_gib() -> float:
    """This process's peak resident memory so far, in GiB (``ru_maxrss``: KiB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (2 ** 30 if sys.platform == "darwin" else 2 ** 20)


def clamp_range_m(range_m: float, shape, resolution_m: float) -> float:
    """``range_m``, or the map's diagonal (metres) when it is longer: no cell of the map lies
    farther from another, so a longer range sees nothing more and only costs memory."""
    diagonal_m = math.hypot(*shape) * resolution_m
    return min(float(range_m), diagonal_m)


def range_note(given_m: float, used_m: float) -> str:
    """The plan's note when the range was clamped to the map's diagonal (empty otherwise)."""
    if used_m >= given_m:
        return ""
    return f"range {given_m:g} m clamped to the map's diagonal {used_m:.4g} m (it sees nothing more)"


def routed_robots(robot_dock, robots: int, n_guards: int) -> np.ndarray:
    """The robots that routing needs (indices, ascending): all of them while there are no more
    robots than guards; otherwise at each distinct dock its first ``n_guards`` robots (one shared
    depot: robots ``0 .. n_guards - 1``). With at most one guard per robot the solver gives each
    guard to the free robot of the nearest dock, lowest index first, so routing these alone gives
    the same routes as routing all (``gridplan.routing.solve``, ``_few_guards``).

    ``robot_dock``: each robot's dock index, or None when all share one."""
    if robots <= n_guards:
        return np.arange(robots)
    if robot_dock is None:
        return np.arange(max(n_guards, 1))
    dock = np.asarray(robot_dock, np.int64)
    order = np.argsort(dock, kind="stable")
    first = np.r_[0, np.flatnonzero(np.diff(dock[order])) + 1]        # each dock's first robot in `order`
    rank = np.arange(robots) - np.repeat(first, np.diff(np.r_[first, robots]))
    keep = np.zeros(robots, bool)
    keep[order[rank < max(n_guards, 1)]] = True
    return np.flatnonzero(keep)


def pad_result(result, chosen: np.ndarray, robots: int, docks: tuple[int, ...]):
    """``result`` (a ``MinMaxResult`` of the ``chosen`` robots) for all ``robots``: the others
    with empty routes at their docks (``docks[r]``, robot ``r``'s point), costing nothing."""
    if len(chosen) == robots:
        return result

    def pad(rs):
        routes = [()] * robots
        lengths = np.zeros(robots)
        for i, route, length in zip(chosen.tolist(), rs.routes, rs.lengths):
            routes[i], lengths[i] = route, length
        return dataclasses.replace(rs, routes=tuple(routes), lengths=lengths)

    paper = None if result.paper is None else pad(result.paper)
    return dataclasses.replace(result, paper=paper, improved=pad(result.improved), docks=tuple(docks))


def idle_note(n_idle: int, n_guards: int, several_docks: bool) -> str:
    """The plan's note when there are more robots than guards: how many stay at their docks.

    >>> idle_note(99_980, 20, False)
    '99980 robots stay at the depot: only 20 guards'
    """
    return (f"{n_idle} robots stay at {'their docks' if several_docks else 'the depot'}: "
            f"only {n_guards} guard{'s' if n_guards != 1 else ''}")
