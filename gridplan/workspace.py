"""The workspace of a map: depot, the free component robots can reach, configuration space.

>>> import numpy as np
>>> from gridplan.maps import GridMap
>>> free = np.ones((5, 9), bool); free[:, 4] = False          # two rooms, no door
>>> ws = make_workspace(GridMap.from_array(free, resolution_m=1.0), depot_xy=(1.5, 2.5))
>>> ws.depot_rc, ws.n_reachable, ws.n_unreachable_free
((2, 1), 20, 20)
"""
from __future__ import annotations

import dataclasses
import logging
import math
from numbers import Real

import cv2
import numpy as np

from gridplan.cleanup import CleanMap
from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap
from gridplan.regions import Regions, component_of, components, label_regions
from gridplan.zones import Zones, check_start, keepout_clearance_m, reachable_cells, zone_targets

log = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Workspace:
    """What planning may use on a map; arrays are read-only bool/float (H, W).

    reachable: free cells of the depot's 8-connected free component on the raw map.
    cspace: reachable cells with `distance_to_wall_m >= robot_radius_m`, restricted to the
    depot's 8-connected component of them (where guards and routes may go).
    targets: the cells to see: `reachable` itself, or with a clean-up (`gridplan.cleanup`)
    the depot's 8-connected component of the cleaned target cells (the one nearest to the
    depot when the opening took the depot's own cell).
    sight_free: cells that do not block sight: the raw free cells, plus the clean-up's
    transparent specks. cleanup: the `CleanMap` used, or None.
    docks_rc: each robot's own start cell when they do not share the depot (the first is
    `depot_rc`; every one in `cspace`), else None.
    zones: the keep-out and ignore zones (`gridplan.zones`), or None. With a keepout,
    `reachable` is the depot's component of the free cells outside it plus the keepout cells
    joined to it, the configuration space keeps the robot radius from the keepout's squares, and
    `distance_to_wall_m` is the smaller of that and the keepout clearance; ignored cells are no
    targets.
    `depot_rc`; every one in `cspace`), else None. regions: the map's free regions
    (`gridplan.regions`: interior / exterior, the building).
    distance_to_wall_m: distance from each cell centre to the centre of the nearest blocked
    cell, in metres (0 on blocked cells; cells outside the map count as blocked). A robot
    disk on a cell of `cspace` may overlap a wall cell by up to half a cell: add
    `resolution_m / 2` to the radius for a strict clearance.
    """

    grid: GridMap
    depot_rc: tuple[int, int]
    reachable: np.ndarray
    cspace: np.ndarray
    robot_radius_m: float
    distance_to_wall_m: np.ndarray
    targets: np.ndarray | None = None
    sight_free: np.ndarray | None = None
    cleanup: CleanMap | None = None
    docks_rc: tuple[tuple[int, int], ...] | None = None
    zones: Zones | None = None
    regions: Regions | None = None

    def __post_init__(self):
        if self.targets is None:
            object.__setattr__(self, "targets", self.reachable)
        if self.sight_free is None:
            object.__setattr__(self, "sight_free", self.grid.free)

    @property
    def depot_xy(self) -> tuple[float, float]:
        """World position (metres) of the centre of the depot cell."""
        x, y = self.grid.cell_to_world(self.depot_rc)
        return float(x), float(y)

    @property
    def n_reachable(self) -> int:
        return int(np.count_nonzero(self.reachable))

    @property
    def n_targets(self) -> int:
        return int(np.count_nonzero(self.targets))

    @property
    def raw_targets(self) -> np.ndarray:
        """What the raw-map certificate counts: `reachable` without the ignored cells."""
        return self.reachable if self.zones is None else self.reachable & ~self.zones.ignore

    @property
    def n_raw_targets(self) -> int:
        return int(np.count_nonzero(self.raw_targets))

    @property
    def n_dropped_targets(self) -> int:
        """Reachable free cells that the clean-up took out of the targets (not the ignored ones)."""
        return self.n_raw_targets - self.n_targets

    @property
    def n_cspace(self) -> int:
        return int(np.count_nonzero(self.cspace))

    @property
    def n_unreachable_free(self) -> int:
        """Free cells of the map outside `reachable` (other components, closed rooms, specks)."""
        return self.grid.n_free - self.n_reachable

    def __repr__(self):
        return (
            f"Workspace({self.grid.source!r}, depot_rc={self.depot_rc}, robot_radius_m={self.robot_radius_m:g}, "
            f"{self.n_reachable} reachable, {self.n_cspace} in cspace, {self.n_unreachable_free} unreachable free)"
        )


