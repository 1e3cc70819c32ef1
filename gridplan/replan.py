"""``replan``: a plan's remaining sensing locations re-planned from where the robots are (ours).

From a saved plan and the mission's progress (``gridplan.progress``): the done guards' view is
seen; the remaining guards that add nothing to it are dropped (``gridplan.covered``); every
available robot gets an open route from its current position to its own dock, MinMax over
the robots in the plan's objective (metres, or mission time with a speed;
``gridplan.routing.open_routes``). Blocked rectangles from the progress are taken out of the
space robots drive in. The result is a ``Plan`` with plan.json's ``replan`` section; a robot's
path starts at its position and ends at its dock; an unavailable robot keeps no route.

Guards no available robot can reach (cut off by blocked cells) are bad input unless
``skip_unreachable``: then they are listed in ``replan.unreachable``, a warning is logged, the
rest is planned and the certificate says what is left unseen.

>>> import numpy as np, gridplan
>>> from gridplan.params import PlanParams
>>> room = gridplan.GridMap.from_array(np.pad(np.ones((20, 60), bool), 1), resolution_m=0.1)
>>> p = gridplan.plan(room, PlanParams(range_m=1.0, robots=2, routings=2))
>>> q = replan(p, {"robots": [{"robot": 1, "done": 2, "available": False}]})
>>> q.robots[0].guards, q.coverage_fraction
((), 1.0)
"""
from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path

import numpy as np

from gridplan.certify import certify
from gridplan.compile_cache import compile_seconds, enable_default
from gridplan.covered import needed_guards
from gridplan.errors import ParamError
from gridplan.geodesic import distance_matrix
from gridplan.params import PlanParams
from gridplan.cleanup import map_cleanup
from gridplan.maps import load_map
from gridplan.progress import Progress, read_progress
from gridplan.result import Plan, RobotRoute
from gridplan.workspace import make_workspace
from gridplan.routing import mission_costs, mission_time_s
from gridplan.routing.open_routes import solve_open
from gridplan.routing.params import RoutingParams

log = logging.getLogger(__name__)

LOWER_BOUND_KIND = "open_through"   # gridplan.routing.open_routes.open_lower_bound
ROUTINGS = 0        # SOM seeds of a re-plan by default: none (docs/decisions.md, re-planning)
KICKS = 100         # ruin-and-recreate rounds of a re-plan by default (gridplan.routing.open_routes)


def plan_params(plan: Plan) -> PlanParams:
    """The ``PlanParams`` a plan was made with (a plan from before the clean-up: the raw map)."""
    data = dict(plan.params)
    data["map"] = {"clean_m": 0.0, "speck_m2": 0.0} | dict(data.get("map") or {})
    return PlanParams.from_dict(data, where="plan params")


def _load(plan) -> tuple[Plan, str]:
    if isinstance(plan, Plan):
        return plan, str(plan.map_summary.get("source", "<plan>"))
    return Plan.load(plan), str(Path(plan))


def _workspace(plan: Plan, params: PlanParams):
    """The plan's map and workspace: its own, or made again from plan.json's map source."""
    if plan.workspace is not None:
        return plan.workspace.grid, plan.workspace
    grid = plan.grid if plan.grid is not None else load_map(
        plan.map_summary["source"], resolution_m=params.map.resolution_m, free_threshold=params.map.free_threshold)
    ws = make_workspace(grid, depot_xy=params.start_xy, robot_radius_m=params.robot_radius_m,
                        cleanup=map_cleanup(grid, params))
    if grid.shape != (plan.map_summary["height_px"], plan.map_summary["width_px"]):
        raise ParamError(f"{grid.source}: the map is {grid.shape[1]}x{grid.shape[0]} px, the plan's was "
                         f"{plan.map_summary['width_px']}x{plan.map_summary['height_px']}")
    return grid, ws


def blocked_mask(grid, rectangles) -> np.ndarray:
    """Cells whose centre lies in one of the ``(x0, y0, x1, y1)`` rectangles (metres)."""
    mask = np.zeros(grid.shape, bool)
    H, W = grid.shape
    x0, y0, _ = grid.origin
    res = grid.resolution_m
    for ax, ay, bx, by in rectangles:
        c0, c1 = int(np.ceil((ax - x0) / res - 0.5)), int(np.floor((bx - x0) / res - 0.5))
        r0, r1 = int(np.ceil(H - 0.5 - (by - y0) / res)), int(np.floor(H - 0.5 - (ay - y0) / res))
        mask[max(r0, 0):max(r1 + 1, 0), max(c0, 0):max(c1 + 1, 0)] = True
    return mask


