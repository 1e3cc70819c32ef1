"""2-opt on closed routes through a fixed depot."""
import numpy as np

from gridplan.kernels.two_opt import improves_at, pad_routes, two_opt_batch, two_opt_route, two_opt_routes
from gridplan.routing.local_search import route_length


def _dist(xy):
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def _is_two_optimal(route, d, depot):
    tour = [depot, *route, depot]
    for i in range(len(tour) - 1):
        for j in range(i + 2, len(tour) - 1):
            a, b, c, e = tour[i], tour[i + 1], tour[j], tour[j + 1]
            if d[a, b] + d[c, e] - d[a, c] - d[b, e] > 1e-9:
                return False
    return True


def test_two_opt_untangles_a_square():
    """The crossing tour 0-2-1-3-0 on a unit square becomes the perimeter."""
    d = _dist(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float))
    assert two_opt_route([2, 1, 3], d, depot=0) in ([1, 2, 3], [3, 2, 1])


def test_two_opt_convex_points_reach_the_optimum():
    """Points on a circle: the 2-optimal tour is the circle order, the optimum."""
    rng = np.random.default_rng(0)
    ang = np.sort(rng.random(12) * 2 * np.pi)
    xy = np.stack([np.cos(ang), np.sin(ang)], 1)
    d = _dist(xy)
    route = two_opt_route(list(rng.permutation(np.arange(1, 12))), d, depot=0)
    assert route in (list(range(1, 12)), list(range(11, 0, -1)))


def test_two_opt_batch_keeps_guards_depot_and_never_lengthens():
    """Mixed-length routes in one batch: same guards, depot at the ends, 2-optimal, no longer."""
    rng = np.random.default_rng(1)
    d = _dist(rng.random((40, 2)))
    perm = rng.permutation(np.arange(1, 40))
    routes = [perm[:3].tolist(), perm[3:20].tolist(), [], perm[20:21].tolist(), perm[21:].tolist()]
    out = two_opt_routes(routes, d, depot=0)
    for before, after in zip(routes, out):
        assert sorted(before) == sorted(after)
        assert route_length(after, d, 0) <= route_length(before, d, 0) + 1e-9
        assert _is_two_optimal(after, d, 0)
    tours, sizes = pad_routes(routes, 0)
    padded = two_opt_batch(tours, sizes, d)
    assert (padded[:, 0] == 0).all()
    for b, s in enumerate(sizes):
        assert (padded[b, 1 + s:] == 0).all()
    assert [two_opt_route(r, d, 0) for r in routes] == out


def test_two_opt_many_routes_equal_one_by_one():
    """More routes than one batch holds: each route's result is its own 2-opt's."""
    rng = np.random.default_rng(2)
    d = _dist(rng.random((30, 2)))
    routes = [rng.permutation(np.arange(1, 30))[:rng.integers(0, 29)].tolist() for _ in range(70)]
    assert two_opt_routes(routes, d, depot=0) == [two_opt_route(r, d, 0) for r in routes]


def test_improves_at_tells_whether_two_opt_would_change_a_locally_changed_tour():
    """A 2-opt optimal tour with one guard inserted: improves_at on the two new edges says
    exactly whether two_opt_route changes it (only moves removing a new edge can help)."""
    rng = np.random.default_rng(5)
    seen = set()
    for trial in range(60):
        xy = rng.random((14, 2)) * 10
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        route = two_opt_route(list(rng.permutation(np.arange(1, 13))), d, depot=0)
        q = int(rng.integers(0, len(route) + 1))
        changed = route[:q] + [13] + route[q:]
        says = improves_at(changed, [q, q + 1], d, depot=0)
        assert says == (two_opt_route(changed, d, 0) != changed)
        seen.add(says)
    assert seen == {True, False}
