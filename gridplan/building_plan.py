"""``plan_building``: one inspection plan for every floor of a building, robots shared by all.

Guards are placed and certified on each floor alone (``gridplan.plan.prepare`` and
``place_guards``, with the floor's starts and connector points as its docks, so that its
geodesic matrix holds them too). One cost matrix in seconds covers every floor's guards and the
starts: a pair's cost is its shortest way over a small graph whose edges are the geodesic legs
on each floor (at ``speed_mps``) between guards, starts and connector points, and the rides
between one connector's points on two floors (``time_s`` per floor travelled); the dwell is
added as in ``gridplan.routing.costs``. Shortest paths keep the matrix symmetric and the
triangle inequality, so ``solve_minmax`` optimises the longest mission time exactly (with
ceil(routings / floors) SOM seeds: the SOM is quadratic in the guards). With one start for
every robot the plan keeps the better of these routes and a greedy split of the robots by
floor (``gridplan.building_split``). Each route is then expanded back into legs: a floor, the
polyline driven there, the guards it stops at, and the connector taken at its end.

>>> import numpy as np
>>> from gridplan.building import Building, Connector, Floor
>>> from gridplan.maps import GridMap
>>> from gridplan.params import PlanParams
>>> hall = GridMap.from_array(np.pad(np.ones((30, 40), bool), 1), resolution_m=0.25)
>>> b = Building((Floor("g", hall), Floor("f1", hall)),
...              (Connector("lift", "lift", 20.0, {"g": (1.0, 1.0), "f1": (1.0, 1.0)}),), (("g", (2.0, 2.0)),))
>>> p = plan_building(b, PlanParams(range_m=3.0, robots=2, routings=2, speed_mps=0.5))
>>> [f.certificate["fraction"] for f in p.floors], sorted({leg.floor for r in p.robots for leg in r.legs})
([1.0, 1.0], ['f1', 'g'])
"""
from __future__ import annotations

import dataclasses
import logging
import time

import numpy as np

from gridplan.building import Building, cell_of, check_building, load_building, robot_starts
from gridplan.building_split import split_by_floor
from gridplan.compile_cache import compile_seconds, enable_default
from gridplan.errors import MapError, ParamError
from gridplan.maps import GridMap, load_map
from gridplan.params import PlanParams
from gridplan.plan import _map_summary, _to_world, place_guards, planning_grid, polyline_length, prepare
from gridplan.routing import solve_minmax
from gridplan.routing.params import RoutingParams

log = logging.getLogger(__name__)
BUILDING_SCHEMA = "gridplan.building/1"


@dataclasses.dataclass(frozen=True, eq=False)
class FloorPlan:
    """One floor's part: its map and workspace, certified guards (``guards_xy`` world metres,
    ``guards_rc`` cells), the certificate, and ``anchors``: each start and connector on it,
    ``label -> (x, y)`` (``"start"`` or the connector's name)."""

    name: str
    grid: GridMap
    workspace: object
    guards_rc: np.ndarray
    guards_xy: np.ndarray
    certificate: dict
    map_summary: dict
    anchors: dict


@dataclasses.dataclass(frozen=True)
class Leg:
    """A robot's time on one floor: ``path_xy`` (world metres, that floor's frame), the guards
    it stops at (indices into that floor's ``guards_xy``), then the ``connector`` taken to
    ``to_floor`` (None on the last leg, which ends at the robot's dock)."""

    floor: str
    path_xy: np.ndarray
    stops: tuple[int, ...]
    length_m: float
    connector: str | None = None
    to_floor: str | None = None
    ride_s: float = 0.0


