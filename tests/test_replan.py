"""Re-planning after progress (issue 26): coverage kept exactly, open routes from the robots'
positions to their docks, progress forms, bad input, outputs and the command."""
import json

import numpy as np
import pytest
import yaml

from gridplan.certify import certify
from gridplan.cli import main
from gridplan.covered import needed_guards
from gridplan.errors import ParamError
from gridplan.maps import GridMap, save_map
from gridplan.params import PlanParams
from gridplan.plan import plan as make_plan
from gridplan.progress import parse_progress
from gridplan.replan import open_problem, plan_params, replan
from gridplan.routing.open_routes import open_cost

RES_M = 0.1


def _rooms() -> np.ndarray:
    """Three rooms in a row (each 4 x 3 m) joined by 1 m doors, walls one cell thick."""
    free = np.zeros((32, 128), bool)
    free[1:31, 1:127] = True
    for c in (43, 85):
        free[:, c] = False
        free[12:22, c] = True           # the door
    return free


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A 3-robot plan of the three rooms, saved with its map (plan.json names the map file)."""
    root = tmp_path_factory.mktemp("replan")
    map_path = save_map(GridMap.from_array(_rooms(), resolution_m=RES_M), root / "rooms.yaml")
    params = PlanParams(range_m=1.5, robots=3, routings=2, start_xy=(6.4, 1.6))
    plan = make_plan(map_path, params)
    plan.save(root / "plan")
    return root, plan


def _third(plan, failed=0, **extra):
    rows = [{"robot": k + 1, "done": len(r.guards) // 3} for k, r in enumerate(plan.robots)]
    rows[failed]["available"] = False
    return {"robots": rows, **extra}


def test_replan_covers_every_guard_not_seen_and_routes_open(saved):
    """Robot 1 stops after a third: the done and the re-planned guards see what the plan saw
    (certified again), every needed guard is on one route, routes run from each robot's last
    done stop to its dock and their lengths are their open costs."""
    _, plan = saved
    progress = _third(plan)
    new = replan(plan, progress)
    info = new.replan
    ws = plan.workspace
    cert = certify(ws.sight_free, ws.targets, plan.guards_rc[info["done"] + info["remaining"]],
                   plan.certificate["range_px"])
    assert cert.n_seen / plan.certificate["observable_cells"] == pytest.approx(plan.coverage_fraction)
    assert new.coverage_fraction == pytest.approx(plan.coverage_fraction)
    not_done = {g for r in plan.robots for g in r.guards} - set(info["done"])
    assert sorted(info["remaining"] + info["covered"]) == sorted(not_done)
    assert sorted(g for r in new.robots for g in r.guards) == info["remaining"]
    assert new.robots[0].guards == () and info["unavailable"] == [1]
    problem = open_problem(plan, progress)
    point = {g: 2 * len(problem.available) + j for j, g in enumerate(problem.keep)}
    for a, k in enumerate(problem.available):
        old, route = plan.robots[k], new.robots[k]
        here = plan.guards_xy[old.guards[len(old.guards) // 3 - 1]]
        assert np.allclose(route.path_xy[0], here, atol=RES_M) and np.allclose(route.path_xy[-1], plan.docks_xy[k])
        cost = open_cost([point[g] for g in route.guards], problem.costs, a, len(problem.available) + a)
        assert route.length_m == pytest.approx(cost, rel=1e-6, abs=1e-6)
    assert new.longest_m >= new.lower_bound_m - 1e-9


def test_replan_of_a_saved_plan_and_its_files(saved, tmp_path):
    """From the plan folder (map reloaded from plan.json): plan.json's replan section, routes.csv
    from the robots' positions, no waypoints for the stopped robot, and a second re-plan."""
    root, plan = saved
    new = replan(root / "plan", _third(plan))
    new.save(tmp_path / "re")
    data = json.loads((tmp_path / "re" / "plan.json").read_text())
    assert set(data["replan"]) >= {"from", "progress", "done", "remaining", "covered", "unreachable"}
    assert not (tmp_path / "re" / "waypoints_robot1.yaml").exists()
    poses = yaml.safe_load((tmp_path / "re" / "waypoints_robot2.yaml").read_text())["poses"]
    first = new.robots[1].guards[0]
    assert poses[0]["pose"]["position"]["x"] == pytest.approx(new.guards_xy[first][0], abs=1e-3)
    first_row = (tmp_path / "re" / "routes.csv").read_text().splitlines()[1].split(",")
    assert first_row[:2] == ["2", "0"]
    assert np.allclose([float(v) for v in first_row[2:4]], new.robots[1].path_xy[0], atol=1e-3)
    again = replan(tmp_path / "re", {"robots": [{"robot": 1, "available": False}]})   # nothing new done
    assert again.replan["done"] == new.replan["done"] and again.replan["remaining"] == new.replan["remaining"]
    for old, route in zip(new.robots[1:], again.robots[1:]):
        assert np.allclose(route.path_xy[0], old.path_xy[0], atol=RES_M)


