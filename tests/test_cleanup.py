"""The scan clean-up (gridplan.cleanup), the coverage target and the raw-map certificate."""
import math

import numpy as np
import pytest

import gridplan
from gridplan.certify import certify, exact_visible
from gridplan.cleanup import clean_map
from gridplan.errors import ParamError
from gridplan.maps import load_map
from gridplan.params import MapParams, PlanParams
from gridplan.placement import place
from gridplan.plan import plan, prepare
from gridplan.workspace import make_workspace

RAW = MapParams(clean_m=0.0, speck_m2=0.0)


def _room(h=30, w=40) -> np.ndarray:
    free = np.zeros((h, w), bool)
    free[1:-1, 1:-1] = True
    return free


def test_one_cell_streak_is_dropped_from_the_targets():
    free = _room()
    free[10, 39] = True  # a streak through the east wall to the map's edge
    c = clean_map(free, 0.05)
    assert not c.target_free[10, 39]
    assert c.target_free[10, 38] and c.target_free[1, 1]  # the room itself, corners included
    ws = make_workspace(gridplan.GridMap.from_array(free, resolution_m=0.05), depot_xy=(1.0, 0.75), cleanup=c)
    assert ws.reachable[10, 39] and not ws.targets[10, 39] and ws.n_dropped_targets == 1


def test_two_cell_speck_is_transparent_and_walls_stay():
    free = _room()
    free[10, 10:12] = False                    # a 2-cell speck in the room
    free[20, 1:6] = False                      # a 1-cell wall touching the building (the outer wall)
    free[5:25, 30] = False                     # a 1-cell free-standing wall of 20 cells (1 m, 0.05 m^2)
    c = clean_map(free, 0.05)
    assert c.sight_free[10, 10] and c.sight_free[10, 11] and c.n_specks == 1
    assert not c.sight_free[20, 3] and not c.sight_free[15, 30]
    assert not c.sight_free[0, 0]              # the outer wall touches the border
    assert not c.target_free[10, 10]           # a speck is not floor to inspect
    assert c.target_free[9, 10] and c.target_free[11, 11]  # the floor around it stays a target


def test_speck_touching_the_border_stays():
    free = np.ones((20, 20), bool)
    free[0, 5] = False  # one blocked cell on the border
    assert not clean_map(free, 0.05).sight_free[0, 5]


def test_zero_turns_both_off():
    free = _room()
    free[10, 10] = False
    free[10, 39] = free[10, 38] = True
    c = clean_map(free, 0.05, clean_m=0, speck_m2=0)
    assert np.array_equal(c.sight_free, free) and np.array_equal(c.target_free, free)
    assert not c.changes_anything


@pytest.mark.parametrize("key,value", [("clean_m", -1.0), ("speck_m2", float("nan")), ("clean_m", "a")])
def test_bad_cleanup_values(key, value):
    with pytest.raises(ParamError, match=key):
        MapParams(**{key: value})


@pytest.mark.parametrize("value", [0, 1.5, -0.1, float("nan")])
def test_bad_coverage(value):
    with pytest.raises(ParamError, match="coverage"):
        PlanParams(coverage=value)


def _crop(shared_maps) -> gridplan.GridMap:
    """A 4.5 x 4.5 m crop of the brsu-c069 scan with specks and jagged walls."""
    grid = load_map(shared_maps / "ros" / "brsu-c069" / "map.yaml")
    return gridplan.GridMap.from_array(grid.free[215:305, 140:230], resolution_m=grid.resolution_m)


def test_raw_fraction_is_an_exact_recount(shared_maps):
    grid = _crop(shared_maps)
    params = PlanParams(range_m=1.5)
    _, ws = prepare(grid, params)
    assert ws.cleanup is not None and ws.cleanup.n_specks > 0
    p = place(ws, range_m=1.5, method="bp", seed=0)
    assert p.coverage_fraction == 1.0
    range_px = 1.5 / grid.resolution_m
    targets = np.argwhere(ws.reachable)
    seen = [any(exact_visible(grid.free, g, t, range_px) for g in p.guards_rc) for t in targets]
    assert p.raw_fraction == pytest.approx(np.mean(seen), abs=1e-12)
    assert len(p.raw_unseen_rc) == len(targets) - sum(seen)


