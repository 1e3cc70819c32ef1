"""Open routes (start != end per robot): exact cost, the pair-node matrix, and the solver
against brute force on small cases (every assignment and every order enumerated)."""
import itertools

import numpy as np
import pytest

from gridplan.routing import mission_costs
from gridplan.routing.open_routes import (improve_open_routes, open_cost, open_costs, open_lower_bound, orient,
                                          pair_matrix, ruin_and_recreate, solve_open)


def _instance(seed: int, n_guards: int, m: int = 2):
    """Random points: robot starts ``0..m-1``, ends ``m..2m-1``, then guards; Euclidean costs."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 10, (2 * m + n_guards, 2))
    cost = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    return xy, cost, list(range(m)), list(range(m, 2 * m)), list(range(2 * m, 2 * m + n_guards))


def _best_path(cost, start, end, guards) -> float:
    if not guards:
        return float(cost[start, end])
    return min(open_cost(p, cost, start, end) for p in itertools.permutations(guards))


def brute_force_two(cost, starts, ends, guards) -> float:
    """The optimal longest open route of two robots, by enumeration."""
    best = np.inf
    for mask in range(2 ** len(guards)):
        a = [g for i, g in enumerate(guards) if mask >> i & 1]
        b = [g for i, g in enumerate(guards) if not mask >> i & 1]
        best = min(best, max(_best_path(cost, starts[0], ends[0], a), _best_path(cost, starts[1], ends[1], b)))
    return best


def test_open_cost_is_the_sum_of_the_path_edges():
    """An open route costs start -> guards -> end, not back to the start."""
    _, cost, starts, ends, guards = _instance(0, 3, m=1)
    route = guards[::-1]
    expected = cost[0, route[0]] + cost[route[0], route[1]] + cost[route[1], route[2]] + cost[route[2], 1]
    assert open_cost(route, cost, 0, 1) == pytest.approx(expected)
    assert open_costs([[]], cost, [0], [1])[0] == pytest.approx(cost[0, 1])


@pytest.mark.parametrize("seed", range(5))
def test_pair_node_route_is_the_mean_of_both_orientations(seed):
    """A closed route through the pair node costs the mean of its two open orientations; the
    pair matrix is symmetric and keeps the triangle inequality."""
    _, cost, starts, ends, guards = _instance(seed, 6)
    matrix, node = pair_matrix(cost, starts, ends, guards)
    assert np.allclose(matrix, matrix.T)
    n = len(matrix)
    assert (matrix[:, None, :] <= matrix[:, :, None] + matrix[None, :, :] + 1e-9).all()
    route = [0, 3, 1, 5]        # positions in ``guards``
    closed = [int(node[0]), *(len(set(node.tolist())) + i for i in route), int(node[0])]
    closed_cost = matrix[closed[:-1], closed[1:]].sum()
    g = [guards[i] for i in route]
    both = open_cost(g, cost, starts[0], ends[0]) + open_cost(g[::-1], cost, starts[0], ends[0])
    assert closed_cost == pytest.approx(both / 2)
    assert open_cost(orient(g, cost, starts[0], ends[0]), cost, starts[0], ends[0]) <= closed_cost + 1e-9
    assert n == len(guards) + 2


@pytest.mark.parametrize("som_seeds", [0, 2])
@pytest.mark.parametrize("seed,n_guards", [(s, n) for s in range(8) for n in (5, 7)])
def test_solve_open_matches_brute_force(seed, n_guards, som_seeds):
    """Two robots, up to 7 guards, with and without the SOM start on the pair-node matrix: every
    guard visited once, costs exact, the longest route optimal (enumerated), above the bound."""
    xy, cost, starts, ends, guards = _instance(seed, n_guards)
    res = solve_open(xy, cost, starts, ends, guards, seeds=som_seeds, kicks=30)
    assert sorted(g for r in res.routes for g in r) == guards
    assert np.allclose(res.costs, open_costs(res.routes, cost, starts, ends))
    optimum = brute_force_two(cost, starts, ends, guards)
    assert res.longest == pytest.approx(optimum, rel=1e-9)
    assert res.lower_bound <= optimum + 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_solve_open_in_mission_time_matches_brute_force(seed):
    """The time objective (driving plus dwell at each guard, none at starts and ends)."""
    xy, lengths, starts, ends, guards = _instance(10 + seed, 6)
    cost = mission_costs(lengths, speed_mps=0.5, dwell_s=4.0, docks=starts + ends)
    res = solve_open(xy, cost, starts, ends, guards, seeds=2, kicks=30)
    for route, s, e, c in zip(res.routes, starts, ends, res.costs):
        p = [s, *route, e]
        assert c == pytest.approx(sum(lengths[a, b] for a, b in zip(p[:-1], p[1:])) / 0.5 + 4.0 * len(route))
    assert res.longest == pytest.approx(brute_force_two(cost, starts, ends, guards), rel=1e-9)


def test_ruin_and_recreate_is_seeded_and_never_worse():
    """Same seed, same routes; the kicks never lengthen the longest route."""
    _, cost, starts, ends, guards = _instance(4, 30, m=3)
    plain = improve_open_routes([guards, [], []], cost, starts, ends)
    kicked = ruin_and_recreate([guards, [], []], cost, starts, ends, kicks=20, seed=5)
    assert kicked == ruin_and_recreate([guards, [], []], cost, starts, ends, kicks=20, seed=5)
    assert open_costs(kicked, cost, starts, ends).max() <= open_costs(plain, cost, starts, ends).max() + 1e-9


def test_improve_open_routes_never_loses_a_guard_or_gets_longer():
    """From a bad start (every guard on one robot) the longest route only shrinks."""
    _, cost, starts, ends, guards = _instance(3, 20, m=3)
    before = open_costs([guards, [], []], cost, starts, ends).max()
    routes = improve_open_routes([guards, [], []], cost, starts, ends)
    assert sorted(g for r in routes for g in r) == guards
    assert open_costs(routes, cost, starts, ends).max() < before


def test_lower_bound_counts_the_drive_home():
    """A robot far from its dock bounds the longest route even with no guard for it."""
    xy = np.array([[0., 0], [0, 0], [20, 0], [0, 0], [1, 0]])
    cost = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    assert open_lower_bound(cost, [0, 2], [1, 3], [4]) == pytest.approx(20.0)
    res = solve_open(xy, cost, [0, 2], [1, 3], [4], seeds=1)
    # either robot keeps the longest at 20 m; the one driving home past the guard adds nothing to the total
    assert res.longest == pytest.approx(20.0) and res.routes == ((), (4,))
