"""The Python API of the planner: plan(), Plan.save/load/plot, PlanParams."""
import numpy as np
import pytest

import gridplan
from gridplan.errors import ParamError
from gridplan.params import PlanParams
from gridplan.plan import Plan, plan


def _two_rooms() -> gridplan.GridMap:
    free = np.zeros((42, 82), bool)
    free[1:41, 1:40] = free[1:41, 42:81] = True
    free[18:24, 40:42] = True  # a door
    return gridplan.GridMap.from_array(free, resolution_m=0.1)


def test_plan_two_rooms_is_certified_and_closed():
    """Every guard is visited once; paths start and end at the start; lengths are the polylines'."""
    p = plan(_two_rooms(), PlanParams(range_m=2.0, robots=2, routings=4))
    assert p.coverage_fraction == 1.0
    assert sorted(g for r in p.robots for g in r.guards) == list(range(len(p.guards_xy)))
    for r in p.robots:
        assert np.allclose(r.path_xy[0], p.start_xy) and np.allclose(r.path_xy[-1], p.start_xy)
        assert r.length_m == pytest.approx(np.linalg.norm(np.diff(r.path_xy, axis=0), axis=1).sum())
    assert p.longest_m >= p.lower_bound_m - 1e-9 and p.gap >= -1e-9
    assert len(p.runs) == 4


def test_plan_save_load_round_trip(tmp_path):
    p = plan(_two_rooms(), PlanParams(range_m=2.0, robots=2, routings=2))
    p.save(tmp_path)
    q = Plan.load(tmp_path)
    assert np.array_equal(q.guards_rc, p.guards_rc)
    assert q.longest_m == pytest.approx(p.longest_m, abs=1e-3)
    assert [r.guards for r in q.robots] == [r.guards for r in p.robots]
    assert q.runs == p.runs


def test_plan_more_robots_than_guards_leaves_robots_idle():
    """A room smaller than the range needs one guard: extra robots stay at the start, said so."""
    room = gridplan.GridMap.from_array(np.pad(np.ones((20, 20), bool), 1), resolution_m=0.1)
    p = plan(room, PlanParams(range_m=5.0, robots=3, routings=2))
    assert len(p.robots) == 3 and sum(1 for r in p.robots if not r.guards) >= 2
    assert "stay at the depot" in p.note


def test_plan_params_reject_unknown_and_bad_values():
    with pytest.raises(ParamError, match="unknown key 'rnage_m'"):
        PlanParams.from_dict({"rnage_m": 3})
    with pytest.raises(ParamError, match="robots"):
        PlanParams(robots=0)
    with pytest.raises(ParamError, match="range_m"):
        PlanParams(range_m=float("inf"))
    with pytest.raises(ParamError, match="bp"):
        PlanParams.from_dict({"bp": {"nope": 1}})
