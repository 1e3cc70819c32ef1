"""Issue 30, sizes: robots beyond the guards stay at their docks unrouted and cost nothing in
the outputs, a range beyond the map's diagonal is clamped, an opening larger than the map and
a routing batch beyond the memory budget exit 2 with one line, a map origin's yaw is said."""
import json
import logging

import numpy as np
import pytest

import gridplan
from gridplan import outputs
from gridplan.cli import _summary, main
from gridplan.coarse import check_routing_memory, estimate_memory_bytes
from gridplan.errors import ParamError
from gridplan.limits import clamp_range_m, routed_robots
from gridplan.params import PlanParams
from gridplan.plan import plan
from gridplan.routing import solve_minmax

ROOM = gridplan.GridMap.from_array(np.pad(np.ones((20, 30), bool), 1), resolution_m=0.1)


def test_routed_robots_at_one_depot_and_at_several_docks():
    assert routed_robots(None, 3, 10).tolist() == [0, 1, 2]
    assert routed_robots(None, 100_000, 4).tolist() == [0, 1, 2, 3]
    # docks 0 0 1 0 1 1 1, two guards: each dock's first two robots
    assert routed_robots((0, 0, 1, 0, 1, 1, 1), 7, 2).tolist() == [0, 1, 2, 4]


def test_routing_the_chosen_robots_gives_the_routes_of_all():
    """Several docks, more robots than guards: the solver's routes of all robots equal the
    padded routes of the ones chosen (``gridplan.limits.routed_robots``)."""
    pts = np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 1.0], [4.0, 1.0], [6.0, 0.5]])
    docks = [0, 0, 1, 0, 1, 1]                   # points 0 and 1 are docks, 2-4 guards
    full = solve_minmax(pts, depot=docks, m=len(docks), seeds=2)
    chosen = routed_robots(docks, len(docks), 3)
    part = solve_minmax(pts, depot=[docks[r] for r in chosen], m=len(chosen), seeds=2)
    padded = [()] * len(docks)
    for r, route in zip(chosen, part.routes):
        padded[r] = route
    assert tuple(padded) == full.routes
    assert part.longest == pytest.approx(full.longest) and part.lower_bound == pytest.approx(full.lower_bound)


def test_more_robots_than_guards_are_idle_and_cost_nothing(tmp_path):
    p = plan(ROOM, PlanParams(range_m=2.0, robots=5000, routings=2))
    n_guards = len(p.guards_xy)
    assert len(p.robots) == 5000 and sum(1 for r in p.robots if r.guards) == n_guards
    assert p.note == f"{5000 - n_guards} robots stay at the depot: only {n_guards} guard" + ("s" if n_guards > 1 else "")
    files = outputs.render_files(p, ("json", "csv", "geojson", "nav2"))
    data = json.loads(files["plan.json"])
    assert data == json.loads(json.dumps(outputs.plan_to_dict(p))) and len(data["robots"]) == 5000
    assert sorted(n for n in files if n.startswith("waypoints")) == [f"waypoints_robot{k + 1}.yaml"
                                                                      for k in range(5000) if p.robots[k].guards]
    assert files["routes.csv"].decode().count("\n") == 1 + 2 * 5000 + sum(len(r.guards) for r in p.robots)
    geo = json.loads(files["routes.geojson"])
    assert sum(f["geometry"]["type"] == "LineString" for f in geo["features"]) == 5000
    summary = _summary(p).splitlines()
    assert len(summary) < 20 and any(line.startswith(f"idle       {5000 - n_guards} robots (") for line in summary)


def test_plan_json_is_the_indented_encoding_without_idle_robots():
    p = plan(ROOM, PlanParams(range_m=0.8, robots=2, routings=2))
    assert all(r.guards for r in p.robots)
    d = outputs.plan_to_dict(p)
    assert outputs.plan_json(d) == json.dumps(d, indent=1).encode()


def test_stale_waypoints_are_removed(tmp_path):
    (tmp_path / "waypoints_robot2.yaml").write_text("old mission")
    (tmp_path / "waypoints_robot9.yaml").write_text("old mission")
    (tmp_path / "notes.yaml").write_text("kept")
    p = plan(ROOM, PlanParams(range_m=5.0, robots=3, routings=2))
    p.save(tmp_path)
    active = {f"waypoints_robot{k + 1}.yaml" for k, r in enumerate(p.robots) if r.guards}
    assert {q.name for q in tmp_path.glob("waypoints_robot*.yaml")} == active
    assert (tmp_path / "notes.yaml").read_text() == "kept"


def test_a_range_beyond_the_diagonal_is_clamped_and_said():
    assert clamp_range_m(3.0, (10, 10), 1.0) == 3.0
    assert clamp_range_m(1e9, (30, 40), 0.1) == pytest.approx(5.0)
    p = plan(ROOM, PlanParams(range_m=1e6, robots=1, routings=1))
    diagonal_m = float(np.hypot(*ROOM.shape)) * 0.1
    assert p.map_summary["range_clamped_m"] == {"given": 1e6, "used": pytest.approx(diagonal_m)}
    assert "clamped to the map's diagonal" in p.note and p.params["range_m"] == 1e6
    assert p.certificate["range_px"] <= float(np.hypot(*ROOM.shape))
    assert p.coverage_fraction == 1.0


def test_an_opening_larger_than_the_map_exits_2_before_any_work(tmp_path, capsys):
    import cv2

    png = tmp_path / "free.png"
    cv2.imwrite(str(png), np.full((30, 30), 255, np.uint8))
    out = tmp_path / "out"
    assert main(["plan", str(png), "--resolution", "1e-6", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "clean_m=0.15 m is 150000 cells" in err[0] and "check the resolution" in err[0]
    assert not out.exists()


def test_the_memory_estimate_grows_with_the_batch_and_the_seeds():
    small, big = (estimate_memory_bytes((300, 300), 400.0, batch=b) for b in (1, 64))
    assert big - small == pytest.approx(63 * 801 ** 2 * 3.0)
    assert check_routing_memory(500, 16, 8.0) < 0.02
    with pytest.raises(ParamError, match=r"routing 10000000 seeds over 500 points needs about .* use fewer routings"):
        check_routing_memory(500, 10_000_000, 8.0)


def test_a_yaw_in_the_origin_is_said(tmp_path, caplog, capsys):
    from gridplan.maps import save_map

    turned = gridplan.GridMap.from_array(ROOM.free, resolution_m=0.1, origin=(0.0, 0.0, 1.57))
    path = save_map(turned, tmp_path / "room.yaml")
    with caplog.at_level(logging.WARNING, logger="gridplan.maps"):
        grid = gridplan.load_map(path)
    assert grid.origin[2] == 1.57 and "yaw 1.57 rad is stored but not applied" in caplog.text
    out = tmp_path / "out"
    assert main(["plan", str(path), "--range", "5", "--robots", "1", "--routings", "1", "--out", str(out),
                 "--format", "json"]) == 0
    assert "warning    origin yaw 1.57 rad is stored but not applied" in capsys.readouterr().out
    assert json.loads((out / "plan.json").read_text())["map"]["yaw_rad"] == 1.57
