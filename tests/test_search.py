"""The routing time budget and the anytime ruin-and-recreate search (issue 24)."""
import time

import numpy as np
import pytest

from gridplan.errors import ParamError
from gridplan.params import PlanParams
from gridplan.routing import RoutingParams, solve_minmax
from gridplan.routing.local_search import route_length
from gridplan.routing.params import SearchParams
from gridplan.routing.route_first import score
from gridplan.routing.search import ruin_recreate
from test_solve_minmax import _brute_force_minmax  # the exact MinMax optimum by enumeration

# what the search may overrun its deadline by: one chunk (search.CHUNK_S) and the copy-out,
# with room for a loaded 2-core machine
OVERHEAD_S = 0.25


def _dist(xy):
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def _valid(routes, n, docks=(0,)):
    return sorted(g for r in routes for g in r) == [i for i in range(n) if i not in docks]


def test_a_tiny_budget_ends_the_search_on_time_with_valid_routes():
    """A deadline 0.2 s away: back within the overhead, every guard once, no worse, 'budget'."""
    xy = np.random.default_rng(1).uniform(0, 100, (400, 2))
    d = _dist(xy)
    start = [list(range(1 + k, 400, 4)) for k in range(4)]
    ruin_recreate(start, d, [0] * 4, SearchParams(iters_per_guard=1))       # load the kernel
    t = time.perf_counter()
    out = ruin_recreate(start, d, [0] * 4, SearchParams(iters_per_guard=10_000), deadline=t + 0.2)
    wall = time.perf_counter() - t
    assert out.stopped_by == "budget" and out.iterations > 0
    assert wall <= 0.2 + OVERHEAD_S
    assert _valid(out.routes, 400)
    assert score(out.routes, d, 0)[0] < score(start, d, 0)[0]


def test_small_instances_converge_the_same_way_twice():
    """No deadline (or a far one): 'converged', the same routes each time, well before the cap."""
    xy = np.random.default_rng(2).uniform(0, 100, (40, 2))
    d = _dist(xy)
    start = [list(range(1, 20)), list(range(20, 40)), []]
    params = SearchParams(seed=3)
    a = ruin_recreate(start, d, 0, params)
    b = ruin_recreate(start, d, 0, params, deadline=time.perf_counter() + 60)
    assert a.stopped_by == b.stopped_by == "converged"
    assert a.routes == b.routes and a.iterations == b.iterations < params.iters_per_guard * 39
    assert _valid(a.routes, 40) and a.routes != start
    assert score(a.routes, d, 0) < score(start, d, 0)


@pytest.mark.parametrize("instance", range(3))
def test_the_search_alone_reaches_the_brute_force_optimum(instance):
    """7 points, 2 robots, from all guards on one route: the exact optimum."""
    xy = np.random.default_rng(20 + instance).random((7, 2))
    d = _dist(xy)
    out = ruin_recreate([list(range(1, 7)), []], d, 0, SearchParams())
    assert max(route_length(r, d, 0) for r in out.routes) == pytest.approx(_brute_force_minmax(d, 2))


# the shapes of test_solve_minmax.py's SOM runs (20 points, m = 3, 4 seeds): no new JAX compilation
XY = np.random.default_rng(13).random((20, 2)) * 50
SEEDS = [3, 1, 4, 6]


def test_solve_minmax_says_how_the_time_was_spent():
    """Phases timed, the search converged on a small set (deterministic), no worse than without
    it, the paper's SOM + 2-opt untouched."""
    res = solve_minmax(XY, depot=5, m=3, seeds=SEEDS)
    assert res.stopped_by == "converged" and res.search_iterations > 0
    assert {"som", "two_opt", "moves", "construct", "search", "bound", "total"} <= set(res.timings_s)
    assert res.routes == solve_minmax(XY, depot=5, m=3, seeds=SEEDS).routes
    off = solve_minmax(XY, depot=5, m=3, seeds=SEEDS, params=RoutingParams(search=SearchParams(enabled=False)))
    assert off.search_iterations == 0 and "search" not in off.timings_s
    assert res.longest <= off.longest + 1e-9
    assert res.paper.longest == off.paper.longest


def test_solve_minmax_holds_a_short_budget():
    """time_limit_s = 0.3 and a search that would not stop: routing (JAX compilation aside)
    ends near the limit and says 'budget'."""
    endless = SearchParams(iters_per_guard=10**7, patience_per_guard=10**7)
    res = solve_minmax(XY, depot=5, m=3, seeds=SEEDS, params=RoutingParams(time_limit_s=0.3, search=endless))
    assert res.stopped_by == "budget"
    assert res.timings_s["total"] - res.timings_s.get("compile", 0.0) <= 0.3 + OVERHEAD_S
    assert _valid(res.routes, 20, docks=(5,))


@pytest.mark.parametrize("value", [0, -1, "10", float("inf"), True])
def test_bad_time_limits_are_refused(value):
    with pytest.raises(ParamError, match="time_limit_s"):
        PlanParams(time_limit_s=value)
    with pytest.raises(ValueError, match="time_limit_s"):
        RoutingParams(time_limit_s=value)


def test_time_limit_from_a_config():
    assert PlanParams.from_dict({"time_limit_s": None}).time_limit_s is None
    assert PlanParams.from_dict({"time_limit_s": 2.5, "search": {"seed": 1}}).search.seed == 1
    with pytest.raises(ParamError, match="search"):
        PlanParams.from_dict({"search": {"max_string": 0}})


