"""The outcome of a placement: guards, certified coverage, and where the time went."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Placement:
    """Sensing locations (guards) that see every observable target cell.

    guards_rc: int (n, 2) cells (row, col), all in the workspace's configuration space.
    guards_xy: float (n, 2) world coordinates (metres) of the guard cell centres.
    coverage_fraction: exactly certified fraction of the *observable* targets seen (1.0 when
    the placement succeeded). n_targets: reachable free cells (the targets).
    unobservable_rc: int (u, 2) targets that no configuration-space cell sees (reported, not
    failures). n_unreachable: free cells outside the depot's component (never targets).
    method / params: the registry name and the params dataclass used; range_m / range_px.
    phase_s: seconds per phase, in order (e.g. setup, rds, prune, certify, repair).
    n_repair_guards: guards added by the repair step (already counted in guards_rc).
    n_pruned_guards: guards the method placed that pruning dropped (not in guards_rc).
    coverage_target: the fraction of the targets asked for (below 1: ``coverage_fraction`` is
    then the fraction of all targets seen, at least the target). raw_fraction: the exact
    fraction of the raw map's reachable free cells seen on the raw map (specks blocking),
    n_raw_targets of them; raw_unseen_rc: int (v, 2) those cells unseen.
    """

    guards_rc: np.ndarray
    guards_xy: np.ndarray
    coverage_fraction: float
    n_targets: int
    unobservable_rc: np.ndarray
    n_unreachable: int
    method: str
    params: object
    range_m: float
    range_px: float
    seed: int
    n_repair_guards: int = 0
    n_pruned_guards: int = 0
    phase_s: dict = field(default_factory=dict)
    coverage_target: float = 1.0
    raw_fraction: float = 1.0
    n_raw_targets: int = 0
    raw_unseen_rc: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))

    @property
    def n_guards(self) -> int:
        return int(self.guards_rc.shape[0])

    @property
    def n_unobservable(self) -> int:
        return int(self.unobservable_rc.shape[0])

    @property
    def n_observable(self) -> int:
        return self.n_targets - self.n_unobservable

    @property
    def total_s(self) -> float:
        return float(sum(self.phase_s.values()))

    def __repr__(self):
        return (
            f"Placement({self.method}, {self.n_guards} guards, range {self.range_m:g} m, "
            f"coverage {self.coverage_fraction:.4f} of {self.n_observable} observable, "
            f"{self.n_unobservable} unobservable, {self.n_unreachable} unreachable, {self.total_s:.2f} s)"
        )