@dataclasses.dataclass(frozen=True)
class BuildingRoute:
    """One robot's closed mission: its legs in order, from its start ``(floor, (x, y))`` back to
    it; ``time_s`` driving plus dwell plus rides."""

    legs: tuple[Leg, ...]
    start: tuple[str, tuple[float, float]]
    time_s: float

    @property
    def length_m(self) -> float:
        return float(sum(leg.length_m for leg in self.legs))

    @property
    def stops(self) -> int:
        return sum(len(leg.stops) for leg in self.legs)

    @property
    def ride_s(self) -> float:
        return float(sum(leg.ride_s for leg in self.legs))

    def time_per_floor_s(self, speed_mps: float, dwell_s: float) -> dict[str, float]:
        """Seconds spent driving and dwelling on each floor (rides not included)."""
        out: dict[str, float] = {}
        for leg in self.legs:
            out[leg.floor] = out.get(leg.floor, 0.0) + leg.length_m / speed_mps + len(leg.stops) * dwell_s
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class BuildingPlan:
    """The plan of a building: ``floors`` (one ``FloorPlan`` each, in the building's order),
    ``robots`` (one ``BuildingRoute`` each), the objective (always time: seconds), the routing's
    lower bound, seeds, params, timings and every placement seed's longest mission (``runs``)."""

    building: Building
    floors: tuple[FloorPlan, ...]
    robots: tuple[BuildingRoute, ...]
    objective: dict
    lower_bound_s: float
    lower_bound_kind: str
    seeds: dict
    params: dict
    timings_s: dict
    runs: tuple[dict, ...]
    note: str = ""
    routing_longest_s: float | None = None     # the routing's own figure over the cost matrix

    @property
    def longest_s(self) -> float:
        return max(r.time_s for r in self.robots)

    @property
    def total_s(self) -> float:
        return float(sum(r.time_s for r in self.robots))

    @property
    def gap(self) -> float:
        return self.longest_s / self.lower_bound_s - 1.0 if self.lower_bound_s > 0 else 0.0

    def floor(self, name: str) -> FloorPlan:
        return next(f for f in self.floors if f.name == name)

    def save(self, out_dir, formats=None) -> list:
        """Render every file, then write each atomically (``gridplan.building_outputs``)."""
        from pathlib import Path

        from gridplan.building_outputs import FORMATS, render_building_files
        from gridplan.outputs import atomic_write

        files = render_building_files(self, FORMATS if formats is None else formats)
        for name, data in files.items():
            atomic_write(Path(out_dir) / name, data)
        return [Path(out_dir) / name for name in files]


@dataclasses.dataclass(frozen=True, eq=False)
class _Floor:
    """A floor ready for placement: its workspace with every anchor as a dock, its params."""

    name: str
    grid: GridMap
    workspace: object
    params: PlanParams
    planning: object
    labels: tuple[str, ...]            # anchor k's label: "start" or a connector's name
    anchors_xy: tuple[tuple[float, float], ...]


def _floor_params(params: PlanParams, options: dict, where: str) -> PlanParams:
    try:
        return params.replace(map=dataclasses.replace(params.map, **options))
    except (TypeError, ValueError) as exc:
        raise ParamError(f"{where}: {exc}") from None


def _prepare_floor(b: Building, k: int, params: PlanParams, starts) -> _Floor:
    """Load floor ``k``, check its starts and connector points, make its workspace."""
    floor = b.floors[k]
    where = f"{b.source}: floor {floor.name!r}"
    fparams = _floor_params(params, floor.options, where)
    grid = floor.map if isinstance(floor.map, GridMap) else load_map(
        floor.map, resolution_m=fparams.map.resolution_m, free_threshold=fparams.map.free_threshold)
    labels, xys = [], []
    for xy in dict.fromkeys(xy for f, xy in starts if f == floor.name):
        labels.append("start")
        xys.append(xy)
    for c in b.connectors:
        if floor.name in c.at:
            labels.append(c.name)
            xys.append(c.at[floor.name])
    cells = [cell_of(grid, xy, "start" if lab == "start" else f"connector {lab!r}", where)
             for lab, xy in zip(labels, xys)]
    fparams = fparams.replace(start_xy=xys[0])
    grid, ws = prepare(grid, fparams)
    for lab, xy, rc in zip(labels, xys, cells):
        if not ws.cspace[rc]:
            what = "start" if lab == "start" else f"connector {lab!r}"
            raise MapError(f"{where}: {what} {xy} cannot be reached from {labels[0]} {xys[0]} on this floor "
                           f"(another free component, or closer to a wall than the robot radius)")
    if len(cells) > 1:
        ws = dataclasses.replace(ws, docks_rc=tuple(cells))
    return _Floor(floor.name, grid, ws, fparams.replace(robots=len(cells)), planning_grid(ws, fparams),
                  tuple(labels), tuple(xys))