def test_coverage_target_is_met_and_not_exceeded_by_much(shared_maps):
    grid = _crop(shared_maps)
    _, ws = prepare(grid, PlanParams(range_m=1.5))
    full = place(ws, range_m=1.5, method="rds", seed=3)
    part = place(ws, range_m=1.5, method="rds", seed=3, coverage=0.9)
    assert 0.9 <= part.coverage_fraction <= 0.95
    assert part.n_guards < full.n_guards
    cert = certify(ws.sight_free, ws.targets, part.guards_rc, part.range_px)
    assert cert.n_seen >= math.ceil(0.9 * ws.n_targets) and cert.fraction == pytest.approx(part.coverage_fraction)


def _raw_cell_free(free: np.ndarray, point) -> bool:
    """Whether a continuous (row, col) point lies in a free cell of the raw map (a point on a
    cell edge or corner counts when any cell touching it is free)."""
    H, W = free.shape
    for dr in (-1e-7, 1e-7):
        for dc in (-1e-7, 1e-7):
            r, c = int(math.floor(point[0] + dr)), int(math.floor(point[1] + dc))
            if 0 <= r < H and 0 <= c < W and free[r, c]:
                return True
    return False


def test_paths_never_cross_a_raw_blocked_cell(shared_maps):
    grid = _crop(shared_maps)
    p = plan(grid, PlanParams(range_m=1.5, robots=2, routings=2))
    H = grid.shape[0]
    for robot in p.robots:
        rc = np.stack([H - robot.path_xy[:, 1] / grid.resolution_m, robot.path_xy[:, 0] / grid.resolution_m], 1)
        for a, b in zip(rc[:-1], rc[1:]):
            steps = max(2, int(np.linalg.norm(b - a) * 50))
            for t in np.linspace(0.0, 1.0, steps):
                assert _raw_cell_free(grid.free, a + t * (b - a)), (a, b, t)
    assert all(grid.free[r, c] for r, c in p.guards_rc)
    assert p.certificate["raw_fraction"] <= 1.0 and p.map_summary["cleanup"]["specks"] > 0


def test_defaults_leave_a_drawn_plan_unchanged():
    """Map B is drawn: nothing is a sliver or a speck, so the defaults plan exactly as raw
    (no routing time limit: routes a budget ended would depend on the machine's load)."""
    from gridplan.maps import default_map_path

    path = default_map_path().with_name("B.yaml")
    cleaned = plan(path, PlanParams(range_m=3.0, robots=2, routings=2, time_limit_s=None))
    raw = plan(path, PlanParams(range_m=3.0, robots=2, routings=2, map=RAW, time_limit_s=None))
    assert np.array_equal(cleaned.guards_rc, raw.guards_rc)
    assert [r.guards for r in cleaned.robots] == [r.guards for r in raw.robots]
    assert cleaned.certificate["raw_fraction"] == raw.certificate["raw_fraction"] == 1.0
    assert cleaned.map_summary["cleanup"]["dropped_target_cells"] == 0


def test_raw_figure_without_clean_up_changes_is_the_certificate():
    """Where the clean-up changes nothing (a generated map), the raw figure is taken from the
    certificate instead of certified twice: it equals a from-scratch raw certificate, also with
    cells left unseen (coverage target 0.9)."""
    from gridplan.mapgen import OfficeSpec, generate_office

    grid = generate_office(OfficeSpec(width_m=16.0, height_m=16.0, layout="RCR"), seed=2)
    _, ws = prepare(grid, PlanParams(range_m=1.5))
    assert ws.cleanup is not None and (ws.sight_free == grid.free).all() and (ws.targets == ws.raw_targets).all()
    for coverage in (1.0, 0.9):
        p = place(ws, range_m=1.5, method="bp", seed=0, coverage=coverage)
        raw = certify(grid.free, ws.raw_targets, p.guards_rc, p.range_px)
        assert p.raw_fraction == raw.fraction and p.raw_unseen_rc.tolist() == raw.unseen_rc.tolist()
    assert 0 < len(p.raw_unseen_rc) and p.raw_fraction < 1.0
