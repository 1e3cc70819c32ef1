"""``plan``: the whole pipeline, map -> guards -> geodesic distances -> MinMax routes.

>>> import numpy as np, gridplan
>>> from gridplan.params import PlanParams
>>> room = gridplan.GridMap.from_array(np.pad(np.ones((40, 60), bool), 1), resolution_m=0.1)
>>> p = plan(room, PlanParams(range_m=2.0, robots=2, routings=2))
>>> p.coverage_fraction, len(p.robots)
(1.0, 2)
"""
from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path

import numpy as np

from gridplan.alerts import plan_warnings
from gridplan.cleanup import map_cleanup
from gridplan.coarse import (GUARD_AREA_PER_RANGE2, CoarseGeodesic, CoarsePlan, check_memory, check_routing_memory,
                             coarse_distances, make_coarse, place_coarse, planning_factor)
from gridplan.compile_cache import compile_seconds, enable_default
from gridplan.errors import GridplanError
from gridplan.geodesic import distance_matrix
from gridplan.limits import check_sizes, clamp_range_m, idle_note, pad_result, range_note, routed_robots
from gridplan.maps import GridMap, default_map_path, load_map
from gridplan.params import PlanParams
from gridplan.placement import place
from gridplan.regions import region_summary
from gridplan.result import SCHEMA, Plan, RobotRoute, RunRecord  # noqa: F401  (also importable from here)
from gridplan.routing import mission_costs, mission_time_s, solve_minmax
from gridplan.routing.params import RoutingParams
from gridplan.workspace import Workspace, make_workspace
from gridplan.zones import load_zones, zones_summary

log = logging.getLogger(__name__)


def _resolve_map(map_or_path, params: PlanParams) -> GridMap:
    if isinstance(map_or_path, GridMap):
        return map_or_path
    path = default_map_path() if map_or_path is None else Path(map_or_path)
    return load_map(path, resolution_m=params.map.resolution_m,
                    free_threshold=params.map.free_threshold)


def _route_path(geo, closed: list[int]) -> np.ndarray:
    """Concatenate the geodesic polylines (row, col) along a closed list of point indices."""
    pieces = [geo.path(a, b) for a, b in zip(closed[:-1], closed[1:])]
    if not pieces:
        return np.zeros((0, 2))
    return np.concatenate([pieces[0]] + [p[1:] for p in pieces[1:]], axis=0)


def _to_world(grid: GridMap, poly_rc: np.ndarray) -> np.ndarray:
    """Continuous (row, col) -> world (x, y): the inverse of the cell-centre convention."""
    x0, y0, _ = grid.origin
    H = grid.shape[0]
    return np.stack([x0 + poly_rc[:, 1] * grid.resolution_m,
                     y0 + (H - poly_rc[:, 0]) * grid.resolution_m], axis=1)


def polyline_length(poly: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()) if len(poly) > 1 else 0.0


def _map_summary(grid: GridMap, ws: Workspace, n_unobservable: int) -> dict:
    return {
        "source": str(grid.source),
        "width_px": int(grid.shape[1]),
        "height_px": int(grid.shape[0]),
        "resolution_m": float(grid.resolution_m),
        "origin": [float(v) for v in grid.origin],
        "free_cells": int(grid.free.sum()),
        "reachable_cells": int(ws.n_reachable),
        "unreachable_free_cells": int(ws.n_unreachable_free),
        "unobservable_cells": int(n_unobservable),
        "cspace_cells": int(ws.cspace.sum()),
        "cleanup": cleanup_summary(ws),
        "region": region_summary(ws.regions, ws.depot_rc),
    }


def objective_summary(params: PlanParams, result) -> dict:
    """plan.json ``objective``: what the routes minimise, with the bound and the paper's
    figure in its unit under a time objective."""
    if params.speed_mps is None:
        return {"kind": "length", "unit": "m"}
    return {"kind": "time", "unit": "s", "speed_mps": float(params.speed_mps), "dwell_s": float(params.dwell_s),
            "lower_bound_s": float(result.lower_bound),
            "longest_paper_s": None if result.paper is None else float(result.paper.longest)}


def cleanup_summary(ws: Workspace) -> dict:
    """What the clean-up changed (plan.json ``map.cleanup``): its settings, the reachable free
    cells left out of the targets, the specks made transparent."""
    report = ws.cleanup.report() if ws.cleanup is not None else {"clean_m": 0.0, "speck_m2": 0.0, "specks": 0,
                                                                 "speck_cells_transparent": 0}
    return report | {"dropped_target_cells": int(ws.n_dropped_targets)}