def _cell(grid, drive, xy, what: str, snap_px: int) -> tuple[int, int]:
    """The cell robots can drive on for a position: its own, or the nearest within ``snap_px``."""
    rc = grid.world_to_cell(np.asarray(xy, float))
    r, c = int(rc[0]), int(rc[1])
    at = f"{what} ({xy[0]:g}, {xy[1]:g})"
    if not grid.contains(rc):
        raise ParamError(f"{at} is off the {grid.shape[1]}x{grid.shape[0]} map")
    if not grid.free[r, c]:
        raise ParamError(f"{at} is in a wall (cell {r}, {c} is not free)")
    if drive[r, c]:
        return r, c
    r0, c0 = max(r - snap_px, 0), max(c - snap_px, 0)
    near = np.argwhere(drive[r0:r + snap_px + 1, c0:c + snap_px + 1]) + (r0, c0)
    if not len(near):
        raise ParamError(f"{at} is not where robots can drive (cell {r}, {c}: too near a wall, blocked or "
                         "cut off from the plan's start)")
    k = int(np.argmin(np.hypot(*(near - (r, c)).T)))
    return int(near[k, 0]), int(near[k, 1])


def _positions(plan: Plan, prog: Progress, grid, ws, drive, robots):
    """Each robot's current cell and its dock cell."""
    snap_px = int(np.ceil(ws.robot_radius_m / grid.resolution_m)) + 1
    docks_rc = ws.docks_rc or (tuple(ws.depot_rc),) * len(plan.robots)
    starts, ends = [], []
    for k in robots:
        state, route = prog.robots[k], plan.robots[k]
        end = _cell(grid, drive, grid.cell_to_world(docks_rc[k]), f"robot {k + 1}'s dock", snap_px)
        if state.at_xy is not None:
            start = _cell(grid, drive, state.at_xy, f"robot {k + 1} at", snap_px)
        elif state.at_guard is not None:
            xy = grid.cell_to_world(plan.guards_rc[state.at_guard])      # the cell's centre, exactly
            start = _cell(grid, drive, xy, f"robot {k + 1} at guard {state.at_guard}", snap_px)
        elif state.at_dock or len(route.path_xy) == 0:
            start = end
        else:
            start = _cell(grid, drive, route.path_xy[0], f"robot {k + 1}'s route start", snap_px)
        starts.append(start)
        ends.append(end)
    return starts, ends


def _groups(finite: np.ndarray, n_robots: int) -> list[list[int]]:
    """Robots whose starts are connected, grouped (the blocked cells may split the map)."""
    groups, left = [], list(range(n_robots))
    while left:
        group = [a for a in left if finite[left[0], a]]
        groups.append(group)
        left = [a for a in left if a not in group]
    return groups


@dataclasses.dataclass(frozen=True, eq=False)
class ReplanProblem:
    """The open routing problem of a re-plan. Points of ``geodesic`` / ``costs`` (the
    objective's unit): the available robots' positions ``0 .. n-1``, their docks ``n .. 2n-1``,
    then the guards ``keep`` (ids); ``available[a]``: the robot (0-based) of position ``a``;
    ``reachable[a, j]``: robot ``a`` can reach ``keep[j]``; ``seen``: the target cells the done
    and kept guards see."""

    plan: Plan
    params: PlanParams
    progress: Progress
    origin: str
    grid: object
    workspace: object
    done: list[int]
    covered: list[int]
    keep: list[int]
    unreachable: list[int]
    available: list[int]
    starts_rc: list[tuple[int, int]]
    geodesic: object
    costs: np.ndarray
    reachable: np.ndarray
    seen: np.ndarray
    timings_s: dict