class _Graph:
    """The building's shortest-way graph over one placement of every floor (module text).

    Global points: the distinct robot starts first (``docks``), then each floor's guards in floor
    order. ``costs``: seconds, dwell included; ``way(p, q)``: the steps of a shortest way."""

    def __init__(self, b: Building, floors: list[_Floor], placed: list, starts, params: PlanParams):
        self.b, self.floors, self.placed, self.v = b, floors, placed, float(params.speed_mps)
        self.walk_s = [p.lengths_m / self.v for p in placed]
        # each floor's anchors as local point indices of its geodesic matrix
        self.anchor_local = [list(p.robot_dock) if p.robot_dock is not None else [0] * len(f.labels)
                             for f, p in zip(floors, placed)]
        names = b.names
        # connector nodes: (connector, floor index, local index)
        self.nodes = [(c.name, k, self.anchor_local[k][floors[k].labels.index(c.name)])
                      for c in b.connectors for k in range(len(floors)) if names[k] in c.at]
        self._connector_graph()
        # global points
        dock_keys = list(dict.fromkeys((f, xy) for f, xy in starts))
        self.robot_dock = [dock_keys.index((f, xy)) for f, xy in starts]
        self.point_floor, self.point_local, self.point_guard, xy = [], [], [], []
        for f, sxy in dock_keys:
            k = names.index(f)
            a = list(dict.fromkeys(s for g, s in starts if g == f)).index(sxy)   # starts are a floor's first anchors
            self.point_floor.append(k)
            self.point_local.append(self.anchor_local[k][a])
            self.point_guard.append(-1)
            xy.append(sxy)
        self.n_docks = len(dock_keys)
        for k, p in enumerate(placed):
            for i in range(p.placement.n_guards):
                self.point_floor.append(k)
                self.point_local.append(p.n_docks + i)
                self.point_guard.append(i)
                xy.append(tuple(p.placement.guards_xy[i]))
        self.points_xy = np.asarray(xy, np.float64).reshape(-1, 2)
        self.point_floor = np.asarray(self.point_floor)
        self.point_local = np.asarray(self.point_local)
        self.costs = self._costs(float(params.dwell_s))

    def _connector_graph(self) -> None:
        """Floyd-Warshall over the connector nodes (a few dozen): walks on a floor, rides."""
        K = len(self.nodes)
        c = np.full((K, K), np.inf)
        np.fill_diagonal(c, 0.0)
        for i, (ci, fi, li) in enumerate(self.nodes):
            for j, (cj, fj, lj) in enumerate(self.nodes):
                if i != j and fi == fj:
                    c[i, j] = self.walk_s[fi][li, lj]
                elif ci == cj and fi != fj:
                    c[i, j] = self.b.ride_s(ci, self.b.names[fi], self.b.names[fj])
        nxt = np.where(np.isfinite(c), np.arange(K)[None, :], -1)
        for m in range(K):
            via = c[:, m:m + 1] + c[m:m + 1, :]
            better = via < c - 1e-9
            c = np.where(better, via, c)
            nxt = np.where(better, nxt[:, m:m + 1], nxt)
        self.conn_s, self.conn_next = c, nxt
        self.node_of = {(c, k): i for i, (c, k, _) in enumerate(self.nodes)}
        self.floor_nodes = [np.array([i for i, n in enumerate(self.nodes) if n[1] == k], np.int64)
                            for k in range(len(self.floors))]

    def _to_nodes(self, k: int, local: np.ndarray) -> np.ndarray:
        """Seconds from points ``local`` of floor ``k`` to each of that floor's connector nodes."""
        nodes = self.floor_nodes[k]
        return self.walk_s[k][np.ix_(local, [self.nodes[i][2] for i in nodes])]

    def _costs(self, dwell_s: float) -> np.ndarray:
        n = len(self.point_floor)
        t = np.full((n, n), np.inf)
        for f in range(len(self.floors)):
            pf = np.flatnonzero(self.point_floor == f)
            af = self._to_nodes(f, self.point_local[pf])
            for g in range(len(self.floors)):
                pg = np.flatnonzero(self.point_floor == g)
                block = (self.walk_s[f][np.ix_(self.point_local[pf], self.point_local[pg])] if f == g
                         else np.full((len(pf), len(pg)), np.inf))
                if len(self.floor_nodes[f]) and len(self.floor_nodes[g]):
                    ag = self._to_nodes(g, self.point_local[pg])
                    to_g = (af[:, :, None] + self.conn_s[np.ix_(self.floor_nodes[f], self.floor_nodes[g])][None]).min(1)
                    block = np.minimum(block, (to_g[:, None, :] + ag[None, :, :]).min(-1))
                t[np.ix_(pf, pg)] = block
        t = np.minimum(t, t.T)
        w = np.where(np.arange(n) < self.n_docks, 0.0, dwell_s)
        t = t + (w[:, None] + w[None, :]) / 2
        np.fill_diagonal(t, 0.0)
        return t

    def costs_of(self, routes, docks) -> np.ndarray:
        """Each closed route's cost in ``costs`` (seconds)."""
        return np.array([sum(self.costs[a, b] for a, b in zip([d, *r], [*r, d])) for d, r in zip(docks, routes)])

    def way(self, p: int, q: int) -> list[tuple]:
        """Steps of a shortest way from point ``p`` to ``q``: ``("walk", floor, local_a, local_b)``
        and ``("ride", connector, floor_from, floor_to)``."""
        f, g = int(self.point_floor[p]), int(self.point_floor[q])
        lp, lq = int(self.point_local[p]), int(self.point_local[q])
        direct = self.walk_s[f][lp, lq] if f == g else np.inf
        best, pair = direct, None
        for a in self.floor_nodes[f]:
            for b in self.floor_nodes[g]:
                s = self.walk_s[f][lp, self.nodes[a][2]] + self.conn_s[a, b] + self.walk_s[g][self.nodes[b][2], lq]
                if s < best - 1e-9:
                    best, pair = s, (int(a), int(b))
        if pair is None:
            return [("walk", f, lp, lq)]
        a, b = pair
        steps = [("walk", f, lp, self.nodes[a][2])]
        while a != b:
            n = int(self.conn_next[a, b])
            (ca, fa, la), (_, fn, ln) = self.nodes[a], self.nodes[n]
            steps.append(("walk", fa, la, ln) if fa == fn else ("ride", ca, fa, fn))
            a = n
        steps.append(("walk", g, self.nodes[b][2], lq))
        return steps