@dataclasses.dataclass(frozen=True, eq=False)
class PlacedGuards:
    """One placement with its guard-to-guard path lengths: points ``0 .. n_docks - 1`` are the
    distinct starts (point 0 the depot), point ``n_docks + i`` is guard ``i``; robot ``r``
    starts at point ``robot_dock[r]``."""

    placement: object
    geodesic: object
    lengths_m: np.ndarray
    points_xy: np.ndarray
    placement_s: float
    distances_s: float
    n_docks: int = 1
    robot_dock: tuple[int, ...] | None = None


def dock_points(ws: Workspace, robots: int) -> tuple[list[tuple[int, int]], tuple[int, ...] | None]:
    """The distinct start cells (the depot first) and each robot's index among them (None:
    every robot starts at the depot)."""
    if ws.docks_rc is None:
        return [tuple(ws.depot_rc)], None
    cells = list(dict.fromkeys(ws.docks_rc))
    robot_dock = tuple(cells.index(rc) for rc in ws.docks_rc)
    if len(robot_dock) != robots:
        raise GridplanError(f"{len(robot_dock)} docks for {robots} robots")
    return cells, (None if len(cells) == 1 else robot_dock)


def prepare(map_or_path, params: PlanParams) -> tuple[GridMap, Workspace]:
    """Load the map (unless given one) and build the workspace of the start point.

    Refuses (``ParamError``) a map whose estimated memory exceeds ``params.memory_budget_gib``,
    before any heavy work (``gridplan.coarse.check_memory``)."""
    grid = _resolve_map(map_or_path, params)
    check_sizes(grid, params)
    memory_estimate_gib(grid, params, check=True)
    return grid, make_workspace(grid, depot_xy=params.start_xy, robot_radius_m=params.robot_radius_m,
                                cleanup=map_cleanup(grid, params), zones=load_zones(grid, params.zones),
                                outside=params.map.outside)


def memory_estimate_gib(grid: GridMap, params: PlanParams, *, check: bool = False) -> float:
    """The plan's estimated peak memory in GiB on ``grid`` (``gridplan.coarse.estimate_memory_bytes``
    at the planning cell ``params`` gives); with ``check``, ``ParamError`` when it exceeds
    ``params.memory_budget_gib``."""
    factor = planning_factor(grid.shape, grid.resolution_m, params.cell_m, params.max_cells)
    range_px = min(params.range_m / grid.resolution_m, float(np.hypot(*grid.shape)))
    guards = float(grid.free.sum()) / (GUARD_AREA_PER_RANGE2 * range_px ** 2)     # a guess before placement
    return check_memory(grid.shape, range_px, factor, params.memory_budget_gib if check else None, str(grid.source),
                        n_guards=guards)


def planning_grid(ws: Workspace, params: PlanParams) -> CoarsePlan | None:
    """The coarser planning grid of ``params.cell_m`` / ``max_cells``, or None for the map's own."""
    factor = planning_factor(ws.grid.shape, ws.grid.resolution_m, params.cell_m, params.max_cells)
    return make_coarse(ws, factor) if factor > 1 else None


def place_guards(ws: Workspace, params: PlanParams, seed: int, planning: CoarsePlan | None = None) -> PlacedGuards:
    """Certified guards for one placement seed, and the path lengths between them.

    With a ``planning`` grid (``planning_grid``): placed and routed there, certified and
    repaired at the map's resolution (``gridplan.coarse``)."""
    t0 = time.perf_counter()
    geo = None
    if planning is None:
        placement = place(ws, range_m=params.range_m, method=params.method, seed=seed,
                          params=params.placement_params, coverage=params.coverage)
    else:
        placement, anchors, ok = place_coarse(planning, range_m=params.range_m, method=params.method,
                                              seed=seed, params=params.placement_params,
                                              coverage=params.coverage)
    t1 = time.perf_counter()
    docks_rc, robot_dock = dock_points(ws, params.robots)
    docks_rc = np.asarray(docks_rc, np.int64).reshape(-1, 2)
    points_rc = np.vstack([docks_rc, placement.guards_rc])
    n_points = len(points_rc)     # checked before the path lengths start, and again in route_guards
    check_routing_memory(n_points, params.routings, params.memory_budget_gib, min(params.robots, n_points))
    if planning is not None:
        dock_anchors, dock_ok = planning.anchors(docks_rc[1:])
        if ok.all() and dock_ok.all():
            anchors_all = np.vstack([np.asarray(planning.coarse.depot_rc)[None], dock_anchors, anchors])
            geo = coarse_distances(planning, points_rc, anchors_all)
        else:
            log.warning("%d repair guards see no planning cell in a straight line: distances at the "
                        "map's resolution", int((~ok).sum()))
    if geo is None:
        geo = distance_matrix(ws.cspace, points_rc)
    lengths_m = geo.lengths_px * ws.grid.resolution_m
    n_docks = len(docks_rc)
    unreachable = np.flatnonzero(~np.isfinite(lengths_m[0]))
    if len(unreachable):
        g = int(unreachable[0]) - n_docks
        raise GridplanError(f"guard {g} at cell {tuple(placement.guards_rc[g])} is not reachable from the start")
    docks_xy = np.array([ws.grid.cell_to_world(rc) for rc in docks_rc], np.float64).reshape(-1, 2)
    points_xy = np.vstack([docks_xy, placement.guards_xy])
    return PlacedGuards(placement, geo, lengths_m, points_xy, t1 - t0, time.perf_counter() - t1,
                        n_docks, robot_dock)


