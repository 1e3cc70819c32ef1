"""Planning resolution and memory budget: plan on a coarser grid, certify on the map's own.

``PlanParams.cell_m`` (CLI ``--cell``) sets the planning cell, an integer multiple ``k`` of the
map's resolution; None picks ``k = 1`` unless the map has more than ``PlanParams.max_cells``
cells, then the smallest ``k`` that brings it under. With ``k > 1``:

1. The map is downsampled *conservatively*: a coarse cell is free only if all its ``k x k``
   fine cells are free, and in the coarse configuration space only if all are in the fine one.
   So every coarse free cell, and every straight segment through closed coarse free cells, is
   free at the fine resolution too.
2. Placement runs on the coarse workspace; each coarse guard goes back to the fine cell at the
   centre of its block (in the fine configuration space by step 1).
3. The exact certificate is computed on the *fine* map, and what it finds unseen is repaired
   there (``gridplan.placement.repair``), so coverage is certified at the map's resolution.
4. Distances and routes: on the coarse configuration space. Every point (start, guards) has an
   *anchor*, a coarse cell joined to it by a straight segment that is free at the fine
   resolution (a coarse guard's own cell; for the start and repair guards the nearest coarse
   cell in line of sight). A length is ``segment + coarse geodesic + segment``, the length of a
   real collision-free polyline (``CoarseGeodesic.path``). When a point has no anchor, all
   distances are computed at the fine resolution instead (and said so).

``check_memory`` estimates the peak memory of a plan from the map size and range before any
heavy work and refuses, with ``ParamError``, a plan that would not fit the budget.
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from gridplan.errors import ParamError
from gridplan.maps import GridMap
from gridplan.placement._state import WindowGeometry
from gridplan.regions import component_of
from gridplan.workspace import Workspace, distance_to_wall_m

log = logging.getLogger(__name__)

GIB = 1024 ** 3


# --- planning factor ------------------------------------------------------------------------

def planning_factor(shape, resolution_m: float, cell_m: float | None, max_cells: int | None) -> int:
    """The integer ``k``: planning cell = ``k`` map cells (see the module docstring)."""
    if cell_m is not None:
        k = cell_m / resolution_m
        if k < 1 - 1e-6 or abs(k - round(k)) > 1e-6 * max(k, 1):
            raise ParamError(
                f"cell_m={cell_m:g} must be an integer multiple (1, 2, 3, ...) of the map's resolution "
                f"{resolution_m:g} m")
        return max(1, int(round(k)))
    n = int(shape[0]) * int(shape[1])
    if max_cells is None or n <= max_cells:
        return 1
    return max(1, math.ceil(math.sqrt(n / max_cells)))


def downsample_all(mask: np.ndarray, k: int) -> np.ndarray:
    """Coarse cell True only if all its ``k x k`` fine cells are True (cells past the edge count
    False).

    >>> downsample_all(np.array([[1, 1, 0], [1, 1, 1]], bool), 2).tolist()
    [[True, False]]
    """
    H, W = mask.shape
    Hc, Wc = -(-H // k), -(-W // k)
    padded = np.zeros((Hc * k, Wc * k), dtype=bool)
    padded[:H, :W] = mask
    out = padded[::k, ::k].copy()
    for i in range(k):          # k^2 strided ANDs: ~10x faster than .all over a 4-D view
        for j in range(k):
            out &= padded[i::k, j::k]
    return out


def coarse_grid(grid: GridMap, k: int) -> GridMap:
    """The conservative ``k``-times coarser map, with the same world frame."""
    free = downsample_all(grid.free, k)
    if not free.any():
        raise ParamError(
            f"{grid.source}: at a planning cell of {k * grid.resolution_m:g} m no cell is entirely free; "
            f"use a smaller cell_m")
    pad_rows = free.shape[0] * k - grid.shape[0]
    x0, y0, yaw = grid.origin
    return GridMap(free=free, resolution_m=grid.resolution_m * k, origin=(x0, y0 - pad_rows * grid.resolution_m, yaw),
                   source=f"{grid.source} (planning cell {k * grid.resolution_m:g} m)")


# --- the coarse workspace -------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class CoarsePlan:
    """The planning grid of a fine workspace: ``factor`` k, the coarse workspace, and the fine one."""

    factor: int
    fine: Workspace
    coarse: Workspace

    @property
    def cell_m(self) -> float:
        return self.factor * self.fine.grid.resolution_m

    def to_fine(self, coarse_rc: np.ndarray) -> np.ndarray:
        """Fine cell at the centre of each coarse cell's block (int (n, 2))."""
        k = self.factor
        return np.asarray(coarse_rc, dtype=np.int64).reshape(-1, 2) * k + k // 2

    def centre_fine(self, coarse_rc: np.ndarray) -> np.ndarray:
        """Centres of coarse cells in fine continuous (row, col) coordinates."""
        return (np.asarray(coarse_rc, dtype=np.float64).reshape(-1, 2) + 0.5) * self.factor

    def anchors(self, fine_rc: np.ndarray, max_radius: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """For each fine cell, the nearest coarse configuration-space cell whose centre it sees by a
        straight segment free at the fine resolution: (anchors int (n, 2), ok bool (n,))."""
        from gridplan.los import pad_blocked, segments_free_doubled

        fine_rc = np.asarray(fine_rc, dtype=np.int64).reshape(-1, 2)
        k, cs, fine_cs = self.factor, self.coarse.cspace, np.asarray(self.fine.cspace)
        Hc, Wc = cs.shape
        out = np.zeros_like(fine_rc)
        ok = np.zeros(len(fine_rc), dtype=bool)
        max_radius = max_radius or max(8, 4 * (Hc + Wc))
        for i, (r, c) in enumerate(fine_rc):
            rc, cc = r // k, c // k
            if 0 <= rc < Hc and 0 <= cc < Wc and cs[rc, cc]:
                out[i], ok[i] = (rc, cc), True
                continue
            radius = 2
            while radius <= max_radius and not ok[i]:
                r0, c0 = max(rc - radius, 0), max(cc - radius, 0)
                local = np.argwhere(cs[r0 : rc + radius + 1, c0 : cc + radius + 1]) + (r0, c0)
                if len(local):
                    centres2 = np.rint(2 * self.centre_fine(local)).astype(np.int64)
                    d = ((centres2 - (2 * np.array([r, c]) + 1)) ** 2).sum(axis=1)
                    order = np.argsort(d, kind="stable")[:256]
                    # the segments stay in the fine cells of this square: march there only
                    corner2 = 2 * np.array([r0 * k, c0 * k])
                    skip, skip_t = pad_blocked(fine_cs[r0 * k : (rc + radius + 1) * k, c0 * k : (cc + radius + 1) * k])
                    a2 = np.repeat(2 * np.array([[r, c]]) + 1 - corner2, len(order), axis=0)
                    free = segments_free_doubled(skip, skip_t, a2, centres2[order] - corner2)
                    if free.any():
                        out[i], ok[i] = local[order[int(np.argmax(free))]], True
                radius *= 2
        return out, ok


def make_coarse(ws: Workspace, k: int) -> CoarsePlan:
    """The coarse workspace of ``ws`` for factor ``k`` (its depot: the start's anchor)."""
    grid_c = coarse_grid(ws.grid, k)
    cspace_all = downsample_all(ws.cspace, k)
    if not cspace_all.any():
        raise ParamError(
            f"{ws.grid.source}: at a planning cell of {k * ws.grid.resolution_m:g} m the robot fits in no "
            f"planning cell; use a smaller cell_m")
    shell = CoarsePlan(k, ws, Workspace(grid_c, (0, 0), cspace_all, cspace_all, ws.robot_radius_m,
                                        np.zeros(cspace_all.shape, np.float32)))
    (depot,), (ok,) = shell.anchors(np.asarray(ws.depot_rc)[None])
    if not ok:
        raise ParamError(
            f"{ws.grid.source}: the start {ws.depot_xy} sees no planning cell of {shell.cell_m:g} m "
            f"in a straight line; use a smaller cell_m")
    depot = (int(depot[0]), int(depot[1]))
    reachable = component_of(grid_c.free, depot)
    cspace = component_of(cspace_all, depot)
    distance = distance_to_wall_m(grid_c)
    targets, sight = reachable & downsample_all(ws.targets, k), downsample_all(ws.sight_free, k)
    for array in (reachable, cspace, distance, targets, sight):
        array.setflags(write=False)
    # no clean-up of its own: the fine certificate judges the raw map
    return CoarsePlan(k, ws, Workspace(grid_c, depot, reachable, cspace, ws.robot_radius_m, distance, targets, sight))


# --- distances through the planning grid ----------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class CoarseGeodesic:
    """Path lengths between fine points routed on the planning grid (``GeodesicResult``-like):
    ``lengths_px`` in *fine* cells, ``path(i, j)`` a fine continuous (row, col) polyline."""

    lengths_px: np.ndarray
    points_rc: np.ndarray
    coarse: object  # GeodesicResult on the coarse cspace, over the anchors
    anchor_of: np.ndarray  # point -> index into coarse.points_rc
    factor: int
    exact: bool = False
    n_corners: int = 0
    fallback: tuple = ()

    def path(self, i: int, j: int) -> np.ndarray:
        a, b = int(self.anchor_of[i]), int(self.anchor_of[j])
        start = self.points_rc[i] + 0.5
        end = self.points_rc[j] + 0.5
        middle = self.coarse.path(a, b) * self.factor if a != b else \
            (self.coarse.points_rc[a:a + 1] + 0.5) * self.factor
        poly = np.vstack([start[None], middle, end[None]])
        keep = np.ones(len(poly), dtype=bool)
        keep[1:] = np.any(np.abs(np.diff(poly, axis=0)) > 1e-12, axis=1)
        return poly[keep]


def coarse_distances(cp: CoarsePlan, points_rc: np.ndarray, anchors_rc: np.ndarray) -> CoarseGeodesic:
    """Lengths (fine cells) of polylines point -> anchor centre -> coarse geodesic -> anchor
    centre -> point, for every pair."""
    from gridplan.geodesic import distance_matrix

    points_rc = np.asarray(points_rc, dtype=np.int64)
    uniq, anchor_of = np.unique(np.asarray(anchors_rc, dtype=np.int64), axis=0, return_inverse=True)
    anchor_of = anchor_of.ravel()
    geo = distance_matrix(np.asarray(cp.coarse.cspace), uniq)
    seg = np.linalg.norm(points_rc + 0.5 - cp.centre_fine(uniq[anchor_of]), axis=1)
    lengths = seg[:, None] + geo.lengths_px[anchor_of][:, anchor_of] * cp.factor + seg[None, :]
    np.fill_diagonal(lengths, 0.0)
    return CoarseGeodesic(lengths, points_rc, geo, anchor_of, cp.factor, False, geo.n_corners, geo.fallback)


# --- memory budget --------------------------------------------------------------------------

# bytes per cell of the map's own grid (workspace, certificate, repair), per cell of the planning
# grid (placement, distances) and per offset-table entry; fitted to bench/scale.py (RESULTS.md)
_BYTES_PER_FINE_CELL = 40.0
_BYTES_PER_PLAN_CELL = 80.0
_BYTES_PER_TABLE_ENTRY = 10.0
_BASE_BYTES = 0.6 * GIB
# a batch of visibility windows (2R+1)^2 per viewpoint: the bool windows, their packed words and
# the exact completion's copy; placement pads its batches to 64 viewpoints (issue 30: not fitted)
_BYTES_PER_WINDOW_CELL = 3.0
WINDOW_BATCH = 64
# routing: per seed and point the SOM's rings (2 neurons a point), its vmapped scores and the
# seed's routes (issue 30: not fitted); per pair of points the path lengths and routing at once:
# the geodesic's trees and matrices, the cost matrix, neighbour lists (the 400 m floor's 8149
# guards: 3.6 GiB above the cell terms); and the free area a guard takes, per range squared, to
# guess the guards before placement (generated offices: 0.73-0.77; cluttered scans take more
# guards, with small n^2)
_BYTES_PER_SEED_POINT = 400.0
_BYTES_PER_POINT_PAIR = 60.0
GUARD_AREA_PER_RANGE2 = 0.7


def estimate_memory_bytes(shape, range_px: float, factor: int = 1, batch: int = WINDOW_BATCH,
                          n_guards: float = 0.0) -> float:
    """Rough peak memory of a plan on a map of ``shape`` cells at ``range_px`` (map cells),
    planning at ``factor``: per-cell arrays of the map and of the planning grid, the exact
    offset table (about pi R^2 offsets x 1.5 R crossed cells) of the placement's range, a
    ``batch`` of visibility windows at the map's range (repair) and at the planning grid's
    (placement; the certificate's shadow casting needs one window and its O(R^2) intervals),
    and the path lengths and routes of ``n_guards`` guards (a guess before placement)."""
    def table(R):
        return math.pi * R * R * (1.5 * R + 2) * _BYTES_PER_TABLE_ENTRY

    def windows(R):
        return batch * (2 * R + 1) ** 2 * _BYTES_PER_WINDOW_CELL

    n = float(shape[0]) * float(shape[1])
    R = math.floor(range_px)
    tables = table(math.floor(range_px / factor)) + windows(R) + (windows(R // factor) if factor > 1 else 0.0)
    return (_BASE_BYTES + _BYTES_PER_FINE_CELL * n + _BYTES_PER_PLAN_CELL * n / (factor * factor) + tables
            + _BYTES_PER_POINT_PAIR * float(n_guards) ** 2)


def check_routing_memory(n_points: int, seeds: int, budget_gib: float | None, robots: int = 1) -> float:
    """The estimated memory in GiB of the path lengths between ``n_points`` points (docks and
    guards) and of routing ``seeds`` over them; ``ParamError`` naming the figure when it exceeds
    ``budget_gib`` (None: no check). The plan checks it once the guards are placed, before the
    path lengths start, and again for the seeds each routing runs.

    >>> round(check_routing_memory(200, 16, 8.0), 4)
    0.0034
    """
    need = (float(seeds) * (n_points + robots) * _BYTES_PER_SEED_POINT
            + float(n_points) ** 2 * _BYTES_PER_POINT_PAIR) / GIB
    if budget_gib is not None and need > budget_gib:
        raise ParamError(
            f"routing {seeds} seeds over {n_points} points needs about {need:.1f} GiB (with their path "
            f"lengths), more than memory_budget_gib={budget_gib:g}; use fewer routings (--routings), a longer "
            f"range (fewer guards), or raise memory_budget_gib")
    return need


def check_memory(shape, range_px: float, factor: int, budget_gib: float | None, source: str = "map",
                 n_guards: float = 0.0) -> float:
    """The estimate in GiB; ``ParamError`` when it exceeds ``budget_gib`` (None: no check)."""
    need = estimate_memory_bytes(shape, range_px, factor, n_guards=n_guards) / GIB
    if budget_gib is not None and need > budget_gib:
        H, W = shape
        raise ParamError(
            f"{source}: a {W}x{H}-cell map ({H * W / 1e6:.1f} M cells) at range {range_px:g} cells needs about "
            f"{need:.1f} GiB, more than memory_budget_gib={budget_gib:g}; raise memory_budget_gib, or plan "
            f"on a coarser grid (cell_m / --cell; the certificate still uses the map's resolution), or "
            f"use a lower-resolution map")
    return need


# --- placement on the planning grid, certificate and repair on the map's own -----------------

class _RepairState(WindowGeometry):
    """What ``repair`` reads of a ``CoverState``, without the map-sized coverage of all targets."""

    def __init__(self, workspace: Workspace, range_px: float, guards, windows):
        super().__init__(workspace, range_px)
        self.guards = [(int(r), int(c)) for r, c in guards]
        self.windows = list(windows)


def place_coarse(cp: CoarsePlan, *, range_m: float, method: str, seed: int, params=None, coverage: float = 1.0):
    """Guards placed on the planning grid, mapped to the map's cells, certified exactly and
    repaired there. Returns ``(Placement, anchors_rc)``: the fine placement (guards in the fine
    configuration space) and, per guard, its coarse anchor (``ok`` False where none)."""
    from gridplan.placement import place
    from gridplan.placement._place import certify_and_repair
    from gridplan.placement.result import Placement

    fine = cp.fine
    coarse_pl = place(cp.coarse, range_m=range_m, method=method, seed=seed, params=params, coverage=coverage)
    phase_s = {f"plan_{k}": v for k, v in coarse_pl.phase_s.items()}
    range_px = min(float(range_m) / fine.grid.resolution_m, coarse_pl.range_px * cp.factor)
    guards = cp.to_fine(coarse_pl.guards_rc)
    repair_state = _RepairState(fine, range_px, guards, [])
    rng = np.random.default_rng([seed, 1])
    k = getattr(coarse_pl.params, "k", 50)
    done = certify_and_repair(repair_state, fine, range_px, rng, k, coverage)
    phase_s.update(done.phase_s)
    all_guards = done.guards_rc
    n_repair = done.n_repair
    log.info("planning cell %g m: %d guards; the fine certificate and repair added %d guards",
             cp.cell_m, len(guards), n_repair)
    anchors = np.vstack([np.asarray(coarse_pl.guards_rc, np.int64).reshape(-1, 2),
                         np.zeros((n_repair, 2), np.int64)])
    ok = np.ones(len(all_guards), dtype=bool)
    if n_repair:
        anchors[len(guards):], ok[len(guards):] = cp.anchors(all_guards[len(guards):])
    placement = Placement(
        guards_rc=all_guards,
        guards_xy=fine.grid.cell_to_world(all_guards).reshape(-1, 2),
        coverage_fraction=done.fraction,
        n_targets=done.n_targets,
        unobservable_rc=done.unobservable_rc,
        n_unreachable=fine.n_unreachable_free,
        method=coarse_pl.method,
        params=coarse_pl.params,
        range_m=float(range_m),
        range_px=range_px,
        seed=coarse_pl.seed,
        n_repair_guards=coarse_pl.n_repair_guards + n_repair,
        n_pruned_guards=coarse_pl.n_pruned_guards,
        phase_s=phase_s,
        coverage_target=coarse_pl.coverage_target,
        raw_fraction=done.raw_fraction,
        n_raw_targets=fine.n_raw_targets,
        raw_unseen_rc=done.raw_unseen_rc,
    )
    return placement, anchors, ok
