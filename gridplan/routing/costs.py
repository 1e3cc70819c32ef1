"""Mission costs: the time objective as a distance matrix (ours, beyond the paper).

A robot driving at ``speed_mps`` that stops ``dwell_s`` at each sensing location spends, on a
closed route ``dock, g_1, ..., g_k, dock``, ``length / speed_mps + k * dwell_s`` seconds. The
matrix ``c[i, j] = d[i, j] / speed_mps + (w_i + w_j) / 2`` (``w`` the dwell at a guard, 0 at a
dock; ``c[i, i] = 0``) gives every closed route exactly that sum: each guard is entered once
and left once. ``c`` keeps the triangle inequality of ``d`` (``c[i, k] <= c[i, j] + c[j, k]``
because ``w_j >= 0``), so the SOM, 2-opt, Or-opt and the MinMax moves optimise the mission
time exactly, with no change to them.

>>> import numpy as np
>>> d = np.array([[0., 3, 4], [3, 0, 5], [4, 5, 0]])
>>> c = mission_costs(d, speed_mps=0.5, dwell_s=10.0, docks=[0])
>>> float(c[0, 1] + c[1, 2] + c[2, 0])          # (3 + 5 + 4) / 0.5 + 2 stops x 10 s
44.0
"""
from __future__ import annotations

import numpy as np


def mission_costs(lengths_m: np.ndarray, *, speed_mps: float | None = None, dwell_s: float = 0.0,
                  docks=(0,)) -> np.ndarray:
    """The cost matrix of the objective: ``lengths_m`` itself for the length objective
    (``speed_mps=None``, no dwell), else seconds as in the module text. ``docks``: the points
    with no dwell."""
    if speed_mps is None:
        if dwell_s:
            raise ValueError("a dwell time needs a speed (the objective is in seconds then)")
        return lengths_m
    dwell = np.full(lengths_m.shape[0], float(dwell_s))
    dwell[np.asarray(docks, np.int64)] = 0.0
    costs = np.asarray(lengths_m, np.float64) / float(speed_mps) + (dwell[:, None] + dwell[None, :]) / 2
    np.fill_diagonal(costs, 0.0)
    return costs


def mission_time_s(length_m: float, stops: int, *, speed_mps: float, dwell_s: float = 0.0) -> float:
    """Seconds for a route of ``length_m`` metres with ``stops`` sensing stops.

    >>> mission_time_s(120.0, 10, speed_mps=0.5, dwell_s=5.0)
    290.0
    """
    return float(length_m) / float(speed_mps) + int(stops) * float(dwell_s)
