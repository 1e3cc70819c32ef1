"""Missions in seconds from several docks (issue 15): the time objective as a cost matrix, one
dock per robot in the SOM, the moves and the plan, and the plan's files; on random maps
(`tests/test_properties.py`'s), docks and mission times checked independently."""
import itertools
import json

import numpy as np
import pytest
import yaml

import gridplan
from gridplan.params import PlanParams
from gridplan.plan import Plan, plan
from gridplan.routing import mission_costs, solve_minmax
from gridplan.routing.local_search import (minmax_local_search, minmax_local_search_reference, route_length,
                                           route_lengths)
from gridplan.routing.som_batch import som_routes
from gridplan.routing.solve import contract_docks, lower_bound


def _dist(xy):
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def _brute_force(d, docks):
    """Exact MinMax optimum with robot r closed at docks[r]: every assignment, every order."""
    guards = [i for i in range(len(d)) if i not in docks]
    best_tour = {}

    def tour(dock, sub):
        if (dock, sub) not in best_tour:
            best_tour[dock, sub] = min((route_length(p, d, dock) for p in itertools.permutations(sub)),
                                       default=0.0)
        return best_tour[dock, sub]

    return min(max(tour(dock, tuple(g for g, lab in zip(guards, labels) if lab == r)) for r, dock in enumerate(docks))
               for labels in itertools.product(range(len(docks)), repeat=len(guards)))


def test_mission_costs_sum_to_driving_plus_dwell_on_any_closed_route():
    """c[i, j] = d / v + (w_i + w_j) / 2 gives every closed route length / v + stops x dwell,
    keeps the triangle inequality, and is d itself for the length objective."""
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 50, (30, 2))
    d = _dist(xy)
    c = mission_costs(d, speed_mps=0.7, dwell_s=4.0, docks=[0, 1])
    for _ in range(20):
        dock = int(rng.integers(0, 2))
        route = rng.permutation(np.arange(2, 30))[:rng.integers(1, 28)].tolist()
        assert route_length(route, c, dock) == pytest.approx(route_length(route, d, dock) / 0.7 + 4.0 * len(route))
    assert (c[:, None, :] <= c[:, :, None] + c[None, :, :] + 1e-9).all()   # [i, j, k]: c_ik <= c_ij + c_jk
    assert mission_costs(d) is d


@pytest.mark.parametrize("instance", range(3))
def test_two_docks_hit_the_brute_force_optimum(instance):
    """7 guards, 2 robots at their own docks: the optimum, every route closed at its own dock."""
    xy = np.random.default_rng(instance).random((9, 2))
    d = _dist(xy)
    opt = _brute_force(d, [0, 1])
    res = solve_minmax(xy, depot=[0, 1], m=2, seeds=8, distances=d)
    assert res.longest == pytest.approx(opt)
    assert res.docks == (0, 1)
    assert sorted(g for r in res.routes for g in r) == list(range(2, 9))
    assert [c[0] for c in res.closed_routes()] == [0, 1] and [c[-1] for c in res.closed_routes()] == [0, 1]
    np.testing.assert_allclose(res.lengths, route_lengths(res.routes, d, [0, 1]))
    assert res.lower_bound <= opt + 1e-9


def test_one_dock_repeated_is_the_shared_depot():
    """depot=[3, 3, 3] gives exactly the routes of depot=3 (the one-start code path)."""
    xy = np.random.default_rng(5).uniform(0, 100, (60, 2))
    a = solve_minmax(xy, depot=3, m=3, seeds=4)
    b = solve_minmax(xy, depot=[3, 3, 3], m=3, seeds=4)
    assert a.routes == b.routes and np.array_equal(a.paper.per_seed_longest, b.paper.per_seed_longest)


def test_docks_compiled_moves_equal_the_reference():
    """The numba MinMax moves with one dock per route make the reference's moves."""
    rng = np.random.default_rng(2)
    xy = rng.uniform(0, 100, (63, 2))
    d = _dist(xy)
    docks = [0, 1, 2]
    routes = [list(range(3 + k, 63, 3)) for k in range(3)]
    a_routes, a_len = minmax_local_search(routes, d, docks)
    b_routes, b_len = minmax_local_search_reference(routes, d, docks)
    assert a_routes == b_routes and np.allclose(a_len, b_len)
    assert max(a_len) < max(route_lengths(routes, d, docks))