def _expand(graph: _Graph, closed: list[int], params: PlanParams, start) -> BuildingRoute:
    """A closed list of global points -> legs (world polylines per floor, stops, connectors)."""
    names = graph.b.names
    legs, pieces, stops = [], [], []
    floor, here = int(graph.point_floor[closed[0]]), int(graph.point_local[closed[0]])
    ride_total = 0.0

    def close(connector=None, to_floor=None, ride_s=0.0):
        # a leg that does not move (a start at the lift) is the one point where it waits
        rc = (np.concatenate([pieces[0]] + [p[1:] for p in pieces[1:]]) if pieces
              else graph.placed[floor].geodesic.points_rc[here][None] + 0.5)
        path = _to_world(graph.floors[floor].grid, rc)
        legs.append(Leg(names[floor], path, tuple(stops), polyline_length(path), connector,
                        None if to_floor is None else names[to_floor], ride_s))

    for p, q in zip(closed[:-1], closed[1:]):
        for step in graph.way(p, q):
            if step[0] == "walk":
                _, f, a, b = step
                if a != b:
                    pieces.append(graph.placed[f].geodesic.path(a, b))
                here = b
            else:
                _, c, f, g = step
                ride = graph.b.ride_s(c, names[f], names[g])
                close(c, g, ride)
                ride_total += ride
                pieces, stops, floor = [], [], g
                here = graph.nodes[graph.node_of[(c, g)]][2]
        if graph.point_guard[q] >= 0:
            stops.append(int(graph.point_guard[q]))
    close()
    v, w = float(params.speed_mps), float(params.dwell_s)
    time_s = sum(leg.length_m for leg in legs) / v + sum(len(leg.stops) for leg in legs) * w + ride_total
    return BuildingRoute(tuple(legs), start, float(time_s))


def _floor_plan(f: _Floor, placed) -> FloorPlan:
    pl = placed.placement
    certificate = {
        "fraction": float(pl.coverage_fraction), "target": float(pl.coverage_target),
        "observable_cells": int(pl.n_observable), "unobservable_cells": int(pl.n_unobservable),
        "reachable_cells": int(pl.n_targets), "raw_fraction": float(pl.raw_fraction),
        "raw_reachable_cells": int(pl.n_raw_targets), "raw_unseen_cells": int(len(pl.raw_unseen_rc)),
        "method": "exact centre-to-centre segment test (gridplan.certify)",
        "resolution_m": float(f.grid.resolution_m), "range_px": float(pl.range_px),
    }
    return FloorPlan(f.name, f.grid, f.workspace, pl.guards_rc, pl.guards_xy, certificate,
                     _map_summary(f.grid, f.workspace, pl.n_unobservable), dict(zip(f.labels, f.anchors_xy)))