def route_guards(placed: PlacedGuards, robots: int, routing_seeds, params: PlanParams):
    """MinMax routes for ``robots`` robots over the placed guards, all routing seeds batched,
    in the objective's unit (metres, or seconds with ``params.speed_mps``)."""
    share_s = None if params.time_limit_s is None else params.time_limit_s / params.placements
    routing = RoutingParams(som=params.som, local_search=params.local_search, route_first=params.route_first,
                            search=params.search, time_limit_s=share_s)
    costs = mission_costs(placed.lengths_m, speed_mps=params.speed_mps, dwell_s=params.dwell_s,
                          docks=range(placed.n_docks))
    # robots beyond the guards stay at their docks, unrouted (gridplan.limits)
    n_guards = placed.placement.n_guards
    chosen = routed_robots(placed.robot_dock, robots, n_guards)
    check_routing_memory(len(placed.points_xy), len(tuple(routing_seeds)), params.memory_budget_gib, len(chosen))
    docks = (0,) * robots if placed.robot_dock is None else tuple(placed.robot_dock)
    depot = 0 if placed.robot_dock is None else [docks[r] for r in chosen]
    result = solve_minmax(placed.points_xy, depot=depot, m=len(chosen), seeds=tuple(routing_seeds),
                          distances=costs, params=routing)
    if robots <= n_guards:
        return result
    result = pad_result(result, chosen, robots, docks)
    return dataclasses.replace(result, note=idle_note(result.idle_robots, n_guards, placed.robot_dock is not None))


