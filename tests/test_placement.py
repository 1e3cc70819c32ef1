"""Sensing-location placement: known answers on tiny maps, certified coverage on real ones."""
import numpy as np
import pytest

from gridplan.certify import certify, exact_visible
from gridplan.errors import ParamError
from gridplan.maps import GridMap, load_map
from gridplan.placement import METHODS, BPParams, RDSParams, place
from gridplan.workspace import make_workspace

BOTH = ["rds", "bp"]


def _grid(free, resolution_m=1.0):
    return GridMap.from_array(np.asarray(free, bool), resolution_m=resolution_m)


def _check_certified(grid, placement, robot_radius_m=0.0):
    """Coverage by the exact reference (not the kernel) and guards inside the cspace."""
    ws = make_workspace(grid, robot_radius_m=robot_radius_m)
    g = placement.guards_rc
    assert ws.cspace[g[:, 0], g[:, 1]].all()
    cert = certify(grid.free, ws.reachable, g, placement.range_px)
    assert cert.n_targets == placement.n_targets
    assert cert.n_seen == placement.n_observable
    assert placement.coverage_fraction == 1.0
    unseen = {tuple(rc) for rc in cert.unseen_rc}
    assert unseen == {tuple(rc) for rc in placement.unobservable_rc}


@pytest.mark.parametrize("method", BOTH)
def test_place_room_smaller_than_range_one_guard(method):
    """An empty room whose diagonal is shorter than the range needs one guard."""
    grid = _grid(np.ones((10, 12), bool))
    p = place(grid, range_m=20.0, method=method, seed=3)
    assert p.n_guards == 1
    _check_certified(grid, p)


@pytest.mark.parametrize("method", BOTH)
def test_place_l_corridor_needs_two(method):
    """An L-shaped corridor whose two ends are farther apart than twice the range."""
    free = np.zeros((30, 30), bool)
    free[:4, :] = True
    free[:, :4] = True
    grid = _grid(free)
    p = place(grid, range_m=15.0, method=method, seed=0)
    assert p.n_guards >= 2
    _check_certified(grid, p)


@pytest.mark.parametrize("method", BOTH)
def test_place_closed_room_is_unreachable_not_a_failure(method):
    """A room with no door is reported unreachable; the rest is fully covered."""
    free = np.ones((12, 25), bool)
    free[:, 12] = False
    grid = GridMap.from_array(free, resolution_m=1.0)
    p = place(grid, range_m=30.0, method=method, seed=1, depot=(3.5, 5.5))
    assert p.n_unreachable == 12 * 12
    assert p.n_targets == 12 * 12
    _check_certified(grid, p)


@pytest.mark.parametrize("method", BOTH)
def test_place_narrow_door_unobservable_cells_reported(method):
    """Behind a door narrower than the robot, cells no cspace cell sees are unobservable."""
    free = np.ones((15, 40), bool)
    free[:, 20] = False
    free[7, 20] = True  # a one-cell door: the robot (radius 2 cells) cannot pass
    grid = _grid(free)
    p = place(grid, range_m=6.0, method=method, seed=0, depot=(5.5, 7.5), robot_radius_m=2.0)
    assert p.n_unobservable > 0
    ws = make_workspace(grid, depot_xy=(5.5, 7.5), robot_radius_m=2.0)
    guards_possible = np.argwhere(ws.cspace)
    for rc in p.unobservable_rc[:5]:  # brute force: really no cspace cell sees it
        assert not any(exact_visible(grid.free, g, rc, p.range_px) for g in guards_possible)
    _check_certified(grid, p, robot_radius_m=2.0)


REAL = [
    ("movingai/room-32-32-4.map", 0.1, 2.0),
    ("movingai/maze-128-128-10.map", 0.1, 3.0),
    ("ros/lse_arena.yaml", None, 2.0),
]


@pytest.mark.parametrize("method", BOTH)
@pytest.mark.parametrize("name,resolution_m,range_m", REAL, ids=[r[0] for r in REAL])
def test_place_real_maps_certified_and_deterministic(shared_maps, name, resolution_m, range_m, method):
    """Real maps: exact certificate 1.0, guards in cspace, same seed same guards, seeds differ."""
    grid = load_map(shared_maps / name, resolution_m=resolution_m)
    ws = make_workspace(grid)
    a = place(ws, range_m=range_m, method=method, seed=7)
    _check_certified(grid, a)
    b = place(ws, range_m=range_m, method=method, seed=7)
    c = place(ws, range_m=range_m, method=method, seed=8)
    assert np.array_equal(a.guards_rc, b.guards_rc)
    assert not np.array_equal(a.guards_rc, c.guards_rc)
    assert np.allclose(a.guards_xy, grid.cell_to_world(a.guards_rc))


@pytest.mark.parametrize("range_m", [0.0, -1.0, float("nan"), float("inf"), 0.5, "3", True])
def test_place_bad_range(range_m):
    """Range must be a finite positive number of at least one cell."""
    with pytest.raises(ParamError, match="range_m"):
        place(_grid(np.ones((5, 5), bool)), range_m=range_m, method="rds", seed=0)


def test_place_unknown_method_lists_known():
    """An unknown method name is refused with the known names."""
    with pytest.raises(ParamError, match="bp, rds"):
        place(_grid(np.ones((5, 5), bool)), range_m=3.0, method="greedy", seed=0)


