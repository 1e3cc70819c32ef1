"""solve_minmax: optimal on tiny instances, valid routes, the distances= path, bad input."""
import itertools

import numpy as np
import pytest

from gridplan.errors import ParamError
from gridplan.routing import LocalSearchParams, RoutingParams, solve_minmax
from gridplan.routing.local_search import minmax_local_search, nearest_points, route_length


def _dist(xy):
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def _brute_force_minmax(d, m):
    """Exact MinMax optimum, depot 0, by trying every assignment and every order."""
    guards = range(1, len(d))
    tsp = {}

    def best_tour(sub):
        if sub not in tsp:
            tsp[sub] = min((route_length(p, d, 0) for p in itertools.permutations(sub)), default=0.0)
        return tsp[sub]

    return min(max(best_tour(tuple(g for g, lab in zip(guards, labels) if lab == r)) for r in range(m))
               for labels in itertools.product(range(m), repeat=len(d) - 1))


def _check_routes(res, n, m, depot, d):
    visited = sorted(g for r in res.routes for g in r)
    assert visited == [i for i in range(n) if i != depot]
    assert len(res.routes) == m
    for closed in res.closed_routes():
        assert closed[0] == depot and closed[-1] == depot
    np.testing.assert_allclose(res.lengths, [route_length(r, d, depot) for r in res.routes])
    assert res.longest == pytest.approx(res.lengths.max())
    assert res.longest >= res.lower_bound - 1e-9
    assert res.improved.longest <= res.paper.longest + 1e-9


@pytest.mark.parametrize("instance", range(4))
def test_improved_hits_brute_force_optimum_on_7_points(instance):
    """7 points, 2 robots: the improved pipeline finds the exact optimum (Euclidean and matrix)."""
    xy = np.random.default_rng(instance).random((7, 2))
    d = _dist(xy)
    opt = _brute_force_minmax(d, 2)
    assert solve_minmax(xy, m=2, seeds=8).longest == pytest.approx(opt)
    assert solve_minmax(xy, m=2, seeds=8, distances=d).longest == pytest.approx(opt)


@pytest.mark.parametrize("m", [1, 3])
def test_routes_visit_every_point_once_from_the_depot(m):
    """Every point but the depot is on exactly one route; lengths and seeds are consistent."""
    xy = np.random.default_rng(10 + m).random((20, 2)) * 50
    res = solve_minmax(xy, depot=5, m=m, seeds=[3, 1, 4, 6])
    _check_routes(res, 20, m, 5, _dist(xy))
    assert res.seeds == (3, 1, 4, 6) and res.best_seed in res.seeds
    assert res.per_seed_longest.shape == (4,)
    assert res.longest <= res.per_seed_longest.min() + 1e-9     # polished / route-first
    assert res.lower_bound >= 2 * _dist(xy)[5].max() - 1e-9
    assert res.lower_bound_kind in ("farthest", "held_karp")


def test_distances_matrix_is_used_for_lengths():
    """A graph metric (shortest paths of a sparse graph) drives the routes and their lengths."""
    rng = np.random.default_rng(2)
    xy = rng.random((20, 2))
    w = np.where(rng.random((20, 20)) < 0.3, _dist(xy), np.inf)
    w = np.minimum(w, w.T)
    np.fill_diagonal(w, 0.0)
    for i in range(19):                          # a chain keeps it connected
        w[i, i + 1] = w[i + 1, i] = min(w[i, i + 1], 1.5 * _dist(xy)[i, i + 1])
    for k in range(20):                          # Floyd-Warshall
        w = np.minimum(w, w[:, k:k + 1] + w[k:k + 1, :])
    res = solve_minmax(xy, m=3, seeds=4, distances=w)
    _check_routes(res, 20, 3, 0, w)


def test_fewer_guards_than_robots_leaves_robots_idle():
    """2 guards, 5 robots: one guard each, 3 idle robots reported, lower bound met."""
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 1.0]])
    res = solve_minmax(xy, m=5, seeds=2)
    assert res.idle_robots == 3 and "3 robots stay at the depot" in res.note
    assert res.longest == pytest.approx(6.0) == res.lower_bound
    assert solve_minmax(xy[:1], m=2).routes == ((), ())