def open_problem(plan, progress, params: PlanParams | None = None, *,
                 skip_unreachable: bool = False) -> ReplanProblem:
    """Everything :func:`replan` routes: the guards still needed, the robots' cells, the
    collision-free costs between them; bad input raises ``ParamError`` (see the module text)."""
    start_t = time.perf_counter()
    plan, origin = _load(plan)
    params = params or plan_params(plan)
    prog = read_progress(progress, [r.guards for r in plan.robots], len(plan.guards_xy))
    grid, ws = _workspace(plan, params)
    timings = {"map_s": time.perf_counter() - start_t}

    t0 = time.perf_counter()
    done = sorted(set((plan.replan or {}).get("done", [])) | prog.done)
    todo = list(dict.fromkeys(g for r in plan.robots for g in r.guards if g not in set(done)))
    range_px = float(plan.certificate["range_px"])
    need = needed_guards(ws.sight_free, ws.targets, plan.guards_rc[done], plan.guards_rc[todo], range_px)
    keep, covered = [todo[i] for i in need.keep], [todo[i] for i in need.dropped]
    timings["covered_s"] = time.perf_counter() - t0

    available = [k for k, r in enumerate(prog.robots) if r.available]
    if not available:
        raise ParamError("no robot is available: every robot in the progress has available: false")
    t0 = time.perf_counter()
    drive = ws.cspace & ~blocked_mask(grid, prog.blocked_xy)
    starts, ends = _positions(plan, prog, grid, ws, drive, available)
    n = len(available)
    points_rc = np.array([*starts, *ends, *(tuple(plan.guards_rc[g]) for g in keep)], np.int64).reshape(-1, 2)
    geo = distance_matrix(drive, points_rc)
    lengths_m = geo.lengths_px * grid.resolution_m
    finite = np.isfinite(lengths_m)
    for a, k in enumerate(available):
        if not finite[a, n + a]:
            raise ParamError(f"robot {k + 1} at {tuple(round(float(v), 2) for v in grid.cell_to_world(starts[a]))} "
                             f"cannot reach its dock: blocked cells cut it off")
    reach = finite[:n, 2 * n:]
    unreachable = [keep[j] for j in np.flatnonzero(~reach.any(axis=0))]
    if unreachable and not skip_unreachable:
        raise ParamError(f"{len(unreachable)} remaining guards cannot be reached by an available robot (blocked "
                         f"cells cut them off): guards {', '.join(map(str, unreachable[:8]))}"
                         f"{' ...' if len(unreachable) > 8 else ''}; skip_unreachable (--skip-unreachable) "
                         "plans the rest")
    if unreachable:
        log.warning("replan: %d guards cannot be reached and are left out: %s", len(unreachable), unreachable)
    costs = mission_costs(lengths_m, speed_mps=params.speed_mps, dwell_s=params.dwell_s, docks=range(2 * n))
    timings["distances_s"] = time.perf_counter() - t0
    return ReplanProblem(plan, params, prog, origin, grid, ws, done, covered, keep, unreachable, available,
                         starts, geo, costs, reach, need.seen, timings)


def route_problem(problem: ReplanProblem, seeds, routing: RoutingParams,
                  kicks: int = KICKS) -> tuple[dict[int, list[int]], float]:
    """``({a: guard ids in order}, lower bound)``: MinMax open routes of the problem's robots,
    solved apart for each group of robots the blocked cells keep apart."""
    n = len(problem.available)
    finite = np.isfinite(problem.costs)
    xy = np.asarray(problem.grid.cell_to_world(problem.geodesic.points_rc), float).reshape(-1, 2)
    routes, bound = {}, 0.0
    for group in _groups(finite[:n, :n], n):
        guards = [2 * n + j for j in np.flatnonzero(problem.reachable[group[0]])]
        idx = [*group, *(n + a for a in group), *guards]
        g = len(group)
        res = solve_open(xy[idx], problem.costs[np.ix_(idx, idx)], range(g), range(g, 2 * g),
                         range(2 * g, len(idx)), seeds=tuple(seeds) or 0, params=routing, kicks=kicks,
                         kick_seed=problem.params.seed)
        bound = max(bound, res.lower_bound)
        for a, route in zip(group, res.routes):
            routes[a] = [problem.keep[idx[i] - 2 * n] for i in route]
    return routes, bound


