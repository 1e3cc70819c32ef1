"""Route-first kernels: tours, the optimal split, Or-opt on routes, the lower bound, tidy-up."""
import csv
import itertools
from pathlib import Path

import numpy as np
import pytest

from gridplan.kernels import tsp
from gridplan.routing import solve_minmax
from gridplan.routing.local_search import nearest_points, route_length
from gridplan.routing.route_first import tidy
from gridplan.routing.solve import lower_bound

MTSP = Path(__file__).resolve().parents[2] / "shared" / "mtsp"


def _dist(xy):
    return np.linalg.norm(xy[:, None] - xy[None], axis=-1)


def _tour_length(t, d):
    return float(d[t, np.roll(t, -1)].sum())


def test_tour_is_a_permutation_and_kicks_never_lengthen_it():
    xy = np.random.default_rng(1).uniform(0, 100, (120, 2))
    d = _dist(xy)
    nb = tsp.neighbours(d, 8)
    plain = tsp.tsp_tour(d, nb, seed=0, kicks=0)
    kicked = tsp.tsp_tour(d, nb, seed=0, kicks=500)
    assert sorted(plain.tolist()) == sorted(kicked.tolist()) == list(range(120))
    assert _tour_length(kicked, d) <= _tour_length(plain, d) + 1e-9
    assert np.array_equal(kicked, tsp.tsp_tour(d, nb, seed=0, kicks=500))    # deterministic


def test_tour_is_optimal_on_8_points():
    xy = np.random.default_rng(4).uniform(0, 10, (8, 2))
    d = _dist(xy)
    best = min(_tour_length(np.array((0, *p)), d) for p in itertools.permutations(range(1, 8)))
    t = tsp.tsp_tour(d, tsp.neighbours(d, 7), kicks=200)
    assert _tour_length(t, d) == pytest.approx(best)


@pytest.mark.parametrize("m", [2, 3])
def test_split_is_the_best_cut_of_the_cycle(m):
    """Brute force over every start and every set of at most m arcs of the guard cycle."""
    xy = np.random.default_rng(m).uniform(0, 10, (10, 2))
    d = _dist(xy)
    tour = np.array([0, 3, 7, 1, 9, 2, 5, 8, 4, 6])
    seq = tour[1:]
    n = len(seq)
    best = np.inf
    for s in range(n):
        rot = np.roll(seq, -s)
        for k in range(1, m + 1):
            for cuts in itertools.combinations(range(1, n), k - 1):
                parts = np.split(rot, cuts)
                best = min(best, max(route_length(p, d, 0) for p in parts))
    routes = tsp.split_tour(tour, d, 0, m)
    assert len(routes) == m and sorted(sum(routes, [])) == list(range(1, 10))
    assert max(route_length(r, d, 0) for r in routes) == pytest.approx(best, rel=1e-7)


def test_improve_route_never_longer():
    xy = np.random.default_rng(7).uniform(0, 10, (40, 2))
    d = _dist(xy)
    rng = np.random.default_rng(0)
    for _ in range(5):
        r = rng.permutation(np.arange(1, 40)).tolist()
        out = tsp.improve_route(r, d, 0)
        assert sorted(out) == sorted(r)
        assert route_length(out, d, 0) <= route_length(r, d, 0) + 1e-9


def test_argsort_orders_as_numbas_argsort():
    """The bound's argsort is numba's quicksort written out: the same permutation, ties and NaN
    included (which point takes a tied depot end changes the subgradient)."""
    import numba

    reference = numba.njit(lambda a: np.argsort(a))
    rng = np.random.default_rng(0)
    for n in (0, 1, 2, 15, 16, 17, 40, 300):
        for a in (rng.integers(0, 4, n).astype(float), rng.random(n), np.arange(n, dtype=float)[::-1].copy(),
                  np.where(rng.random(n) < 0.1, np.nan, rng.integers(0, 9, n).astype(float))):
            assert np.array_equal(tsp._argsort(a), reference(a))


def test_lower_bound_below_brute_force_optimum():
    from test_solve_minmax import _brute_force_minmax  # tests/ is on sys.path (rootdir conftest, no package)
    for seed in range(3):
        xy = np.random.default_rng(seed).random((7, 2))
        d = _dist(xy)
        for m in (1, 2):
            lb, kind = lower_bound(d, 0, m)
            assert lb <= _brute_force_minmax(d, m) + 1e-9


def _load_tsplib(path):
    xy, on = [], False
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if line.startswith("NODE_COORD_SECTION"):
            on = True
        elif line.startswith("EOF"):
            break
        elif on and line:
            xy.append([float(v) for v in line.split()[1:3]])
    return np.array(xy)


@pytest.mark.skipif(not (MTSP / "best_known_minmax.csv").exists(), reason="../shared/mtsp missing")
def test_lower_bound_never_exceeds_best_known():
    with open(MTSP / "best_known_minmax.csv") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        d = _dist(_load_tsplib(MTSP / f"{r['instance']}.tsp"))
        lb, _ = lower_bound(d, 0, int(r["m"]), upper=float(r["best_known_minmax"]))
        assert lb <= float(r["best_known_minmax"]) + 1e-4, r        # the file has 4 decimals


def test_tidy_keeps_the_longest_and_shortens_the_total():
    xy = np.random.default_rng(3).uniform(0, 10, (40, 2))
    d = _dist(xy)
    rng = np.random.default_rng(1)
    labels = rng.integers(0, 3, 39)
    routes = [tsp.improve_route([g for g, lab in zip(range(1, 40), labels) if lab == r], d, 0)
              for r in range(3)]
    before = [route_length(r, d, 0) for r in routes]
    out = tidy(routes, d, 0, nearest_points(d, 0, 16))
    after = [route_length(r, d, 0) for r in out]
    assert sorted(sum(out, [])) == list(range(1, 40))
    assert max(after) <= max(before) + 1e-9 and sum(after) <= sum(before) + 1e-9


def test_solve_reports_the_bound_kind_and_is_deterministic():
    xy = np.random.default_rng(5).uniform(0, 100, (60, 2))
    a = solve_minmax(xy, m=3, seeds=4)
    b = solve_minmax(xy, m=3, seeds=4)
    assert a.routes == b.routes and a.lower_bound == b.lower_bound
    assert a.lower_bound_kind == "held_karp" and a.constructor in ("som", "route_first")
    assert a.lower_bound <= a.longest


def test_split_covers_every_guard_on_collinear_ties():
    """Collinear points: arc costs tie in exact arithmetic and not in floats (a regression:
    a guard was dropped)."""
    d = np.array([[0., 0.1, 0.90553851, 1.4], [0.1, 0., 0.80622577, 1.3],
                  [0.90553851, 0.80622577, 0., 0.50990195], [1.4, 1.3, 0.50990195, 0.]])
    for tour in ([1, 0, 2, 3], [0, 1, 2, 3], [3, 2, 0, 1]):
        for m in (1, 2, 3):
            routes = tsp.split_tour(np.array(tour), d, 0, m)
            assert sorted(sum(routes, [])) == [1, 2, 3]
    rng = np.random.default_rng(0)                 # random non-metric matrices too
    for _ in range(20):
        w = rng.random((9, 9)) * 10
        w = w + w.T
        np.fill_diagonal(w, 0)
        for m in (1, 2, 4):
            routes = tsp.split_tour(rng.permutation(9), w, 0, m)
            assert sorted(sum(routes, [])) == list(range(1, 9))