def test_local_search_balances_two_arms():
    """Everything on one robot: the MinMax moves hand one arm to the idle robot."""
    xy = np.array([[0.0, 0.0], [1, 0], [2, 0], [-1, 0], [-2, 0]])
    routes, lengths = minmax_local_search([[1, 2, 3, 4], []], _dist(xy), 0, LocalSearchParams())
    assert sorted(lengths) == [4.0, 4.0]


def test_nearest_points_match_a_sort_of_each_row():
    """Each row: the k nearest other points by distance (ties by index), never the depot."""
    rng = np.random.default_rng(3)
    d = _dist(np.round(rng.random((12, 2)) * 4))          # rounded: many equal distances
    near = nearest_points(d, depot=2, k=4)
    for i in range(12):
        if i == 2:
            continue
        order = [j for j in np.argsort(d[i], kind="stable") if j not in (i, 2)]
        assert near[i].tolist() == order[:4]
    assert nearest_points(d, depot=2, k=None).shape == (12, 10)
    assert nearest_points(d, depot=2, k=50).shape == (12, 10)


def _single_moves(routes, r):
    """Every relocation and exchange of a guard of route ``r``, as new route lists."""
    for p, g in enumerate(routes[r]):
        for s in range(len(routes)):
            if s == r:
                continue
            for q in range(len(routes[s]) + 1):                  # relocate g into s at q
                new = [list(x) for x in routes]
                new[r].pop(p)
                new[s].insert(q, g)
                yield r, s, new
            for q in range(len(routes[s])):                      # exchange g with routes[s][q]
                new = [list(x) for x in routes]
                new[r][p], new[s][q] = new[s][q], new[r][p]
                yield r, s, new


@pytest.mark.parametrize("seed", range(4))
def test_full_local_search_ends_where_no_single_move_shortens_the_longest_route(seed):
    """neighbours=None: at the end no relocation or exchange from the longest route makes the
    longer of the two changed routes shorter than the longest route (checked by brute force)."""
    rng = np.random.default_rng(seed)
    d = _dist(rng.random((16, 2)) * 10)
    start = [list(map(int, c)) for c in np.array_split(rng.permutation(np.arange(1, 16)), 3)]
    routes, lengths = minmax_local_search(start, d, 0, LocalSearchParams(neighbours=None))
    assert sorted(g for r in routes for g in r) == list(range(1, 16))
    assert lengths == [route_length(r, d, 0) for r in routes]
    r = int(np.argmax(lengths))
    for r, s, new in _single_moves(routes, r):
        assert max(route_length(new[r], d, 0), route_length(new[s], d, 0)) >= lengths[r] - 1e-9


def test_candidate_lists_only_change_how_far_the_search_looks():
    """Few neighbours still give valid routes no longer than the start; with every point as a
    neighbour the search is the full one."""
    rng = np.random.default_rng(7)
    d = _dist(rng.random((40, 2)) * 10)
    start = [list(map(int, c)) for c in np.array_split(rng.permutation(np.arange(1, 40)), 4)]
    start_longest = max(route_length(r, d, 0) for r in start)
    full = minmax_local_search(start, d, 0, LocalSearchParams(neighbours=None))
    assert minmax_local_search(start, d, 0, LocalSearchParams(neighbours=38)) == full
    few_routes, few = minmax_local_search(start, d, 0, LocalSearchParams(neighbours=3))
    assert sorted(g for r in few_routes for g in r) == list(range(1, 40))
    assert max(few) <= start_longest


@pytest.mark.parametrize("kwargs, match", [
    (dict(m=0), "m must be >= 1"),
    (dict(m=2.5), "m must be an integer"),
    (dict(m=True), "m must be an integer"),
    (dict(m=2, depot=9), "depot"),
    (dict(m=2, seeds=0), "seeds must be >= 1"),
    (dict(m=2, seeds=[1, 1]), "distinct"),
    (dict(m=2, distances=np.zeros((3, 3))), r"shape \(4, 4\)"),
])
def test_bad_parameters_raise_param_error(kwargs, match):
    """Each bad value raises ParamError naming it."""
    with pytest.raises(ParamError, match=match):
        solve_minmax(np.random.default_rng(0).random((4, 2)), **kwargs)


