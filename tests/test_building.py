"""Buildings (issue 27): building files, the joint plan over floors, its files, bad input.

The plan test samples every leg's polyline and checks the cells against that floor's free mask
(independently of the geodesic stage), checks that a robot changes floor only at a connector,
and that each mission time is the exact sum of driving, dwell and rides."""
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from gridplan.building import Building, Connector, Floor, building_of, check_building, load_building, save_building
from gridplan.cli import main
from gridplan.errors import MapError, ParamError
from gridplan.mapgen import BuildingSpec, OfficeSpec, generate_building
from gridplan.maps import GridMap, save_map

SMALL = BuildingSpec(floor=OfficeSpec(width_m=24.0, height_m=12.0, layout="RCR", n_cross_corridors=0,
                                      resolution_m=0.1), floors=3)
SPEED, DWELL = 0.5, 2.0


@pytest.fixture(scope="module")
def small_plan():
    from gridplan.building_plan import plan_building
    from gridplan.params import PlanParams

    b = building_of(generate_building(SMALL, seed=3))
    return b, plan_building(b, PlanParams(range_m=3.0, robots=6, routings=4, speed_mps=SPEED, dwell_s=DWELL))


def _sample(poly: np.ndarray, step: float) -> np.ndarray:
    pts = [poly[:1]]
    for a, b in zip(poly[:-1], poly[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pts.append(a + (b - a) * (np.arange(1, n + 1)[:, None] / n))
    return np.concatenate(pts)


def test_generated_building_same_footprint_connectors_free():
    g = generate_building(SMALL, seed=3)
    assert len({grid.shape for grid in g.grids}) == 1 and len(g.grids) == 3
    assert not np.array_equal(g.grids[0].free, g.grids[1].free)          # different interiors
    assert [c[1] for c in g.connectors] == ["lift", "lift", "stairs"]
    for grid in g.grids:
        for *_, xy in g.connectors:
            assert grid.free[tuple(grid.world_to_cell(np.asarray(xy)))]
    assert np.array_equal(generate_building(SMALL, seed=3).grids[2].free, g.grids[2].free)


def test_every_floor_certified_every_guard_visited_once(small_plan):
    b, plan = small_plan
    for k, f in enumerate(plan.floors):
        assert f.certificate["fraction"] == 1.0
        seen = sorted(g for r in plan.robots for leg in r.legs if leg.floor == f.name for g in leg.stops)
        assert seen == list(range(len(f.guards_xy))), f.name
    assert {leg.floor for r in plan.robots for leg in r.legs} == set(b.names)   # robots do go upstairs


def _closed_cells_free(free: np.ndarray, rc: np.ndarray) -> np.ndarray:
    """Per continuous (row, col) point: does a free cell hold it, its border included (a
    polyline may run along a wall's edge or through a corner between two blocked cells)?"""
    H, W = free.shape
    ok = np.zeros(len(rc), bool)
    near = np.abs(rc - np.round(rc)) < 1e-6
    for dr in (0, -1):
        for dc in (0, -1):
            r = np.where(near[:, 0], np.round(rc[:, 0]) + dr, np.floor(rc[:, 0])).astype(int)
            c = np.where(near[:, 1], np.round(rc[:, 1]) + dc, np.floor(rc[:, 1])).astype(int)
            inside = (r >= 0) & (r < H) & (c >= 0) & (c < W)
            ok |= inside & free[r.clip(0, H - 1), c.clip(0, W - 1)]
    return ok


def test_legs_collision_free_on_their_floor(small_plan):
    """Each leg sampled every quarter cell, its points tested against its own floor's free
    cells (not the geodesic stage's own check)."""
    _, plan = small_plan
    for r in plan.robots:
        for leg in r.legs:
            grid = plan.floor(leg.floor).grid
            pts = _sample(leg.path_xy, grid.resolution_m / 4)
            x0, y0, _ = grid.origin
            rc = np.stack([grid.shape[0] - (pts[:, 1] - y0) / grid.resolution_m,
                           (pts[:, 0] - x0) / grid.resolution_m], axis=1)
            ok = _closed_cells_free(grid.free, rc)
            assert ok.all(), (leg.floor, pts[~ok][:3])


def test_floor_changes_only_at_connectors(small_plan):
    b, plan = small_plan
    at = {c.name: c.at for c in b.connectors}
    tol = 0.1 * 1.5                                   # a connector's cell centre lies within a cell of its xy
    for r in plan.robots:
        assert r.legs[0].floor == r.start[0] and r.legs[-1].floor == r.start[0]
        assert r.legs[-1].connector is None
        for leg, nxt in zip(r.legs[:-1], r.legs[1:]):
            assert leg.connector in at and nxt.floor == leg.to_floor != leg.floor
            assert np.linalg.norm(leg.path_xy[-1] - at[leg.connector][leg.floor]) < tol
            assert np.linalg.norm(nxt.path_xy[0] - at[leg.connector][nxt.floor]) < tol
            assert leg.ride_s == b.ride_s(leg.connector, leg.floor, nxt.floor) > 0


def test_mission_times_exact(small_plan):
    _, plan = small_plan
    for r in plan.robots:
        driving = sum(float(np.linalg.norm(np.diff(leg.path_xy, axis=0), axis=1).sum()) for leg in r.legs)
        expected = driving / SPEED + r.stops * DWELL + sum(leg.ride_s for leg in r.legs)
        assert r.time_s == pytest.approx(expected, rel=1e-9)
    # the expanded legs cost what the routing's matrix said (shortest ways, no detour lost)
    assert plan.longest_s == pytest.approx(plan.routing_longest_s, rel=1e-6)
    assert plan.longest_s >= plan.lower_bound_s - 1e-6


def test_files_rendered(small_plan):
    from gridplan.building_outputs import render_building_files

    _, plan = small_plan
    files = render_building_files(plan)
    data = json.loads(files["plan.json"])
    assert data["schema"] == "gridplan.building/1" and [f["name"] for f in data["floors"]] == ["F0", "F1", "F2"]
    legs = [leg for r in data["robots"] for leg in r["legs"]]
    assert {"floor", "path", "stops", "connector", "to_floor"} <= set(legs[0])
    header, *rows = files["routes.csv"].decode().splitlines()
    assert header.split(",")[:3] == ["robot", "leg", "floor"] and len(rows) > 0
    geo = json.loads(files["routes.geojson"])
    assert all("floor" in f["properties"] for f in geo["features"])
    n_legs = sum(len(r.legs) for r in plan.robots)
    nav = {k: yaml.safe_load(v) for k, v in files.items() if k.startswith("waypoints_")}
    assert len(nav) == n_legs
    first = nav["waypoints_robot1_leg1.yaml"]
    assert first["then"] is None or first["then"]["connector"] in {c.name for c in plan.building.connectors}
    assert {"plan_1_F0.png", "plan_2_F1.png", "plan_3_F2.png", "overview.png"} <= set(files)


# --- building files and bad input ---------------------------------------------------------------

def _room_floor(tmp_path, name: str, shape=(40, 60), resolution_m=0.1) -> str:
    free = np.zeros(shape, bool)
    free[2:-2, 2:-2] = True
    save_map(GridMap.from_array(free, resolution_m=resolution_m), tmp_path / f"{name}.yaml")
    return f"{name}.yaml"


def _building_file(tmp_path, **changes) -> str:
    data = {"floors": [{"name": "ground", "map": _room_floor(tmp_path, "g")},
                       {"name": "first", "map": _room_floor(tmp_path, "f", (50, 40), 0.08)}],
            "connectors": [{"name": "lift1", "kind": "lift", "time_s": 20, "at": {"ground": [1.0, 1.0],
                                                                                 "first": [1.0, 1.0]}}],
            "start": {"floor": "ground", "xy": [2.0, 2.0]}}
    data |= changes
    path = tmp_path / "building.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_cli_plans_a_building_file(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", _building_file(tmp_path), "--speed", "0.5", "--dwell", "1", "--robots", "2",
                 "--routings", "2", "--range", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "floor ground" in printed and "floor first" in printed and "robot 2" in printed
    data = json.loads((out / "plan.json").read_text())
    assert [f["certificate"]["fraction"] for f in data["floors"]] == [1.0, 1.0]
    assert (out / "overview.png").exists() and (out / "plan_2_first.png").exists()
    assert (out / "waypoints_robot1_leg1.yaml").exists() and not (out / "plan.svg").exists()


LIFT = {"name": "lift1", "kind": "lift", "time_s": 20}


@pytest.mark.parametrize("changes, message", [
    ({"connectors": [LIFT | {"at": {"ground": [0.05, 1.0], "first": [1.0, 1.0]}}]}, "in a wall"),
    ({"connectors": [LIFT | {"at": {"ground": [1.0, 1.0], "first": [30.0, 1.0]}}]}, "off the floor"),
    ({"connectors": [LIFT | {"at": {"ground": [1.0, 1.0]}}]}, "one floor only"),
    ({"connectors": []}, "unreachable from every start"),
    ({"connectors": [LIFT | {"time_s": -5, "at": {"ground": [1.0, 1.0], "first": [1.0, 1.0]}}]}, "time_s"),
    ({"connectors": [LIFT | {"at": {"ground": [1.0, 1.0], "cellar": [1.0, 1.0]}}]}, "not a floor"),
    ({"start": {"floor": "ground", "xy": [0.05, 0.05]}}, "in a wall"),
    ({"floors": [{"name": "ground", "map": "g.yaml"}, {"name": "ground", "map": "f.yaml"}]}, "appears twice"),
])
def test_bad_building_one_line_exit_2_nothing_written(tmp_path, capsys, changes, message):
    out = tmp_path / "out"
    status = main(["plan", _building_file(tmp_path, **changes), "--speed", "0.5", "--robots", "2",
                   "--routings", "1", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and not out.exists()
    assert len(err.strip().splitlines()) == 1 and message in err, err


def test_duplicate_floor_names_and_missing_speed(tmp_path, capsys):
    path = _building_file(tmp_path)
    data = yaml.safe_load(Path(path).read_text())
    data["floors"][1]["name"] = "ground"
    (tmp_path / "dup.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(ParamError, match="appears twice"):
        check_building(load_building(tmp_path / "dup.yaml"))
    assert main(["plan", path, "--out", str(tmp_path / "o")]) == 2
    assert "speed" in capsys.readouterr().err and not (tmp_path / "o").exists()
    assert main(["plan", path, "--speed", "1", "--start", "1,1", "--out", str(tmp_path / "o")]) == 2
    assert "starts are in its file" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_save_and_load_round_trip(tmp_path):
    b = building_of(generate_building(SMALL, seed=3))
    path = save_building(b, tmp_path / "gen.yaml")
    back = check_building(load_building(path))
    assert back.names == b.names and back.starts == b.starts
    assert [c.at for c in back.connectors] == [c.at for c in b.connectors]


def test_floor_reachable_only_through_another_floor_is_fine():
    hall = GridMap.from_array(np.pad(np.ones((20, 30), bool), 1), resolution_m=0.5)
    b = Building((Floor("a", hall), Floor("b", hall), Floor("c", hall)),
                 (Connector("s1", "stairs", 10.0, {"a": (2.0, 2.0), "b": (2.0, 2.0)}),
                  Connector("s2", "stairs", 10.0, {"b": (12.0, 8.0), "c": (12.0, 8.0)})), (("a", (3.0, 3.0)),))
    assert check_building(b) is b
    with pytest.raises(MapError, match="'c' is unreachable"):
        check_building(Building(b.floors, b.connectors[:1], b.starts))


def test_plan_never_longer_than_its_split_by_floor(small_plan):
    _, plan = small_plan
    run = plan.runs[0]
    assert run["longest_s"] <= min(run["joint_longest_s"], run["split_longest_s"]) + 1e-9
    assert plan.seeds["routes_from"].startswith(("joint", "split by floor"))


def test_split_by_floor_gives_the_busier_floor_more_robots():
    from gridplan.building_split import split_by_floor

    # floor 0: 6 points in a row 10 s apart, floor 1: 2 points; the start (point 0) beside both
    xy = np.array([[0.0, 0.0]] + [[10.0 * k, 0.0] for k in range(1, 7)] + [[0.0, 10.0], [0.0, 20.0]])
    floor = np.array([0] * 7 + [1, 1])
    costs = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    split = split_by_floor(costs, xy, floor, m=3, seeds=(0,))
    assert split.robots_per_floor == {0: 2, 1: 1}
    assert sorted(g for r in split.routes for g in r) == list(range(1, 9))
    assert split_by_floor(costs, xy, floor, m=1, seeds=(0,)) is None          # two floors, one robot


def test_one_start_per_robot_on_different_floors():
    """starts: one per robot; each robot's mission closes at its own start, on its own floor."""
    from gridplan.building_plan import plan_building
    from gridplan.params import PlanParams

    hall = GridMap.from_array(np.pad(np.ones((30, 40), bool), 1), resolution_m=0.25)
    small = GridMap.from_array(np.pad(np.ones((20, 24), bool), 1), resolution_m=0.25, origin=(5.0, 5.0, 0.0))
    b = Building((Floor("a", hall), Floor("b", small)),
                 (Connector("lift", "lift", 20.0, {"a": (1.0, 1.0), "b": (6.0, 6.0)}),),
                 (("a", (8.0, 6.0)), ("b", (9.0, 9.0))))
    plan = plan_building(b, PlanParams(range_m=2.0, robots=2, routings=2, speed_mps=0.5, dwell_s=1.0))
    assert [f.certificate["fraction"] for f in plan.floors] == [1.0, 1.0]
    for r, (floor, xy) in zip(plan.robots, b.starts):
        assert r.start == (floor, xy) and r.legs[0].floor == floor == r.legs[-1].floor
        grid = plan.floor(floor).grid
        centre = grid.cell_to_world(grid.world_to_cell(np.asarray(xy)))
        assert np.allclose(r.legs[0].path_xy[0], centre) and np.allclose(r.legs[-1].path_xy[-1], centre)
    assert plan.seeds["routes_from"].startswith("joint")
    with pytest.raises(ParamError, match="2 starts for 3 robots"):
        plan_building(b, PlanParams(robots=3, speed_mps=0.5))
