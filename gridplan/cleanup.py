"""Scan clean-up *(ours, beyond the paper)*: what of a map's noise the planner may ignore.

A SLAM scan is not a drawing: laser streaks and leaks through wall gaps leave free slivers
one or two cells wide, speckle and chair legs leave tiny blocked islands, and walls are jagged.
Placement would spend most of its guards on that noise. Two operations, in metres so that they
scale with the resolution, decide what the planner *targets* and what *blocks sight*; neither
changes where a robot may drive (guards and paths stay on cells free on the raw map):

- ``clean_m``: an opening (erosion, then dilation; ipa_room_exploration does the same) of the
  free space by a square of that side (3 x 3 cells at 0.15 m and 0.05 m/px). Free cells in no
  such free square -- slivers narrower than the square, jagged edge cells -- stop being targets.
- ``speck_m2``: 8-connected blocked components smaller than that area and not touching the map
  border stop blocking sight (a wall, however thin, is connected to the building and stays).

``clean_map`` is array in, array out, with the counts of what it changed; ``clean_m = 0`` and
``speck_m2 = 0`` give the raw map (the methods as published).

>>> import numpy as np
>>> free = np.ones((9, 12), bool); free[:, 6] = False; free[4, 6] = True    # a 1-cell leak
>>> free[2, 2] = False                                                     # a speck
>>> c = clean_map(free, 0.05)
>>> bool(c.target_free[4, 6]), bool(c.sight_free[2, 2]), c.n_dropped_cells, c.n_specks
(False, True, 1, 1)
"""
from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from gridplan.errors import ParamError
from gridplan.regions import components

DEFAULT_CLEAN_M = 0.15
DEFAULT_SPECK_M2 = 0.02


@dataclasses.dataclass(frozen=True, eq=False)
class CleanMap:
    """The clean-up of one map; arrays are read-only bool (H, W).

    sight_free: free for sight (raw free cells plus the transparent specks).
    target_free: raw free cells that survive the opening (candidates for targets).
    specks: the blocked cells made transparent. clean_px: the opening's side in cells (1 = off);
    speck_cells: components of fewer cells are specks (0 = off).
    """

    sight_free: np.ndarray
    target_free: np.ndarray
    specks: np.ndarray
    clean_m: float
    speck_m2: float
    clean_px: int
    speck_cells: int
    n_specks: int

    @property
    def n_dropped_cells(self) -> int:
        """Free cells of the raw map that the opening takes out of the targets."""
        return int(np.count_nonzero(self.sight_free & ~self.specks & ~self.target_free))

    @property
    def n_speck_cells(self) -> int:
        return int(np.count_nonzero(self.specks))

    @property
    def changes_anything(self) -> bool:
        return self.n_dropped_cells > 0 or self.n_specks > 0

    def report(self) -> dict:
        """Plain data for plan.json: the settings and what they changed on the whole map."""
        return {"clean_m": float(self.clean_m), "speck_m2": float(self.speck_m2),
                "clean_px": int(self.clean_px), "speck_cells": int(self.speck_cells),
                "dropped_free_cells": self.n_dropped_cells, "specks": int(self.n_specks),
                "speck_cells_transparent": self.n_speck_cells}


def check_clean_m(value) -> float:
    """``clean_m`` as a float; ParamError unless a finite number >= 0."""
    return _non_negative("clean_m", value)


def check_speck_m2(value) -> float:
    """``speck_m2`` as a float; ParamError unless a finite number >= 0."""
    return _non_negative("speck_m2", value)


def _non_negative(name, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ParamError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def opening_side_px(clean_m: float, resolution_m: float) -> int:
    """The opening square's side in cells: ``clean_m`` rounded to cells, at least 1 (= off).
    Halves round up as floating point has them: 0.15 / 0.1 is 1.4999..., so 1 cell (off).

    >>> opening_side_px(0.15, 0.05), opening_side_px(0.15, 0.1), opening_side_px(0.0, 0.05)
    (3, 1, 1)
    """
    return max(1, int(math.floor(clean_m / resolution_m + 0.5)))


def speck_cells(speck_m2: float, resolution_m: float) -> int:
    """Blocked components of fewer cells than this are specks (0 = none).

    >>> speck_cells(0.05, 0.05), speck_cells(0.0, 0.05)
    (20, 0)
    """
    return int(math.ceil(speck_m2 / (resolution_m * resolution_m) - 1e-9))


def transparent_specks(free: np.ndarray, max_cells: int) -> tuple[np.ndarray, int]:
    """(mask, count) of the 8-connected blocked components of fewer than ``max_cells`` cells
    that touch no map border."""
    blocked = np.ascontiguousarray(~free).view(np.uint8)
    if max_cells <= 1 or not blocked.any():
        return np.zeros(free.shape, dtype=bool), 0
    _, labels, area = components(blocked)
    speck = area < max_cells
    speck[0] = False  # label 0 is the free space
    speck[labels[[0, -1]]] = speck[labels[:, [0, -1]]] = False     # touching a map border
    return speck[labels], int(np.count_nonzero(speck))


def open_free(free: np.ndarray, side_px: int) -> np.ndarray:
    """Free cells covered by some ``side_px`` x ``side_px`` square of free cells (cells past
    the map's edge count as blocked)."""
    if side_px <= 1:
        return free.copy()
    if side_px > min(free.shape):       # no such square fits in the map (and its kernel could not be made)
        return np.zeros_like(free)
    kernel = np.ones((side_px, side_px), np.uint8)
    opened = cv2.morphologyEx(np.ascontiguousarray(free).view(np.uint8), cv2.MORPH_OPEN, kernel,
                              borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return opened.view(bool) & free


def clean_map(free: np.ndarray, resolution_m: float, *, clean_m: float = DEFAULT_CLEAN_M,
              speck_m2: float = DEFAULT_SPECK_M2) -> CleanMap:
    """Clean a free mask (bool (H, W)) at ``resolution_m`` metres per cell.

    The specks are found first; the opening then runs on the free space with the specks made
    free (a chair leg does not cut the floor around it out of the targets), and only cells free
    on the raw map can be targets.
    """
    free = np.asarray(free, dtype=bool)
    clean_m, speck_m2 = check_clean_m(clean_m), check_speck_m2(speck_m2)
    side = opening_side_px(clean_m, resolution_m)
    n_cells = speck_cells(speck_m2, resolution_m)
    specks, n_specks = transparent_specks(free, n_cells)
    sight = free | specks
    target = open_free(sight, side) & free
    for array in (sight, target, specks):
        array.setflags(write=False)
    return CleanMap(sight, target, specks, clean_m, speck_m2, side, n_cells, n_specks)


def map_cleanup(grid, params) -> CleanMap | None:
    """The clean-up of ``params.map`` (a ``PlanParams``) on ``grid`` (a ``GridMap``), or None
    when both operations are off (also ``gridplan.plan.map_cleanup``)."""
    if params.map.clean_m == 0 and params.map.speck_m2 == 0:
        return None
    return clean_map(grid.free, grid.resolution_m, clean_m=params.map.clean_m, speck_m2=params.map.speck_m2)
