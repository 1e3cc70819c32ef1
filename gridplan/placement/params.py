"""The placement methods' params (``RDSParams``, ``BPParams``, their ``PruneOption``) and the
coverage check, in a module without JAX, so that reading a config (``gridplan.params``) stays
light; ``rds``, ``bp``, ``prune`` and ``_place`` re-export them from here.

>>> BPParams().d_b_for(3.0), RDSParams(k=10).prune
(1.5, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

import numpy as np

from gridplan.errors import ParamError


@dataclass(frozen=True, kw_only=True)
class PruneOption:
    """prune: drop redundant guards after the method (``prune_redundant``); False gives the
    method as published. A keyword-only field shared by every method's params."""

    prune: bool = True

    def __post_init__(self):
        if not isinstance(self.prune, (bool, np.bool_)):
            raise ParamError(f"{type(self).__name__}.prune must be true or false, got {self.prune!r}")


@dataclass(frozen=True)
class RDSParams(PruneOption):
    """k: random candidates per step (the paper's experiments use 50); prune (keyword): see
    ``PruneOption``."""

    k: int = 50

    def __post_init__(self):
        super().__post_init__()
        if isinstance(self.k, bool) or not isinstance(self.k, (int, np.integer)) or self.k < 1:
            raise ParamError(f"RDSParams.k must be an integer >= 1, got {self.k!r}")


DEFAULT_MAX_D_B_M = 2.0


@dataclass(frozen=True)
class BPParams(PruneOption):
    """d_b_m: cover-boundary offset in metres (None: min(range / 2, 2.0 m)).
    small_region_factor: a region is small below ``factor * pi * range^2`` (0.25: pi d^2 / 4).
    k: candidates of the small-region rule and of the RDS fallback and repair.
    segment_samples: cells scored along the last path segment (external rule).
    crumb_cells: regions (8-connected parts) smaller than this are left to RDS steps at the
    end (0: every region by the paper's rules; 32 cells is 0.08 m^2 at 0.05 m per cell, the
    shadow slivers of scan specks: on willow-full-0.05 at 5 m, 8 left BP +6 % guards over RDS
    and 1.2x its time, 32 +2 % and about its time).
    prune (keyword): see ``PruneOption``."""

    d_b_m: float | None = None
    small_region_factor: float = 0.25
    k: int = 50
    segment_samples: int = 32
    crumb_cells: int = 32

    def __post_init__(self):
        super().__post_init__()
        if self.d_b_m is not None and (
            isinstance(self.d_b_m, bool) or not isinstance(self.d_b_m, Real)
            or not math.isfinite(self.d_b_m) or self.d_b_m <= 0
        ):
            raise ParamError(f"BPParams.d_b_m must be None or a finite number > 0, got {self.d_b_m!r}")
        if isinstance(self.small_region_factor, bool) or not isinstance(self.small_region_factor, Real) or not (
            0 <= self.small_region_factor < math.inf
        ):
            raise ParamError(f"BPParams.small_region_factor must be a finite number >= 0, got {self.small_region_factor!r}")
        if isinstance(self.crumb_cells, bool) or not isinstance(self.crumb_cells, (int, np.integer)) or self.crumb_cells < 0:
            raise ParamError(f"BPParams.crumb_cells must be an integer >= 0, got {self.crumb_cells!r}")
        for name in ("k", "segment_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ParamError(f"BPParams.{name} must be an integer >= 1, got {value!r}")

    def d_b_for(self, range_m: float) -> float:
        """The offset in metres for a sensing range."""
        return min(range_m / 2.0, DEFAULT_MAX_D_B_M) if self.d_b_m is None else float(self.d_b_m)


def check_coverage(value) -> float:
    """A coverage target as a float; ParamError unless 0 < value <= 1."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or not 0 < value <= 1:
        raise ParamError(f"coverage must be a number in (0, 1], got {value!r}")
    return float(value)
