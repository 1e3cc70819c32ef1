"""The free regions of a map: its 8-connected free components, each interior or exterior.

On a map without unknown cells (a drawn plan, a bare image, a Moving AI grid) a region that
holds a cell of the image border is *exterior* (free space connected to the border through
free cells: the page around a line drawing), every other one *interior*. On a map with
unknown cells (a ROS scan, whose outside is unknown) nothing is classified: every region is
``"free"``.

The building: the largest interior region, when it is a real part of the map (rule
``BUILDING_MIN_SHARE``, ``BUILDING_MIN_M2``): the map is classified, some region is exterior,
and that region holds at least 5 % of the free cells and at least 4 m^2 (more than a fixture
symbol, a closed door leaf or the inside of a letter). Otherwise there is no building (a map
whose building touches the image border, a scan) and the default start stays where it was.

Regions are numbered 1, 2, ... by decreasing area (ties in row-major order of their first
cell); ``labels[r, c]`` is the number of the region of cell (r, c), 0 on blocked cells.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> free = np.ones((12, 12), bool); free[2:10, 2:10] = False; free[3:9, 3:9] = True
>>> regions = label_regions(GridMap.from_array(free, resolution_m=1.0))
>>> [(r.index, r.kind, r.cells) for r in regions.regions], regions.building
([(1, 'exterior', 80), (2, 'interior', 36)], 2)
"""
from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from gridplan.maps import GridMap

BUILDING_MIN_SHARE = 0.05
"""The building's region holds at least this fraction of the map's free cells."""
BUILDING_MIN_M2 = 4.0
"""... and at least this many square metres."""
KINDS = ("interior", "exterior", "free")


def component_of(mask: np.ndarray, rc) -> np.ndarray:
    """The 8-connected component of ``mask`` that holds cell ``rc`` (bool, same shape)."""
    _, labels = cv2.connectedComponents(np.ascontiguousarray(mask).view(np.uint8), connectivity=8,
                                        ltype=cv2.CV_32S)
    return labels == labels[rc]


def components(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """``(n, labels, areas)``: the 8-connected components of ``mask`` as OpenCV labels them
    (int32, 0 off the mask) and each label's cell count (label 0 too): the labels of
    ``cv2.connectedComponentsWithStats``, whose statistics pass takes 4x the labelling.

    >>> n, labels, areas = components(np.array([[1, 0, 1], [0, 0, 1]], bool))
    >>> n, areas.tolist()
    (3, [3, 1, 2])
    """
    n, labels = cv2.connectedComponents(np.ascontiguousarray(mask).view(np.uint8), connectivity=8,
                                        ltype=cv2.CV_32S)
    return n, labels, np.bincount(labels.ravel(), minlength=n)


@dataclasses.dataclass(frozen=True)
class Region:
    """One free region: its number, kind (``KINDS``), size, and its cell farthest from any
    blocked cell (``point_rc``, centre ``point_xy`` in world metres): a start inside it."""

    index: int
    kind: str
    cells: int
    area_m2: float
    point_rc: tuple[int, int]
    point_xy: tuple[float, float]


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Regions:
    """The free regions of one map (see the module docstring). ``labels``: int32 (H, W),
    read-only; ``building``: the number of the building's region, or None."""

    labels: np.ndarray
    regions: tuple[Region, ...]
    classified: bool
    building: int | None
    resolution_m: float

    def region_of(self, rc) -> Region:
        """The region holding free cell ``rc``."""
        return self.regions[int(self.labels[tuple(rc)]) - 1]

    def mask(self, index: int) -> np.ndarray:
        """bool (H, W): the cells of region ``index``."""
        return self.labels == index

    def cells_of(self, kind: str) -> int:
        return sum(r.cells for r in self.regions if r.kind == kind)

    def area_m2_of(self, kind: str) -> float:
        return self.cells_of(kind) * self.resolution_m ** 2

    @property
    def free_cells(self) -> int:
        return sum(r.cells for r in self.regions)

    def __repr__(self):
        kinds = ", ".join(f"{sum(r.kind == k for r in self.regions)} {k}" for k in KINDS
                          if any(r.kind == k for r in self.regions))
        return f"Regions({len(self.regions)}: {kinds}; building {self.building})"


def label_regions(grid: GridMap, clearance_px: np.ndarray | None = None) -> Regions:
    """The free regions of ``grid``; ``clearance_px`` (float (H, W), distance to the nearest
    blocked cell, e.g. ``Workspace.distance_to_wall_m / resolution_m``) picks each region's
    point, computed here when None."""
    free = grid.free
    n, labels, areas = components(free)
    if clearance_px is None:
        padded = cv2.copyMakeBorder(free.view(np.uint8), 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
        clearance_px = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    areas = areas[1:]
    order = np.argsort(-areas, kind="stable")          # cv2 labels come in row-major order
    relabel = np.zeros(n, np.int32)
    relabel[1 + order] = np.arange(1, n, dtype=np.int32)
    labels = relabel[labels]
    labels.setflags(write=False)
    classified = grid.unknown is None or not grid.unknown.any()
    border = set(np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])).tolist())
    points = _first_maxima(clearance_px, labels, n - 1)
    regions = []
    for k, (cells, rc, xy) in enumerate(zip(areas[order].tolist(), points.tolist(),
                                            grid.cell_to_world(points).tolist()), start=1):
        kind = "free" if not classified else "exterior" if k in border else "interior"
        regions.append(Region(k, kind, int(cells), cells * grid.resolution_m ** 2, tuple(rc), tuple(xy)))
    return Regions(labels, tuple(regions), classified, _building(regions, grid.n_free), grid.resolution_m)