def test_replan_in_mission_time(saved):
    """With a speed and a dwell each robot's time is its drive plus the dwell at its stops."""
    _, plan = saved
    new = replan(plan, _third(plan), plan_params(plan).replace(speed_mps=0.5, dwell_s=3.0))
    assert new.objective["kind"] == "time"
    for r in new.robots[1:]:
        assert r.time_s == pytest.approx(r.length_m / 0.5 + 3.0 * len(r.guards))
    assert new.longest_s == max(r.time_s for r in new.robots)


def test_blocked_door_cuts_guards_off(saved):
    """A door blocked behind the robots: an error naming the guards, or with skip_unreachable the
    rest planned, the cut-off guards listed and the coverage honest (below the plan's)."""
    _, plan = saved
    door = [8.3, 0.9, 8.8, 2.1]             # the door between rooms 2 and 3 (x = 8.55 m)
    progress = {"robots": [{"robot": k + 1, "at": [1.5, 1.5]} for k in range(3)], "blocked": [door]}
    with pytest.raises(ParamError, match="cannot be reached"):
        replan(plan, progress)
    new = replan(plan, progress, skip_unreachable=True)
    cut = new.replan["unreachable"]
    assert cut and all(plan.guards_xy[g][0] > 8.5 for g in cut)
    assert not set(cut) & {g for r in new.robots for g in r.guards}
    assert new.coverage_fraction < plan.coverage_fraction


@pytest.mark.parametrize("progress,message", [
    ({"robots": [{"robot": 9, "done": 1}]}, "robot 9 does not exist"),
    ({"robots": [{"robot": 1, "done": 999}]}, "done = 999 does not exist"),
    ({"robots": [{"robot": 1, "done_guards": [9999]}]}, "guard 9999 does not exist"),
    ({"robots": [{"robot": 1, "missed_waypoints": [-1]}]}, "waypoint -1 does not exist"),
    ({"robots": [{"robot": 1, "at": [0.05, 0.05]}]}, "in a wall"),
    ({"robots": [{"robot": 1, "at": [100.0, 1.0]}]}, "off the"),
    ({"robots": [{"robot": k, "available": False} for k in (1, 2, 3)]}, "no robot is available"),
    ({"robots": [{"robot": 1, "dnoe": 2}]}, "unknown key 'dnoe'"),
    ({"robots": [{"robot": 1}, {"robot": 1}]}, "listed twice"),
])
def test_bad_progress_is_one_line(saved, progress, message):
    _, plan = saved
    with pytest.raises(ParamError, match=message):
        replan(plan, progress)


def test_progress_forms():
    """done: K, done_guards, Nav2 missed_waypoints (with and without done), at, available."""
    routes = [(5, 6, 7), (1, 2), (3, 4, 8)]
    p = parse_progress({"robots": [{"robot": 1, "missed_waypoints": [1]},
                                   {"robot": 2, "done_guards": [2], "at": [1, 2], "available": False},
                                   {"robot": 3, "done": 2, "missed_waypoints": [0]}]}, routes, 9)
    assert p.robots[0].done == (5, 7) and p.robots[0].at_dock
    assert p.robots[1].done == (2,) and p.robots[1].at_xy == (1.0, 2.0) and not p.robots[1].available
    assert p.robots[2].done == (4,) and p.robots[2].at_guard == 4 and not p.robots[2].at_dock
    assert p.done == {5, 7, 2, 4}


def test_needed_guards_keep_coverage_exact():
    """Random guards on a small map with pillars: the kept and done guards see exactly what all
    the guards see (gridplan.certify), and a guard repeating a done one is dropped."""
    rng = np.random.default_rng(3)
    free = np.ones((40, 50), bool)
    free[rng.integers(0, 40, 60), rng.integers(0, 50, 60)] = False
    cells = np.argwhere(free)
    guards = cells[rng.choice(len(cells), 30, replace=False)]
    done, rest = guards[:8], np.vstack([guards[:1], guards[8:]])
    need = needed_guards(free, free, done, rest, 6.0)
    assert 0 in need.dropped
    every = certify(free, free, guards, 6.0)
    kept = certify(free, free, np.vstack([done, rest[need.keep]]), 6.0)
    assert kept.n_seen == every.n_seen == int(need.seen.sum())


def test_cli_replan(saved, tmp_path, capsys):
    """The command writes the re-plan; bad progress is one line, exit 2, nothing written."""
    root, plan = saved
    progress = tmp_path / "progress.json"
    progress.write_text(json.dumps(_third(plan)))
    assert main(["replan", str(root / "plan"), "--progress", str(progress), "--out", str(tmp_path / "ok")]) == 0
    out = capsys.readouterr().out
    assert "robot 1    unavailable" in out and (tmp_path / "ok" / "plan.png").exists()
    assert json.loads((tmp_path / "ok" / "plan.json").read_text())["replan"]["from"] == str(root / "plan")
    bad = tmp_path / "bad.yaml"
    bad.write_text("robots:\n  - {robot: 7, done: 1}\n")
    code = main(["replan", str(root / "plan"), "--progress", str(bad), "--out", str(tmp_path / "no")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "robot 7 does not exist" in err[0]
    assert not (tmp_path / "no").exists()
