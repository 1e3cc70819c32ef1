"""``SOMParams``, the SOM's hyperparameters (``kernels/som.py``), in a module without JAX, so
that reading a config (``gridplan.params``) does not import JAX; ``kernels.som`` re-exports it."""
from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class SOMParams:
    """The SOM's hyperparameters; defaults are the paper's (Somhom et al.) values but ``gain0``.

    ``gain0``: the initial gain ``G0``; ``None`` means Somhom's ``12.41 n + 0.06`` (``n``
    guards). The default ``10`` is the other value of ALGORITHMS.md section 7 ("also common"):
    with ``alpha = 0.1`` Somhom's rule keeps the whole neighbourhood moving rigidly for ~35
    epochs and needs ~85 epochs to converge on 240-300 guards, ``10`` needs about a third of
    them, at equal quality (measured: improved best-of-64 on eil51/berlin52 +0.94 % above best
    known against +1.26 % with Somhom's rule; the same longest route on the office_a map).
    ``stop_distance=None`` means ``stop_fraction`` times the largest depot-to-point distance;
    otherwise it is in the units of the distances. ``init_radius_fraction`` sizes the starting
    loops the same way.
    """

    mu: float = 0.6
    alpha: float = 0.1
    gain0: float | None = 10.0
    neighbourhood_fraction: float = 0.2
    weight_power: float = 4.0
    neurons_per_guard: float = 2.0
    max_epochs: int = 300
    stop_distance: float | None = None
    stop_fraction: float = 1e-3
    init_radius_fraction: float = 0.05

    def neurons_per_ring(self, n_guards: int, m: int) -> int:
        """``M = ceil(neurons_per_guard * n / m)``, at least 1."""
        return max(1, math.ceil(self.neurons_per_guard * n_guards / m))

    def initial_gain(self, n_guards: int) -> float:
        return 12.41 * n_guards + 0.06 if self.gain0 is None else float(self.gain0)

    def reach_slots(self, M: int) -> int:
        """Largest ring distance of a neighbour that moves: ``delta < neighbourhood_fraction * M``
        (at most ``(M - 1) // 2``, so that the window does not wrap onto itself)."""
        return max(0, min(math.ceil(self.neighbourhood_fraction * M) - 1, (M - 1) // 2))