def test_bad_distances_raise_param_error():
    """NaN, negative, unreachable (naming the point) and bad points are refused."""
    xy = np.random.default_rng(0).random((4, 2))
    d = _dist(xy)
    for value, match in ((np.nan, "NaN"), (-1.0, "negative")):
        bad = d.copy()
        bad[1, 2] = bad[2, 1] = value
        with pytest.raises(ParamError, match=match):
            solve_minmax(xy, m=2, distances=bad)
    bad = d.copy()
    bad[0, 3] = bad[3, 0] = np.inf
    with pytest.raises(ParamError, match="point 3 is unreachable"):
        solve_minmax(xy, m=2, distances=bad)
    with pytest.raises(ParamError, match="points must have shape"):
        solve_minmax(xy[:, :1], m=2)
    with pytest.raises(ParamError, match="not finite"):
        solve_minmax(np.array([[0.0, 0.0], [np.nan, 1.0]]), m=1)


def test_default_params_run():
    """RoutingParams() with no arguments is what params=None means."""
    xy = np.random.default_rng(3).random((20, 2))
    a = solve_minmax(xy, m=3, seeds=4)
    b = solve_minmax(xy, m=3, seeds=4, params=RoutingParams())
    assert a.routes == b.routes


def test_two_opt_split_over_cores_gives_the_same_tours():
    """The seed-parallel 2-opt of solve_minmax (slices from threads) == one call."""
    from gridplan.kernels.two_opt import two_opt_routes
    from gridplan.routing.solve import _two_opt_on_cores

    rng = np.random.default_rng(11)
    d = _dist(rng.random((60, 2)) * 10)
    routes = [list(map(int, rng.permutation(np.arange(1, 60))[:int(rng.integers(0, 20))])) for _ in range(70)]
    assert _two_opt_on_cores(routes, d, 0) == two_opt_routes(routes, d, 0)


@pytest.mark.parametrize("k", [4, None])
def test_compiled_local_search_equals_the_reference(k):
    """numba MinMax moves (kernels/minmax_ls.py) = the NumPy reference, move for move."""
    from gridplan.routing.local_search import minmax_local_search_reference
    rng = np.random.default_rng(11)
    xy = rng.random((60, 2)) * 10
    d = _dist(xy)
    params = LocalSearchParams(neighbours=k)
    near = nearest_points(d, 0, k)
    for trial in range(4):
        labels = rng.integers(0, 3 + trial % 2, 59)
        routes = [[g for g, lab in zip(range(1, 60), labels) if lab == r] for r in range(3 + trial % 2)]
        a = minmax_local_search(routes, d, 0, params, nearest=near)
        b = minmax_local_search_reference(routes, d, 0, params, nearest=near)
        assert a[0] == b[0]
        np.testing.assert_allclose(a[1], b[1])


def test_nearest_points_is_the_stable_sort_of_each_row():
    """The partition per row gives what a stable sort of each row gives: nearest first, ties
    (integer lengths, unreachable pairs) by index, the point itself and the docks left out."""
    from gridplan.routing.local_search import nearest_points

    rng = np.random.default_rng(0)
    for trial in range(60):
        N, k = int(rng.integers(3, 300)), int(rng.integers(1, 40))
        d = rng.integers(0, 6, (N, N)).astype(float) if trial % 2 else rng.random((N, N))
        d[rng.random((N, N)) < 0.05] = np.inf
        docks = rng.choice(N, size=int(rng.integers(1, 4)), replace=False)
        is_dock = np.zeros(N, bool)
        is_dock[docks] = True
        keep = N - 1 - len(docks)
        if not 1 <= k < keep:
            continue
        order = np.argsort(d, axis=1, kind="stable")
        others = (order != np.arange(N)[:, None]) & ~is_dock[order]
        want = np.take_along_axis(order, np.argsort(~others, axis=1, kind="stable")[:, :k], axis=1)
        assert (nearest_points(d, docks, k) == want).all()