def plan_building(building, params: PlanParams | None = None) -> BuildingPlan:
    """Plan an inspection of every floor of ``building`` (a ``Building`` or a building file):
    guards certified per floor, MinMax mission times over all floors for ``params.robots``
    robots (``params.speed_mps`` required), best of ``params.placements`` placement seeds, each
    with ``params.routings`` routing seeds."""
    params = params or PlanParams()
    b = check_building(building if isinstance(building, Building) else load_building(building))
    starts = robot_starts(params, b)
    enable_default()
    compiled_before = compile_seconds()
    t_start = time.perf_counter()
    floors = [_prepare_floor(b, k, params, starts) for k in range(len(b.floors))]
    timings = {"map_s": time.perf_counter() - t_start, "placement_s": 0.0, "distances_s": 0.0, "routing_s": 0.0}
    # the plan's routing budget (time_limit_s), per placement: half for the joint routing, half
    # for the split candidate's per-floor routings (at most robots + floors of them)
    share_s = None if params.time_limit_s is None else params.time_limit_s / params.placements / 2
    routing = RoutingParams(som=params.som, local_search=params.local_search, route_first=params.route_first,
                            search=params.search, time_limit_s=share_s)
    split_routing = dataclasses.replace(
        routing, time_limit_s=None if share_s is None else share_s / (params.robots + len(b.floors)))
    # the SOM's work grows with the square of the guards: routings / floors seeds on the joint
    # matrix keep it growing with the floors (decisions.md, buildings)
    routing_seeds = tuple(params.seed + j for j in range(-(-params.routings // len(b.floors))))
    p_seeds = range(params.seed, params.seed + params.placements)
    best, runs = None, []
    for p_seed in p_seeds:
        placed = [place_guards(f.workspace, f.params, p_seed, f.planning) for f in floors]
        timings["placement_s"] += sum(p.placement_s for p in placed)
        timings["distances_s"] += sum(p.distances_s for p in placed)
        t0 = time.perf_counter()
        graph = _Graph(b, floors, placed, starts, params)
        depot = 0 if graph.n_docks == 1 else graph.robot_dock
        result = solve_minmax(graph.points_xy, depot=depot, m=params.robots, seeds=routing_seeds,
                              distances=graph.costs, params=routing)
        routes, docks, source = result.routes, result.docks, f"joint ({result.constructor})"
        split = (split_by_floor(graph.costs, graph.points_xy, graph.point_floor, m=params.robots,
                                seeds=routing_seeds[:1], params=split_routing) if graph.n_docks == 1 else None)
        if split is not None and split.longest < result.longest - 1e-9:
            per_floor = ", ".join(f"{b.names[f]} {k}" for f, k in split.robots_per_floor.items())
            routes, docks, source = split.routes, (0,) * params.robots, f"split by floor ({per_floor})"
        longest = float(graph.costs_of(routes, docks).max())
        timings["routing_s"] += time.perf_counter() - t0
        runs.append({"placement_seed": p_seed, "guards": [p.placement.n_guards for p in placed],
                     "longest_s": round(longest, 4), "joint_longest_s": round(float(result.longest), 4),
                     "split_longest_s": None if split is None else round(split.longest, 4), "routes_from": source})
        if best is None or longest < best[0] - 1e-9:
            best = (longest, p_seed, graph, result, routes, docks, source)
    longest, p_seed, graph, result, routes, docks, source = best
    t0 = time.perf_counter()
    robots = tuple(_expand(graph, [d, *r, d], params, starts[k]) for k, (d, r) in enumerate(zip(docks, routes)))
    timings["paths_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    timings["compile_s"] = compile_seconds() - compiled_before
    objective = {"kind": "time", "unit": "s", "speed_mps": float(params.speed_mps), "dwell_s": float(params.dwell_s),
                 "rides": "connector time_s per floor travelled"}
    seeds = {"seed": params.seed, "placement_seed": int(p_seed), "routing_seed": int(result.best_seed),
             "routes_from": source, "placement_seeds": list(p_seeds), "routing_seeds": list(routing_seeds)}
    return BuildingPlan(b, tuple(_floor_plan(f, p) for f, p in zip(floors, graph.placed)), robots, objective,
                        float(result.lower_bound), result.lower_bound_kind, seeds, params.to_dict(),
                        {k: round(v, 4) for k, v in timings.items()}, tuple(runs), result.note, longest)