def replan(plan, progress, params: PlanParams | None = None, *, routings: int = ROUTINGS, kicks: int = KICKS,
           skip_unreachable: bool = False) -> Plan:
    """Re-plan ``plan`` (a ``Plan`` or a plan folder) after ``progress`` (a ``Progress``, a
    mapping or a YAML/JSON file, ``gridplan.progress``). ``params``: the plan's own by default
    (``speed_mps``, ``dwell_s``, ``seed`` and the routing stages are used); ``routings`` SOM
    seeds from ``params.seed`` (0: no SOM, nor JAX; the routes built by insertion) and ``kicks``
    ruin-and-recreate rounds route the robots.
    Returns a ``Plan`` whose ``replan`` says what was done, dropped, unreachable, remaining."""
    enable_default()                      # the persistent compilation cache, as gridplan.plan
    compiled_before = compile_seconds()
    start_t = time.perf_counter()
    pb = open_problem(plan, progress, params, skip_unreachable=skip_unreachable)
    plan, params, grid, n = pb.plan, pb.params, pb.grid, len(pb.available)
    timings = dict(pb.timings_s)
    t0 = time.perf_counter()
    if isinstance(kicks, bool) or not isinstance(kicks, int) or kicks < 0:
        raise ParamError(f"kicks must be an integer >= 0, got {kicks!r}")
    seeds = tuple(params.seed + j for j in range(routings))
    routes, bound = route_problem(pb, seeds, RoutingParams(som=params.som, local_search=params.local_search,
                                                           route_first=params.route_first), kicks)
    timings["routing_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    timed = params.speed_mps is not None
    point_of = {g: 2 * n + j for j, g in enumerate(pb.keep)}
    robots = []
    for k, route in enumerate(plan.robots):
        if k not in pb.available:
            here = np.asarray(pb.progress.robots[k].at_xy or _unavailable_xy(plan, pb.progress, k), float)
            robots.append(RobotRoute((), np.vstack([here, here]), 0.0, 0.0 if timed else None, plan.docks_xy[k]))
            continue
        a = pb.available.index(k)
        path = _path_xy(grid, pb.geodesic, [a, *(point_of[g] for g in routes[a]), n + a])
        length_m = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        time_s = (mission_time_s(length_m, len(routes[a]), speed_mps=params.speed_mps, dwell_s=params.dwell_s)
                  if timed else None)
        robots.append(RobotRoute(tuple(routes[a]), path, length_m, time_s, plan.docks_xy[k]))
    timings["paths_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    visited = sorted(g for a in routes for g in routes[a])
    certificate, raw_unseen = _certificate(plan, grid, pb.workspace, pb.seen, plan.guards_rc[pb.done + visited],
                                           exact_raw=bool(pb.covered or pb.unreachable),
                                           range_px=float(plan.certificate["range_px"]))
    timings["certify_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - start_t
    timings["compile_s"] = compile_seconds() - compiled_before
    replan_info = {
        "from": pb.origin, "progress": pb.progress.data, "done": pb.done, "remaining": visited,
        "covered": pb.covered, "unreachable": pb.unreachable,
        "unavailable": [k + 1 for k in range(len(plan.robots)) if k not in pb.available],
        "starts": [{"robot": k + 1, "x": round(float(x), 4), "y": round(float(y), 4)}
                   for k, (x, y) in zip(pb.available, (grid.cell_to_world(rc) for rc in pb.starts_rc))],
    }
    note = (f"re-plan: {len(pb.done)} guards done, {len(pb.covered)} more seen by them, {len(visited)} to visit "
            f"by {n} robots" + (f"; {len(pb.unreachable)} unreachable guards left out" if pb.unreachable else ""))
    return Plan(
        map_summary=plan.map_summary, start_xy=plan.start_xy, guards_rc=plan.guards_rc, guards_xy=plan.guards_xy,
        robots=tuple(robots), lower_bound_m=None if timed else bound, longest_paper_m=None,
        certificate=certificate, seeds={"seed": params.seed, "routing_seeds": list(seeds), "kicks": kicks},
        params=params.to_dict(), timings_s={k: round(v, 4) for k, v in timings.items()}, runs=(), note=note,
        grid=grid, raw_unseen_rc=raw_unseen, workspace=pb.workspace, lower_bound_kind=LOWER_BOUND_KIND,
        objective=(_time_objective(params, bound) if timed else {"kind": "length", "unit": "m"}),
        replan=replan_info)


def _certificate(plan: Plan, grid, ws, seen: np.ndarray, guards_rc: np.ndarray, *, exact_raw: bool,
                 range_px: float) -> tuple[dict, np.ndarray | None]:
    """plan.json ``certificate`` of the re-plan: ``seen`` (the target cells the done and kept
    guards see, exact) over the plan's observable targets; certified again (``gridplan.certify``,
    on the targets and on the raw map) when guards were left out (``exact_raw``), else the
    plan's raw-map figures (the same guards). Also the raw map's unseen cells, where known."""
    target = plan.certificate.get("target", 1.0)
    if exact_raw:       # some guards are left out: what the others see, certified again
        seen = np.zeros(ws.targets.shape, bool)
        seen[ws.targets] = True
        seen[tuple(certify(ws.sight_free, ws.targets, guards_rc, range_px).unseen_rc.T)] = False
    n_seen = int((seen & ws.targets).sum())
    of = int(ws.targets.sum()) if target < 1.0 else int(plan.certificate.get("observable_cells", ws.targets.sum()))
    out = dict(plan.certificate) | {
        "fraction": n_seen / of if of else 1.0,
        "seen_by": "the done guards and the re-planned routes' guards (exact, gridplan.covered)"}
    if exact_raw:
        raw = certify(grid.free, ws.reachable, guards_rc, range_px)
        return out | {"raw_fraction": float(raw.fraction), "raw_unseen_cells": int(len(raw.unseen_rc))}, raw.unseen_rc
    if plan.raw_unseen_rc is not None:
        return out, plan.raw_unseen_rc
    return out, (np.zeros((0, 2), np.int64) if plan.certificate.get("raw_unseen_cells") == 0 else None)


def _path_xy(grid, geo, points) -> np.ndarray:
    """The world polyline (at least two points) through ``points`` of ``geo``: its pieces
    ``geo.path(i, j)`` joined, (row, col) corners to (x, y) as ``gridplan.plan`` does."""
    pieces = [geo.path(a, b) for a, b in zip(points[:-1], points[1:])]
    rc = np.concatenate([pieces[0]] + [p[1:] for p in pieces[1:]], axis=0)
    x0, y0, _ = grid.origin
    xy = np.stack([x0 + rc[:, 1] * grid.resolution_m, y0 + (grid.shape[0] - rc[:, 0]) * grid.resolution_m], axis=1)
    return np.vstack([xy, xy]) if len(xy) == 1 else xy


def _unavailable_xy(plan: Plan, prog: Progress, k: int):
    """Where an unavailable robot stopped: its last done stop, or its route's start."""
    state = prog.robots[k]
    if state.at_guard is not None:
        return plan.guards_xy[state.at_guard]
    if state.at_dock or not len(plan.robots[k].path_xy):
        return plan.docks_xy[k]
    return plan.robots[k].path_xy[0]


def _time_objective(params: PlanParams, bound_s: float) -> dict:
    return {"kind": "time", "unit": "s", "speed_mps": float(params.speed_mps), "dwell_s": float(params.dwell_s),
            "lower_bound_s": float(bound_s), "longest_paper_s": None}


def summary(plan: Plan) -> str:
    """The re-plan's summary lines for the command line."""
    info = plan.replan
    unit_s = plan.objective.get("kind") == "time"
    lines = [f"replan     of {info['from']}: {len(info['done'])} guards done, {len(info['covered'])} more seen by "
             f"them, {len(info['remaining'])} to visit",
             f"coverage   {plan.coverage_fraction:.4f} certified (done + re-planned guards)"]
    if info["unreachable"]:
        lines.append(f"warning    {len(info['unreachable'])} unreachable guards left out: "
                     f"{', '.join(map(str, info['unreachable'][:12]))}")
    longest = f"{plan.longest_s / 60:.2f} min" if unit_s else f"{plan.longest_m:.2f} m"
    bound = f"{plan.lower_bound / 60:.2f} min" if unit_s else f"{plan.lower_bound:.2f} m"
    lines.append(f"longest    {longest}   lower bnd {bound}   gap {plan.gap:.1%}")
    for k, r in enumerate(plan.robots):
        if k + 1 in info["unavailable"]:
            lines.append(f"robot {k + 1:<4} unavailable")
            continue
        minutes = "" if r.time_s is None else f"  {r.time_s / 60:7.2f} min"
        x, y = r.path_xy[0]
        lines.append(f"robot {k + 1:<4} {r.length_m:8.2f} m  {len(r.guards):4d} stops{minutes}  from ({x:.2f}, {y:.2f})")
    lines.append("time       " + ", ".join(f"{k[:-2]} {v:.2f} s" for k, v in plan.timings_s.items()))
    return "\n".join(lines)