def distance_to_wall_m(grid: GridMap) -> np.ndarray:
    """Euclidean distance (metres, float32) from each cell centre to the nearest blocked cell centre.

    Cells outside the map count as blocked, so a free border cell has distance 1 cell.
    """
    padded = cv2.copyMakeBorder(grid.free.view(np.uint8), 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    distance_px = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    return distance_px * np.float32(grid.resolution_m)


def make_workspace(grid: GridMap, depot_xy=None, robot_radius_m: float = 0.0, cleanup: CleanMap | None = None,
                   zones: Zones | None = None, outside: bool = False) -> Workspace:
    """The workspace of `grid` for a robot of radius `robot_radius_m` starting at `depot_xy`.

    `depot_xy` (x, y) in metres, world frame; the depot is the cell holding it. A sequence of
    (x, y), one per robot, gives each robot its own dock (the first is the depot; each must
    lie in the depot's configuration space component, or the error names it). When None,
    the default depot is the cell farthest from any blocked cell within the largest
    8-connected component of the configuration space (free cells at least `robot_radius_m`
    from the nearest blocked cell) inside the building (`gridplan.regions`: the largest free
    region not connected to the image border, where there is one and the robot fits in it),
    or, with `outside` or no building, anywhere on the map; ties go to the first cell in
    row-major order.
    Free cells outside the depot's component are counted (`n_unreachable_free`) and logged.
    `cleanup` (from `gridplan.cleanup.clean_map` of `grid.free`) sets the targets and what
    blocks sight; the reachable cells and the configuration space stay those of the raw map.
    `zones` (`gridplan.zones.load_zones`): keepout cells are blocked for the robot (not for
    sight), ignored cells are no targets; a start in or near a keepout is a ParamError.

    Raises ParamError for a bad radius or a depot outside the map, in a wall or where the
    robot does not fit; MapError when the robot fits nowhere on the map.
    """
    radius_m = _robot_radius(robot_radius_m)
    clearance_m = distance_to_wall_m(grid)
    if zones is not None and zones.keepout.shape != grid.shape:
        raise ParamError(f"{grid.source}: the zones are of a {zones.keepout.shape} map, not {grid.shape}")
    keepout_m = None if zones is None else keepout_clearance_m(zones.keepout, grid.resolution_m)
    if zones is not None:
        clearance_m = np.minimum(clearance_m, keepout_m)
    # compare in cells, with a little slack, so 7 cells of 0.05 m count as 0.35 m
    fits = clearance_m / grid.resolution_m >= radius_m / grid.resolution_m - 1e-6
    fits &= grid.free if zones is None else grid.free & ~zones.keepout
    if not fits.any():
        raise MapError(
            f"{grid.source}: the robot (radius {radius_m:g} m) fits nowhere: the widest free space is "
            f"{float(clearance_m.max()):.3g} m from a wall{'' if zones is None else ' or keepout zone'}"
        )
    docks_xy = None                       # one (x, y) per robot: the first is the depot
    if depot_xy is not None and np.ndim(depot_xy) == 2:
        docks_xy = tuple(depot_xy) if len(depot_xy) > 1 else None
        depot_xy = depot_xy[0]
    several = docks_xy is not None
    regions = label_regions(grid, clearance_m / grid.resolution_m)
    if depot_xy is None:
        building = None if outside or regions.building is None else regions.mask(regions.building)
        depot_rc = _default_depot(fits, clearance_m, building)
    else:
        depot_rc = _depot_cell(grid, depot_xy, fits, clearance_m, radius_m, "start 1" if several else "depot_xy",
                               zones, keepout_m)
    # the depot's free component is its region (one labelling less)
    reachable = regions.mask(regions.labels[depot_rc]) if zones is None else reachable_cells(zones, grid.free, depot_rc)
    cspace = component_of(fits & reachable, depot_rc)
    docks_rc = None
    if several:
        docks_rc = tuple(_dock_cell(grid, xy, k, fits, clearance_m, radius_m, cspace, docks_xy[0], zones, keepout_m)
                         for k, xy in enumerate(docks_xy))
    targets = sight = None
    if cleanup is not None:
        if cleanup.target_free.shape != grid.shape:
            raise ParamError(f"{grid.source}: the clean-up is of a {cleanup.target_free.shape} map, not {grid.shape}")
        targets, sight = _cleaned_targets(cleanup.target_free & reachable, depot_rc), cleanup.sight_free
        targets.setflags(write=False)
    if zones is not None:
        targets = zone_targets(zones, reachable if targets is None else targets, grid.source,
                               grid.cell_to_world(depot_rc))
    for array in (reachable, cspace, clearance_m):
        array.setflags(write=False)
    workspace = Workspace(grid, depot_rc, reachable, cspace, radius_m, clearance_m, targets, sight, cleanup,
                          docks_rc, zones, regions)
    if workspace.n_unreachable_free:
        log.warning(
            "%s: %d free cells are not reachable from the depot %s and are left out",
            grid.source, workspace.n_unreachable_free, depot_rc,
        )
    log.info("%r", workspace)
    return workspace


def _robot_radius(value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) or value < 0:
        raise ParamError(f"robot_radius_m must be a finite number >= 0, got {value!r}")
    return float(value)


def _dock_cell(grid, xy, k, fits, clearance_m, radius_m, cspace, first_xy, zones=None,
               keepout_m=None) -> tuple[int, int]:
    """Robot ``k``'s dock cell: in the map, free, the robot fits, and connected to dock 1."""
    r, c = _depot_cell(grid, xy, fits, clearance_m, radius_m, f"start {k + 1}", zones, keepout_m)
    if not cspace[r, c]:
        raise ParamError(f"{grid.source}: start {k + 1} {tuple(float(v) for v in xy)} (cell {r}, {c}) cannot "
                         f"reach start 1 {tuple(float(v) for v in first_xy)}: they are in different free "
                         "components")
    return r, c


def _depot_cell(grid, depot_xy, fits, clearance_m, radius_m, label="depot_xy", zones=None,
                keepout_m=None) -> tuple[int, int]:
    try:
        xy = np.asarray(depot_xy, dtype=np.float64)
    except (TypeError, ValueError):
        xy = np.empty(0)
    if xy.shape != (2,) or not np.isfinite(xy).all():
        raise ParamError(f"{label} must be (x, y) in metres, got {depot_xy!r}")
    rc = grid.world_to_cell(xy)
    r, c = int(rc[0]), int(rc[1])
    where = f"{grid.source}: {label} {tuple(xy.tolist())} (cell {r}, {c})"
    if not grid.contains(rc):
        h, w = grid.shape
        raise ParamError(f"{where} is outside the {h}x{w} map")
    if not grid.free[r, c]:
        raise ParamError(f"{where} is in a wall or unknown space")
    if zones is not None:
        check_start(zones, (r, c), float(keepout_m[r, c]), radius_m, where)
    if not fits[r, c]:
        raise ParamError(
            f"{where} is {float(clearance_m[r, c]):.3g} m from a wall, closer than the robot radius {radius_m:g} m"
        )
    return r, c


def _default_depot(fits: np.ndarray, clearance_m: np.ndarray, within: np.ndarray | None = None) -> tuple[int, int]:
    """The cell of most clearance in the largest component of `fits` (of `fits & within`
    when the robot fits somewhere in `within`)."""
    if within is not None and (fits & within).any():
        fits = fits & within
    _, labels, areas = components(fits)
    largest = 1 + int(np.argmax(areas[1:]))
    score = np.where(labels == largest, clearance_m, -1.0)
    r, c = np.unravel_index(int(np.argmax(score)), score.shape)
    return int(r), int(c)


def _cleaned_targets(target_free: np.ndarray, depot_rc: tuple[int, int]) -> np.ndarray:
    """The 8-connected component of `target_free` holding the depot, or nearest to it."""
    if not target_free.any():
        return target_free.copy()
    if not target_free[depot_rc]:
        cells = np.argwhere(target_free)
        depot_rc = tuple(cells[int(np.argmin(((cells - np.asarray(depot_rc)) ** 2).sum(axis=1)))])
    return component_of(target_free, depot_rc)