def test_place_params_of_wrong_type():
    """Params must be the chosen method's dataclass."""
    with pytest.raises(ParamError, match="RDSParams"):
        place(_grid(np.ones((5, 5), bool)), range_m=3.0, method="rds", seed=0, params=BPParams())


@pytest.mark.parametrize("make", [lambda: RDSParams(k=0), lambda: BPParams(d_b_m=-1.0), lambda: BPParams(k=2.5),
                                  lambda: BPParams(crumb_cells=-1)])
def test_params_validated(make):
    """Params dataclasses refuse bad values."""
    with pytest.raises(ParamError):
        make()


@pytest.mark.parametrize("seed", [-1, 1.5, None, True])
def test_place_bad_seed(seed):
    """The seed is a non-negative integer."""
    with pytest.raises(ParamError, match="seed"):
        place(_grid(np.ones((5, 5), bool)), range_m=3.0, method="rds", seed=seed)


def test_registry_names():
    """Both methods are registered by name."""
    assert set(METHODS) >= {"rds", "bp"}


@pytest.mark.parametrize("method", BOTH)
def test_prune_drops_only_redundant_guards_and_stays_certified(shared_maps, method):
    """Pruning keeps a subset of the method's own guards (same seed, same method run), in
    their order, and the result is still certified 1.0; off, the method runs as published."""
    grid = load_map(shared_maps / "movingai/room-32-32-4.map", resolution_m=0.1)
    ws = make_workspace(grid)
    params = RDSParams if method == "rds" else BPParams
    off = place(ws, range_m=1.0, method=method, seed=2, params=params(prune=False))
    on = place(ws, range_m=1.0, method=method, seed=2, params=params(prune=True))
    _check_certified(grid, on)
    _check_certified(grid, off)
    assert off.n_pruned_guards == 0 and "prune" not in off.phase_s
    assert "prune" in on.phase_s and on.n_pruned_guards > 0
    method_guards = [tuple(g) for g in off.guards_rc[: off.n_guards - off.n_repair_guards]]
    kept = [tuple(g) for g in on.guards_rc[: on.n_guards - on.n_repair_guards]]
    assert len(kept) + on.n_pruned_guards == len(method_guards)
    positions = [method_guards.index(g) for g in kept]
    assert positions == sorted(positions)


def test_prune_two_guards_one_room():
    """Two guards that each see the whole room: one is redundant."""
    grid = _grid(np.ones((6, 6), bool))
    ws = make_workspace(grid)
    from gridplan.placement._state import CoverState
    from gridplan.placement.prune import prune_redundant

    state = CoverState(ws, 20.0)
    for rc in [(0, 0), (5, 5)]:
        state.add_guard(rc, state.kernel.windows([rc])[0])
    assert prune_redundant(state, np.random.default_rng(0)) == 1
    assert len(state.guards) == len(state.windows) == 1


@pytest.mark.parametrize("make", [lambda: RDSParams(prune="yes"), lambda: BPParams(prune=1)])
def test_prune_option_validated(make):
    """prune is a boolean."""
    with pytest.raises(ParamError, match="prune"):
        make()


def test_bp_crumbs_left_to_rds_steps_stay_certified(shared_maps):
    """BP with every region by the paper's rules (crumb_cells=0) and with crumbs left to RDS
    steps: both certified; the crumb guards are counted in their own phase."""
    grid = load_map(shared_maps / "ros/lse_arena.yaml")
    ws = make_workspace(grid)
    for crumb_cells in (0, 64):
        p = place(ws, range_m=1.0, method="bp", seed=2, params=BPParams(crumb_cells=crumb_cells))
        _check_certified(grid, p)
        assert "crumbs" in p.phase_s


def test_nearest_goal_path_is_a_shortest_path():
    """BP's numba Dijkstra finds scikit-image MCP_Geometric's cost (the search it replaced),
    along a path of 8-neighbour steps through passable cells ending on a goal."""
    from skimage.graph import MCP_Geometric

    from gridplan.kernels.gridpath import nearest_goal_path

    rng = np.random.default_rng(8)
    for _ in range(30):
        passable = rng.random((30, 40)) > 0.3
        start = tuple(np.argwhere(passable)[0])
        goals = np.argwhere(passable)[rng.choice(passable.sum(), 4, replace=False)]
        goal = np.zeros_like(passable)
        goal[goals[:, 0], goals[:, 1]] = True
        path, cost = nearest_goal_path(passable, goal, *start)
        mcp = MCP_Geometric(np.where(passable, 1.0, np.inf))
        costs, _ = mcp.find_costs([start])
        best = costs[goals[:, 0], goals[:, 1]].min()
        if not np.isfinite(best):
            assert len(path) == 0
            continue
        assert np.isclose(cost, best)
        steps = np.diff(path, axis=0)
        assert (np.abs(steps).max(axis=1) == 1).all() and passable[path[:, 0], path[:, 1]].all()
        assert tuple(path[0]) == start and goal[path[-1, 0], path[-1, 1]]
        assert np.isclose(np.where(np.abs(steps).sum(axis=1) == 2, np.sqrt(2), 1.0).sum(), cost)