def test_cli_time_limit_flag_reaches_the_plan_params():
    from gridplan.cli import _plan_params, build_parser

    args = build_parser().parse_args(["plan", "--time-limit", "2.5"])
    assert _plan_params(args).time_limit_s == 2.5
    with pytest.raises(ParamError, match="time_limit_s"):
        _plan_params(build_parser().parse_args(["plan", "--time-limit", "0"]))


def test_plan_json_says_how_routing_spent_its_time(tmp_path):
    """A tiny plan: plan.json's routing section and routing_<phase>_s timings."""
    import json

    from gridplan.outputs import write_plan
    from gridplan.plan import plan

    import gridplan

    free = np.zeros((42, 82), bool)                 # test_plan.py's two rooms and params
    free[1:41, 1:40] = free[1:41, 42:81] = True
    free[18:24, 40:42] = True
    p = plan(gridplan.GridMap.from_array(free, resolution_m=0.1), PlanParams(range_m=2.0, robots=2, routings=2))
    assert p.routing["stopped_by"] == "converged" and p.routing["time_limit_s"] == 10.0
    write_plan(p, tmp_path, formats=("json",))
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["routing"] == p.routing
    assert {"routing_som_s", "routing_search_s", "routing_bound_s"} <= set(data["timings_s"])


def test_the_time_limit_cuts_the_som_seeds_and_says_so(monkeypatch):
    """With no SOM share left after the first chunk (one seed per core: 2 here), only those
    seeds run: their routes are the ones a full batch gives them, the result names the cut,
    'budget'."""
    import gridplan.routing.solve as solve

    xy = np.random.default_rng(4).uniform(0, 50, (40, 2))
    full = solve_minmax(xy, m=3, seeds=6, params=RoutingParams(time_limit_s=None))
    assert full.seeds == tuple(range(6)) and full.note == ""
    monkeypatch.setattr(solve, "SOM_SHARE", 0.0)
    monkeypatch.setattr(solve, "SOM_S_PER_GUARD2", 0.0)     # no size rule: the first chunk runs
    monkeypatch.setattr(solve, "cpu_workers", lambda: 2)
    monkeypatch.setattr(solve, "som_backend", lambda: "numba")
    cut = solve_minmax(xy, m=3, seeds=6, params=RoutingParams(time_limit_s=10.0))
    run = len(cut.seeds)
    assert cut.seeds == (0, 1) and cut.stopped_by == "budget"
    assert "the time limit ran 2 of 6 routing seeds" in cut.note
    np.testing.assert_allclose(cut.paper.per_seed_longest, full.paper.per_seed_longest[:run])
    np.testing.assert_allclose(cut.improved.per_seed_longest, full.improved.per_seed_longest[:run])
    assert _valid(cut.routes, 40)


def test_no_som_seed_when_one_would_spend_its_share(monkeypatch, tmp_path):
    """A time limit too short for one SOM seed (by the size rule): route-first + search only,
    every guard routed, no paper figure, and the plan, its summary and plan.json say so."""
    import json

    import gridplan
    import gridplan.routing.solve as solve
    from gridplan.cli import _summary
    from gridplan.outputs import write_plan
    from gridplan.plan import plan

    xy = np.random.default_rng(5).uniform(0, 50, (60, 2))
    monkeypatch.setattr(solve, "SOM_S_PER_GUARD2", 1.0)      # one seed: an hour per 60 guards
    res = solve_minmax(xy, m=3, seeds=4, params=RoutingParams(time_limit_s=5.0))
    assert res.paper is None and res.seeds == () and res.constructor == "route_first"
    assert res.stopped_by == "budget" and "no SOM seed ran" in res.note
    assert _valid(res.routes, 60)
    assert solve_minmax(xy, m=3, seeds=4, params=RoutingParams(time_limit_s=None)).paper is not None

    free = np.zeros((42, 82), bool)
    free[1:41, 1:40] = free[1:41, 42:81] = True
    free[18:24, 40:42] = True
    p = plan(gridplan.GridMap.from_array(free, resolution_m=0.1), PlanParams(range_m=2.0, robots=2, routings=2))
    assert p.longest_paper_m is None and p.runs == () and p.seeds["routing_seed"] is None
    longest = next(line for line in _summary(p).splitlines() if line.startswith("longest"))
    assert "no SOM seed ran" in p.note and "paper" not in longest
    write_plan(p, tmp_path, formats=("json", "csv"))
    assert json.loads((tmp_path / "plan.json").read_text())["longest_paper_m"] is None


def test_a_search_cut_short_by_the_limit_says_a_longer_one_would_help():
    """A limit that leaves the search a few iterations a guard: the note asks for a longer one."""
    xy = np.random.default_rng(6).uniform(0, 100, (300, 2))
    res = solve_minmax(xy, m=3, seeds=1, params=RoutingParams(time_limit_s=0.05))
    assert res.stopped_by == "budget" and res.search_iterations < 50 * 299
    assert "a longer time limit (--time-limit) would likely shorten the routes" in res.note
    assert "--time-limit" not in solve_minmax(xy, m=3, seeds=1, params=RoutingParams(time_limit_s=None)).note