def test_som_rings_through_their_docks_padded_and_not():
    """The SOM with one dock per ring, padded to its bucket or not, routes every guard once
    and none of the docks (padded and plain runs may part on the last bit of a ring length)."""
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 100, (45, 2))
    d = _dist(xy)
    for dist in (None, d):
        for pad in (True, False):
            for routes in som_routes(xy, dist, depot=[0, 1, 2], m=3, seeds=(0, 1), pad=pad):
                assert len(routes) == 3 and sorted(g for r in routes for g in r) == list(range(3, 45))


def test_contracted_bound_is_below_every_dock_solution():
    """The docks merged into one depot: a valid bound (here checked against the optimum)."""
    xy = np.random.default_rng(7).random((8, 2))
    d = _dist(xy)
    merged, depot = contract_docks(d, [0, 1])
    assert merged.shape == (7, 7) and depot == 0
    assert merged[0, 1] == pytest.approx(min(d[0, 2], d[1, 2]))
    assert lower_bound(d, [0, 1], 2)[0] <= _brute_force(d, [0, 1]) + 1e-9


def _two_rooms() -> gridplan.GridMap:
    free = np.zeros((42, 82), bool)
    free[1:41, 1:40] = free[1:41, 42:81] = True
    free[18:24, 40:42] = True  # a door
    return gridplan.GridMap.from_array(free, resolution_m=0.1)


def test_plan_from_two_docks_in_seconds(tmp_path):
    """Each robot's path starts and ends at its own dock; time_s is driving plus dwell; the
    objective, its bound and the runs are in seconds; the files follow; a round trip keeps it."""
    docks = ((1.05, 1.05), (7.05, 3.05))
    params = PlanParams(range_m=1.5, robots=2, routings=4, start_xy=docks, speed_mps=0.5, dwell_s=3.0)
    p = plan(_two_rooms(), params)
    assert p.coverage_fraction == 1.0
    assert sorted(g for r in p.robots for g in r.guards) == list(range(len(p.guards_xy)))
    for r, dock in zip(p.robots, docks):
        assert np.allclose(r.path_xy[0], dock) and np.allclose(r.path_xy[-1], dock)
        assert r.time_s == pytest.approx(r.length_m / 0.5 + 3.0 * len(r.guards))
    assert p.objective["kind"] == "time" and p.longest == p.longest_s == max(r.time_s for r in p.robots)
    assert p.lower_bound_m is None and 0 < p.lower_bound <= p.longest_s + 1e-6
    assert all(run.longest_m is None and run.longest_s >= p.longest_s - 1e-3 for run in p.runs)
    p.save(tmp_path)
    data = json.loads((tmp_path / "plan.json").read_text())
    assert [r["dock"] for r in data["robots"]] == [{"x": x, "y": y} for x, y in docks]
    assert data["objective"]["longest_s"] == pytest.approx(p.longest_s, abs=1e-3)
    rows = (tmp_path / "routes.csv").read_text().splitlines()[1:]
    robot2 = [r.split(",") for r in rows if r.startswith("2,")]
    assert [float(v) for v in robot2[0][2:4]] == list(docks[1]) == [float(v) for v in robot2[-1][2:4]]
    last = yaml.safe_load((tmp_path / "waypoints_robot2.yaml").read_text())["poses"][-1]["pose"]["position"]
    assert (last["x"], last["y"]) == docks[1]
    assert (tmp_path / "runs.csv").read_text().splitlines()[0].endswith("longest_paper_s,longest_s")
    q = Plan.load(tmp_path)
    assert q.docks_xy == docks and q.longest_s == pytest.approx(p.longest_s, abs=1e-3)
    assert q.gap == pytest.approx(p.gap, abs=1e-4)


def test_time_objective_shortens_the_longest_mission():
    """Same guards: the plan that minimises time has a longest mission no longer than the plan
    that minimises metres (with a 20 s dwell the stops dominate)."""
    base = PlanParams(range_m=1.5, robots=3, routings=8)
    metres = plan(_two_rooms(), base)
    timed = plan(_two_rooms(), base.replace(speed_mps=0.5, dwell_s=20.0))
    assert np.array_equal(metres.guards_rc, timed.guards_rc)
    metre_plan_time = max(r.length_m / 0.5 + 20.0 * len(r.guards) for r in metres.robots)
    assert timed.longest_s <= metre_plan_time + 1e-6