def plan(map_or_path=None, params: PlanParams | None = None, *, progress: bool = False) -> Plan:
    """Plan an inspection: certified guards and MinMax routes, best of the seeds.

    ``map_or_path``: a ``GridMap``, a map file, or None for the project's default map.
    Runs ``params.placements`` placement seeds, each with ``params.routings`` routing seeds
    in one batched call, and keeps the plan with the shortest longest route.
    """
    params = params or PlanParams()
    enable_default()                      # the persistent compilation cache (gridplan.compile_cache)
    compiled_before = compile_seconds()
    start = time.perf_counter()
    given = params
    grid, ws = prepare(map_or_path, params)
    params = params.replace(range_m=clamp_range_m(params.range_m, grid.shape, grid.resolution_m))
    planning = planning_grid(ws, params)
    timings = {"map_s": time.perf_counter() - start, "placement_s": 0.0, "distances_s": 0.0, "routing_s": 0.0}
    routing_seeds = tuple(params.seed + j for j in range(params.routings))
    timed = params.speed_mps is not None

    best = None
    runs: list[RunRecord] = []
    seeds = range(params.seed, params.seed + params.placements)
    ordered = seeds
    if progress:        # tqdm's import (~40 ms of start-up) only for a progress bar
        from tqdm.auto import tqdm

        ordered = tqdm(seeds, desc="placements", unit="placement", leave=False)
    for p_seed in ordered:
        placed = place_guards(ws, params, p_seed, planning)
        t0 = time.perf_counter()
        result = route_guards(placed, params.robots, routing_seeds, params)
        timings["routing_s"] += time.perf_counter() - t0
        for phase, seconds in result.timings_s.items():      # how routing's time was spent
            if phase != "total":
                timings[f"routing_{phase}_s"] = timings.get(f"routing_{phase}_s", 0.0) + seconds
        timings["placement_s"] += placed.placement_s
        timings["distances_s"] += placed.distances_s
        papers = [] if result.paper is None else result.paper.per_seed_longest.tolist()
        for r_seed, paper, longest in zip(result.seeds, papers,   # the seeds run
                                          result.per_seed_longest.tolist()):
            figures = (None, None, paper, longest) if timed else (paper, longest)
            runs.append(RunRecord(p_seed, r_seed, placed.placement.n_guards, *figures))
        if best is None or result.longest < best[2].longest - 1e-9:
            best = (p_seed, placed, result)

    p_seed, placed, result = best
    placement = placed.placement
    t0 = time.perf_counter()
    robots = []
    idle_paths = {}     # an idle robot's path: its dock alone, made once per dock
    for dock, route in zip(result.docks, result.routes):
        if not route and dock in idle_paths:
            robots.append(idle_paths[dock])     # frozen: shared
            continue
        path_xy = _to_world(grid, _route_path(placed.geodesic, [dock, *route, dock]))
        length_m = polyline_length(path_xy)
        time_s = (mission_time_s(length_m, len(route), speed_mps=params.speed_mps, dwell_s=params.dwell_s)
                  if timed else None)
        dock_xy = None if placed.robot_dock is None else tuple(float(v) for v in placed.points_xy[dock])
        robots.append(RobotRoute(tuple(int(i) - placed.n_docks for i in route), path_xy, length_m, time_s, dock_xy))
        if not route:
            idle_paths[dock] = robots[-1]
    timings["paths_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - start
    timings["compile_s"] = compile_seconds() - compiled_before   # JAX compilations, inside the stages' times
    certificate = {
        "fraction": float(placement.coverage_fraction),
        "target": float(placement.coverage_target),
        "observable_cells": int(placement.n_observable),
        "unobservable_cells": int(placement.n_unobservable),
        "reachable_cells": int(placement.n_targets),
        "raw_fraction": float(placement.raw_fraction),
        "raw_reachable_cells": int(placement.n_raw_targets),
        "raw_unseen_cells": int(len(placement.raw_unseen_rc)),
        "method": "exact centre-to-centre segment test (gridplan.certify)",
        "resolution_m": float(grid.resolution_m),
        "range_px": float(placement.range_px),
    }
    summary = _map_summary(grid, ws, placement.n_unobservable)
    summary["memory_estimate_gib"] = round(memory_estimate_gib(grid, params), 3)
    if grid.origin[2] != 0.0:     # stored, not applied (gridplan.maps.yaw_warning)
        summary["yaw_rad"] = float(grid.origin[2])
    if params.range_m < given.range_m:
        summary["range_clamped_m"] = {"given": float(given.range_m), "used": float(params.range_m)}
    coarse_routes = isinstance(placed.geodesic, CoarseGeodesic)
    summary["planning"] = {
        "cell_m": float(planning.cell_m if planning is not None else grid.resolution_m),
        "factor": int(planning.factor if planning is not None else 1),
        "routes": ("lengths of collision-free polylines through the planning grid "
                   f"({planning.cell_m:g} m cells, free only where all map cells are free)"
                   if coarse_routes else "lengths of collision-free polylines at the map's resolution"),
        "certificate": "exact, at the map's resolution, repaired there",
    }
    zones = None if ws.zones is None else zones_summary(ws)
    warnings = plan_warnings(summary, certificate, zones)
    for line in warnings:
        log.warning("%s: %s", grid.source, line)
    return Plan(
        map_summary=summary,
        start_xy=(float(ws.depot_xy[0]), float(ws.depot_xy[1])),
        guards_rc=placement.guards_rc,
        guards_xy=placement.guards_xy,
        robots=tuple(robots),
        lower_bound_m=None if timed else float(result.lower_bound),
        lower_bound_kind=result.lower_bound_kind,
        longest_paper_m=None if timed or result.paper is None else float(result.paper.longest),
        objective=objective_summary(params, result),
        certificate=certificate,
        # routing_seed: the best SOM seed; routes_from says whether its polished routes or the
        # route-first constructor's (seed-free) routes were kept
        seeds={"seed": params.seed, "placement_seed": int(p_seed),
               "routing_seed": None if result.best_seed is None else int(result.best_seed),
               "routes_from": result.constructor,
               "placement_seeds": list(seeds), "routing_seeds": list(routing_seeds)},
        params=given.to_dict(),
        timings_s={k: round(v, 4) for k, v in timings.items()},
        runs=tuple(runs),
        note=_with_budget_note("; ".join(n for n in (result.note, range_note(given.range_m, params.range_m)) if n),
                               result.stopped_by, params.time_limit_s),
        routing={"time_limit_s": params.time_limit_s, "stopped_by": result.stopped_by,
                 "search_iterations": int(result.search_iterations)},
        grid=grid,
        raw_unseen_rc=placement.raw_unseen_rc,
        workspace=ws,
        zones=zones,
        warnings=warnings,
    )


def _with_budget_note(note: str, stopped_by: str, time_limit_s) -> str:
    """The routing note, and when the time budget ended the search, that it did."""
    if stopped_by != "budget":
        return note
    budget = (f"the routing time limit ({time_limit_s:g} s) ended the search: another run or machine "
              "may give other routes")
    return f"{note}; {budget}" if note else budget