def _first_maxima(values: np.ndarray, labels: np.ndarray, n: int) -> np.ndarray:
    """(n, 2) cells: for each label 1..n the first cell in row-major order holding its maximum
    of ``values`` (the default start's tie rule, ``gridplan.workspace``)."""
    best = np.full(n + 1, -np.inf, dtype=values.dtype)
    np.maximum.at(best, labels.ravel(), values.ravel())      # scipy.ndimage.maximum: 30x slower here
    best[0] = np.inf                                         # blocked cells: label 0, never a maximum
    flat = np.flatnonzero(values == best[labels])
    _, first = np.unique(labels.ravel()[flat], return_index=True)
    return np.stack(np.unravel_index(flat[first], labels.shape), axis=1)


def _building(regions: list[Region], n_free: int) -> int | None:
    """The number of the building's region under the module's rule, or None."""
    if not any(r.kind == "exterior" for r in regions):
        return None
    inside = next((r for r in regions if r.kind == "interior"), None)   # the largest: numbered by area
    if inside is None or inside.cells < BUILDING_MIN_SHARE * n_free or inside.area_m2 < BUILDING_MIN_M2:
        return None
    return inside.index


def region_summary(regions: Regions, rc) -> dict:
    """plan.json ``map.region``: the region holding cell ``rc`` (the start) and what is left out.

    ``share``: its cells over the free cells of its kind's class (the interior regions for an
    interior region, every free cell otherwise), the figure the small-region warning reads.
    """
    region = regions.region_of(rc)
    res2 = regions.resolution_m ** 2
    pool = regions.cells_of("interior") if region.kind == "interior" else regions.free_cells
    left_out = {kind: regions.cells_of(kind) - (region.cells if region.kind == kind else 0) for kind in KINDS}
    return {
        "kind": region.kind,
        "index": region.index,
        "count": len(regions.regions),
        "cells": region.cells,
        "area_m2": round(region.area_m2, 3),
        "share": round(region.cells / max(pool, 1), 6),
        "building": regions.building,
        "free_m2": round(regions.free_cells * res2, 3),
        "left_out_m2": round((regions.free_cells - region.cells) * res2, 3),
        "exterior_left_out_m2": round(left_out["exterior"] * res2, 3),
        "interior_left_out_m2": round(left_out["interior"] * res2, 3),
    }


def region_line(summary: dict) -> str:
    """The summary's words for ``map.region``: ``interior 2 of 7, 2,100 m2; exterior 1,650 m2 left out;
    other interior 3.2 m2 left out`` (an unclassified map: ``other regions``)."""
    words = f"{summary['kind']} {summary['index']} of {summary['count']}, {_m2(summary['area_m2'])} m2"
    exterior, interior = summary["exterior_left_out_m2"], summary["interior_left_out_m2"]
    for kind, area_m2 in (("exterior", exterior), ("interior", interior)):
        if area_m2 > 0:
            words += f"; {'other ' if summary['kind'] == kind else ''}{kind} {_m2(area_m2)} m2 left out"
    others = summary["left_out_m2"] - exterior - interior
    if others > 1e-9:
        words += f"; other regions {_m2(others)} m2 left out"
    return words


def _m2(area_m2: float) -> str:
    """An area for people: ``1,650`` from 10 m^2 up, ``3.2`` below."""
    return f"{area_m2:,.0f}" if area_m2 >= 10 else f"{area_m2:.1f}"