# --- random maps: docks and the time objective, checked independently (tests/test_properties) ---

from hypothesis import event, given, settings, strategies as st  # noqa: E402

from gridplan.errors import GridplanError, MapError, ParamError  # noqa: E402
from test_properties import (PROPERTY, RES, clearance_cells, component, room_maps,  # noqa: E402
                             segment_ok_exact, world_to_rc)

mission_params = st.fixed_dictionaries({
    "range_m": st.sampled_from((1.5, 10.0)),
    "robots": st.integers(2, 3),
    "method": st.sampled_from(("rds", "bp")),
    "robot_radius_m": st.sampled_from((0.0, 0.1)),
    "speed_mps": st.sampled_from((None, 0.5)),
    "dwell_s": st.sampled_from((0.0, 3.0)),
})


@settings(PROPERTY, max_examples=25)
@given(free=room_maps(), params=mission_params, starts=st.lists(st.integers(0, 10**6), min_size=1, max_size=3))
def test_docks_and_mission_times_on_random_maps(free, params, starts):
    """One start or one per robot on random office maps: the plan routes every guard once,
    each robot's path starts and ends at its own dock and stays in the configuration space,
    time_s is driving plus dwell; or the error is a documented one, and true."""
    params = dict(params)
    if params["speed_mps"] is None:
        params["dwell_s"] = 0.0
    m = params["robots"]
    starts = starts[:1] if len(starts) < m else starts[:m]
    grid = gridplan.GridMap.from_array(free, resolution_m=RES)
    fits = free & (clearance_cells(free) >= params["robot_radius_m"] / RES - 1e-6)
    cells = np.argwhere(free)
    docks_rc = [tuple(int(v) for v in cells[s % len(cells)]) for s in starts]
    docks_xy = [tuple(float(v) for v in grid.cell_to_world(rc)) for rc in docks_rc]
    start_xy = docks_xy[0] if len(docks_xy) == 1 else tuple(docks_xy)
    try:
        p = gridplan.plan(grid, PlanParams.from_dict({**params, "start_xy": start_xy, "routings": 2,
                                                      "map": {"clean_m": 0.0, "speck_m2": 0.0}}))
    except GridplanError as exc:
        message = str(exc)
        event(f"refused: {message.split(':')[-1][:40]}")
        if "fits nowhere" in message:
            assert isinstance(exc, MapError) and not fits.any(), message
        elif "closer than the robot radius" in message:
            assert isinstance(exc, ParamError) and not all(fits[rc] for rc in docks_rc), message
        elif "cannot reach start 1" in message:
            cspace = component(fits & component(free, docks_rc[0]), docks_rc[0])
            assert isinstance(exc, ParamError) and not all(cspace[rc] for rc in docks_rc), message
        else:
            raise AssertionError(f"undocumented error: {type(exc).__name__}: {message}") from exc
        return
    event(f"planned, {len(set(docks_rc))} dock(s), {'time' if params['speed_mps'] else 'metres'}")
    cspace = component(fits & component(free, docks_rc[0]), docks_rc[0])
    assert all(cspace[rc] for rc in docks_rc)
    assert sorted(g for r in p.robots for g in r.guards) == list(range(len(p.guards_xy)))
    robot_docks = [docks_rc[0]] * m if len(docks_rc) == 1 else docks_rc
    for route, dock in zip(p.robots, robot_docks):
        path = world_to_rc(grid, route.path_xy)
        centre = np.array(dock) + 0.5
        assert np.allclose(path[0], centre) and np.allclose(path[-1], centre)
        assert all(segment_ok_exact(cspace, a, b) for a, b in zip(path[:-1], path[1:]))
        if params["speed_mps"] is None:
            assert route.time_s is None
        else:
            assert route.time_s == pytest.approx(route.length_m / params["speed_mps"]
                                                 + params["dwell_s"] * len(route.guards))
    assert p.longest >= p.lower_bound - 1e-6
