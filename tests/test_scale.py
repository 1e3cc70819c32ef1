"""Planning resolution (coarse grid, certificate at the map's own) and the memory budget."""
import importlib

import numpy as np
import pytest

from gridplan.los import segments_free
from gridplan.certify import certify
from gridplan.cli import main
from gridplan.coarse import downsample_all, estimate_memory_bytes, planning_factor
from gridplan.errors import ParamError
from gridplan.mapgen import OfficeSpec, generate_office
from gridplan.params import PlanParams

P = importlib.import_module("gridplan.plan")


@pytest.fixture(scope="module")
def office():
    return generate_office(OfficeSpec(width_m=16, height_m=11, layout="RCR", room_width_m=(3.0, 4.5)), seed=3)


def _path_rc(grid, path_xy):
    x0, y0, _ = grid.origin
    rc = np.stack([grid.shape[0] - (path_xy[:, 1] - y0) / grid.resolution_m,
                   (path_xy[:, 0] - x0) / grid.resolution_m], axis=1)
    return np.round(rc * 2) / 2


@pytest.mark.parametrize("cell_m", [0.1, 0.15])
def test_coarse_plan_certified_at_full_resolution(office, cell_m):
    params = PlanParams(range_m=2.0, robots=2, routings=2, cell_m=cell_m)
    plan = P.plan(office, params)
    _, ws = P.prepare(office, params.replace(cell_m=None))
    # guards on fine configuration-space cells, and the exact certificate at 0.05 m is 1.0
    assert ws.cspace[plan.guards_rc[:, 0], plan.guards_rc[:, 1]].all()
    cert = certify(office.free, ws.reachable, plan.guards_rc, 2.0 / office.resolution_m)
    assert cert.fraction == 1.0 and plan.coverage_fraction == 1.0
    assert plan.map_summary["planning"]["factor"] == round(cell_m / 0.05)
    assert "planning grid" in plan.map_summary["planning"]["routes"]
    # every route: from the start back to it, collision-free on the fine map, length = polyline
    visited = sorted(g for r in plan.robots for g in r.guards)
    assert visited == list(range(len(plan.guards_rc)))
    for r in plan.robots:
        rc = _path_rc(office, r.path_xy)
        assert np.allclose(r.path_xy[0], plan.start_xy) and np.allclose(r.path_xy[-1], plan.start_xy)
        assert segments_free(ws.cspace, rc[:-1], rc[1:]).all()
        assert r.length_m == pytest.approx(P.polyline_length(r.path_xy))


def test_planning_factor():
    assert planning_factor((100, 100), 0.05, None, None) == 1
    assert planning_factor((100, 100), 0.05, 0.1, None) == 2
    assert planning_factor((4000, 4000), 0.05, None, 6_000_000) == 2
    assert planning_factor((1000, 1000), 0.05, None, 6_000_000) == 1
    with pytest.raises(ParamError, match="integer multiple"):
        planning_factor((100, 100), 0.05, 0.12, None)
    with pytest.raises(ParamError, match="integer multiple"):
        planning_factor((100, 100), 0.05, 0.02, None)


def test_downsample_is_conservative():
    rng = np.random.default_rng(0)
    free = rng.random((37, 41)) > 0.1
    coarse = downsample_all(free, 3)
    assert coarse.shape == (13, 14)
    for r, c in np.argwhere(coarse):
        assert free[3 * r : 3 * r + 3, 3 * c : 3 * c + 3].all() and 3 * r + 3 <= 37 and 3 * c + 3 <= 41


def test_memory_estimate_grows_linearly():
    a, b = (estimate_memory_bytes((n, n), 100.0) for n in (2000, 4000))
    assert 3.0 < (b - estimate_memory_bytes((1, 1), 100.0)) / (a - estimate_memory_bytes((1, 1), 100.0)) < 4.5
    assert estimate_memory_bytes((4000, 4000), 100.0) < 8 * 1024 ** 3


def test_too_large_refused_up_front(office):
    with pytest.raises(ParamError, match=r"needs about .* GiB.*memory_budget_gib=0.01.*cell_m"):
        P.plan(office, PlanParams(range_m=2.0, robots=2, routings=2, memory_budget_gib=0.01))


def test_cli_refusal_and_cell(tmp_path, capsys, office):
    from gridplan.maps import save_map

    path = save_map(office, tmp_path / "office.yaml")
    out = tmp_path / "out"
    assert main(["plan", str(path), "--range", "2", "--robots", "2", "--routings", "2",
                 "--memory-budget", "0.01", "--out", str(out), "--quiet"]) == 2
    assert "memory_budget_gib" in capsys.readouterr().err and not out.exists()
    assert main(["plan", str(path), "--range", "2", "--robots", "2", "--routings", "2", "--cell", "0.07",
                 "--out", str(out), "--quiet"]) == 2
    assert "integer multiple" in capsys.readouterr().err and not out.exists()


def test_certificate_at_a_large_range_is_the_segment_relation():
    """At a range past the old march threshold (150 cells) the shadow-cast windows are still
    the segment relation (checked on a sample of cells in range)."""
    from gridplan.kernels.exact import segments_from

    C = importlib.import_module("gridplan.certify")
    rng = np.random.default_rng(0)
    free = rng.random((420, 430)) > 0.002
    g = (210, 215)
    window = C.exact_window(free, g, 180.5)
    offsets = np.argwhere(C._in_range(180.5)) - 180
    offsets = offsets[rng.choice(len(offsets), 4000, replace=False)]
    seen = segments_from(free, g[0], g[1], offsets + g)
    assert (window[tuple((offsets + 180).T)] == seen).all() and 0 < seen.sum() < len(seen)


def test_coarse_placement_reports_the_planning_grids_pruning(office):
    from gridplan.coarse import make_coarse, place_coarse
    from gridplan.placement import place

    _, ws = P.prepare(office, PlanParams(range_m=2.0))
    cp = make_coarse(ws, 2)
    fine, _, _ = place_coarse(cp, range_m=2.0, method="rds", seed=4)
    on_coarse = place(cp.coarse, range_m=2.0, method="rds", seed=4)
    assert on_coarse.n_pruned_guards > 0
    assert fine.n_pruned_guards == on_coarse.n_pruned_guards
