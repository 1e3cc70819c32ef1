"""``solve_minmax``: MinMax multiple-TSP routes (SOM + 2-opt, then MinMax local search)."""
from __future__ import annotations

import dataclasses
import logging
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from gridplan.compile_cache import compile_seconds
from gridplan.numba_cache import compile_seconds as numba_compile_seconds
from gridplan.kernels.two_opt import two_opt_routes
from gridplan.routing import _validate
from gridplan.routing.local_search import minmax_local_search, nearest_points, route_docks, route_lengths
from gridplan.routing.params import RouteFirstParams, RoutingParams, SearchParams
from gridplan.routing.result import MinMaxResult, RouteSet
from gridplan.routing.route_first import better, finish as finish_routes, route_first_routes, score
from gridplan.routing.search import ruin_recreate_starts
from gridplan.routing.som_batch import cpu_workers, som_backend, som_routes
from gridplan.kernels.tsp import improve_route, minmax_lower_bound

log = logging.getLogger(__name__)
SEARCH_KICKS = 2
SOM_SHARE = 0.25   # of a time limit, for the SOM seeds with their 2-opt and moves (docs/decisions.md)
SHORT_SEARCH_PER_GUARD = 50   # fewer iterations a guard under a time limit: the note says the limit was short
SOM_S_PER_GUARD2 = 4e-7   # one SOM seed with its 2-opt and moves, s per guard^2 (3.5e-7: 1934 guards, 2-core VM)


def _best(routes_per_seed, dist, docks, seeds) -> RouteSet:
    lengths = np.array([route_lengths(routes, dist, docks) for routes in routes_per_seed])
    longest = lengths.max(axis=1)
    b = int(longest.argmin())
    return RouteSet(tuple(tuple(int(g) for g in r) for r in routes_per_seed[b]), lengths[b],
                    longest, seeds[b], lengths.sum(axis=1))


def contract_docks(dist: np.ndarray, docks) -> tuple[np.ndarray, int]:
    """``(matrix, 0)``: the docks merged into one depot (point 0, its distance to a guard the
    nearest dock's), the guards after it in index order. Every route from a dock is at least
    as long in the contracted matrix, so a bound there is a bound for the docks."""
    docks = np.unique(np.asarray(docks, np.int64))
    guards = np.setdiff1d(np.arange(dist.shape[0]), docks)
    out = np.zeros((len(guards) + 1, len(guards) + 1))
    out[1:, 1:] = dist[np.ix_(guards, guards)]
    out[0, 1:] = dist[np.ix_(docks, guards)].min(axis=0)
    out[1:, 0] = dist[np.ix_(guards, docks)].min(axis=1)
    return out, 0


def lower_bound(dist: np.ndarray, depot, m: int, *, upper: float | None = None,
                iters: int | None = None, deadline: float | None = None) -> tuple[float, str]:
    """``(bound, kind)``: the larger of twice the farthest point (``"farthest"``) and the
    Lagrangian forest bound (``"held_karp"``; :func:`gridplan.kernels.tsp.minmax_lower_bound`,
    valid on any matrix). ``iters`` defaults to ``clip(3e8 / n**2, 60, 300)`` subgradient steps
    (the dense spanning tree costs ``n**2`` each), none begun after ``deadline`` (a
    ``time.perf_counter()`` value). ``depot``: one point, or one dock per robot (bounded on
    :func:`contract_docks`: each guard's distance from its nearest dock)."""
    dist, depot = _one_depot(dist, depot)
    n = dist.shape[0]
    far = _farthest_bound(dist, depot)
    if n <= 2:
        return far, "farthest"
    if iters is None:
        iters = int(np.clip(3e8 / n**2, 60, 300))
    hk = minmax_lower_bound(dist, depot, m, upper=upper, iters=iters, deadline=deadline)
    return (hk, "held_karp") if hk > far else (far, "farthest")


def _bound(dist, depot, m: int, upper: float, deadline: float | None) -> tuple[float, str, bool]:
    """:func:`lower_bound` by the deadline, and whether the deadline cut its steps short."""
    bound, kind = lower_bound(dist, depot, m, upper=upper, deadline=deadline)
    return bound, kind, deadline is not None and time.perf_counter() >= deadline


def _one_depot(dist: np.ndarray, depot) -> tuple[np.ndarray, int]:
    """``(dist, depot)`` as given for one depot; for one dock per robot, :func:`contract_docks`."""
    return contract_docks(dist, depot) if np.ndim(depot) else (dist, depot)


def _farthest_bound(dist: np.ndarray, depot: int) -> float:
    """Twice the farthest point from ``depot``: a robot must reach it and come back."""
    return float(2 * np.delete(dist[depot], depot).max(initial=0.0))


def _on_cores(fn, count: int) -> list:
    """``fn(slice(0, count))`` computed as one slice per CPU core, from threads, the lists
    joined: the same results for an ``fn`` whose item results depend on their item alone and
    whose work is compiled code that releases the GIL (numba ``nogil``)."""
    workers = min(cpu_workers(), count)
    if workers <= 1:
        return fn(slice(0, count))
    size = -(-count // workers)
    with ThreadPoolExecutor(workers) as pool:
        parts = pool.map(fn, [slice(i, i + size) for i in range(0, count, size)])
        return [out for part in parts for out in part]


def _two_opt_on_cores(routes, dist, docks) -> list[list[int]]:
    """:func:`two_opt_routes` on one slice of ``routes`` per CPU core (:func:`_on_cores`;
    measured on 2 cores: 1.3x on 64 x 4 routes of 75 guards, 1.7x on 4 x 8 routes of 240).
    ``docks``: one point for every route, or one per route."""
    docks = route_docks(docks, len(routes))
    return _on_cores(lambda sl: two_opt_routes(routes[sl], dist, docks[sl]), len(routes))


def solve_minmax(points, *, depot=0, m: int, seeds=1, distances=None,
                 params: RoutingParams | None = None) -> MinMaxResult:
    """Closed routes for ``m`` robots from ``points[depot]`` visiting every other point once,
    minimising the longest route; best of ``seeds`` SOM runs (one batched JAX call).

    ``points``: (n, 2) coordinates. ``distances``: optional (n, n) path lengths (e.g. geodesic
    on a map, or mission costs, :func:`gridplan.routing.mission_costs`) used instead of
    Euclidean ones; the SOM then keeps its neurons on shortest paths. ``seeds``: a count
    (seeds 0..seeds-1) or a sequence of ints. ``depot``: one point every robot starts from, or
    a sequence of ``m`` docks, robot ``r``'s route closed at ``depot[r]`` (the docks are no
    guards; the same dock may serve several robots).

    >>> import numpy as np
    >>> pts = np.array([[0., 0.], [2, 0], [2, 1], [-2, 0], [-2, -1]])
    >>> res = solve_minmax(pts, m=2, seeds=4)
    >>> sorted(sorted(r) for r in res.routes), round(res.longest, 3)
    ([[1, 2], [3, 4]], 5.236)
    """
    params = params or RoutingParams()
    clock = _Clock(params.time_limit_s)
    xy = _validate.check_points(points)
    n = len(xy)
    m = _validate.check_int("m", m, low=1)
    docks = _validate.check_docks(depot, n, m)
    depot = int(docks[0]) if (docks == docks[0]).all() else docks     # one shared depot: as before
    seeds = _validate.check_seeds(seeds)
    asked = len(seeds)
    if distances is None:
        dist = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    else:
        dist = _validate.check_distances(distances, n, docks)
    is_dock = set(docks.tolist())
    guards = [i for i in range(n) if i not in is_dock]

    if len(guards) <= m:    # one guard per robot (optimal at one depot)
        routes = _few_guards(guards, dist, docks)
        note = f"{len(guards)} guards for {m} robots: {m - len(guards)} robots stay at {_home(depot)}"
        best = _best([routes] * len(seeds), dist, docks, seeds)
        bound = _farthest_bound(*_one_depot(dist, depot))
        return MinMaxResult(best, best, int(docks[0]), seeds, bound, note if m > len(guards) else "",
                            docks=tuple(docks.tolist()), timings_s=clock.spent())

    nearest = nearest_points(dist, docks, params.local_search.neighbours)
    skip_som = _som_unaffordable(len(guards), depot, params)
    paper, improved, seeds = ([], [], ()) if skip_som else _seed_runs(
        xy, distances if distances is None else dist, dist, depot, docks, m, seeds, nearest, params, clock)
    paper_set = _best(paper, dist, docks, seeds) if paper else None
    improved_set = _best(improved, dist, docks, seeds) if improved else None
    # the bound (compiled, nogil) on a second core while the best seeds are polished and
    # searched; its step target is the best longest route so far
    bounding = ThreadPoolExecutor(1)
    try:
        upper = improved_set.longest if improved_set else None    # read now: the polish rebinds improved_set
        bound_job = bounding.submit(clock.timed, "bound", lambda: _bound(dist, depot, m, upper, clock.deadline))
        improved_set, constructor, rf_longest = clock.timed("construct", lambda: _polish(
            improved, improved_set, dist, docks, depot, m, guards, nearest, params))
        clock.exclude_compiles()
        improved_set, stopped_by, iterations = _search(improved_set, dist, docks, guards, params, clock)
        bound, kind, bound_cut = bound_job.result()
        stopped_by = "budget" if bound_cut or len(seeds) < asked else stopped_by    # (a skipped SOM too)
    finally:    # an exception in the polish leaves the bound's thread to end on its own
        bounding.shutdown(wait=False, cancel_futures=True)
    notes = []
    idle = sum(1 for r in improved_set.routes if not r)
    if idle:
        notes.append(f"{idle} of {m} robots stay at {_home(depot)}")
    if skip_som:
        notes.append(f"no SOM seed ran: one would take about {SOM_S_PER_GUARD2 * len(guards) ** 2:.0f} s on "
                     f"{len(guards)} guards, more than {SOM_SHARE:.0%} of the time limit; no paper (SOM + 2-opt) figure")
    elif len(seeds) < asked:
        notes.append(f"the time limit ran {len(seeds)} of {asked} routing seeds")
    if params.search.enabled and stopped_by == "budget" and iterations < SHORT_SEARCH_PER_GUARD * len(guards):
        notes.append(f"the search ran {iterations} iterations for {len(guards)} guards in the time limit "
                     f"({params.time_limit_s:g} s): a longer time limit (--time-limit) would likely shorten the routes")
    result = MinMaxResult(paper_set, improved_set, int(docks[0]), seeds, bound, "; ".join(notes), kind, constructor,
                          rf_longest, docks=tuple(docks.tolist()), timings_s=clock.spent(), stopped_by=stopped_by,
                          search_iterations=iterations)
    log.info("solve_minmax: n=%d m=%d seeds=%d paper %.4g improved %.4g (%s; lower bound %.4g, %s)", n, m,
             len(seeds), np.nan if paper_set is None else paper_set.longest, result.longest, constructor, bound, kind)
    return result


def _som_unaffordable(n_guards: int, depot, params: RoutingParams) -> bool:
    """Whether the SOM seeds are left out: under a time limit, when one seed is expected
    (``SOM_S_PER_GUARD2 * n_guards**2``) to spend the SOM's whole share of it and the route-first
    constructor can start the search instead (on, one depot). A rule on sizes, not the clock:
    the same instance and limit skip it on every machine."""
    rf_ok = params.route_first.enabled and np.ndim(depot) == 0
    limit = params.time_limit_s
    return rf_ok and limit is not None and SOM_S_PER_GUARD2 * n_guards ** 2 > SOM_SHARE * limit


def _seed_runs(xy, som_dist, dist, depot, docks, m, seeds, nearest, params: RoutingParams, clock: "_Clock"):
    """``(paper, improved, seeds_run)``: each seed's SOM routes with 2-opt (the paper's method)
    and with the MinMax moves after them. With a time limit the seeds run a chunk at a time
    (one seed per CPU core; all at once on an accelerator, where the batch is the point) until
    :data:`SOM_SHARE` of the budget is spent or the next chunk would overspend it; the first
    chunk always runs. A seed's routes depend on its seed alone, so the seeds run give the
    routes they give in one batch."""
    chunk = len(seeds) if clock.deadline is None or som_backend() == "jax" else cpu_workers()
    share_s = None if clock.limit_s is None else SOM_SHARE * clock.limit_s
    paper, improved, spent_s = [], [], 0.0
    for first in range(0, len(seeds), chunk):
        part = seeds[first:first + chunk]
        t0, compiled0 = time.perf_counter(), _compiled_s()
        som = clock.timed("som", lambda: som_routes(xy, som_dist, depot=depot, m=m, seeds=part, params=params.som))
        clock.exclude_compiles()
        flat = clock.timed("two_opt", lambda: _two_opt_on_cores([r for routes in som for r in routes], dist,
                                                                 np.tile(docks, len(part))))
        runs = [flat[k * m:(k + 1) * m] for k in range(len(part))]
        paper += runs
        improved += clock.timed("moves", lambda: _on_cores(
            lambda sl: [minmax_local_search(routes, dist, docks, params.local_search, nearest=nearest)[0]
                        for routes in runs[sl]], len(runs)))
        last_s = time.perf_counter() - t0 - (_compiled_s() - compiled0)
        spent_s += last_s
        if share_s is not None and spent_s + last_s > share_s:
            break
    return paper, improved, seeds[:len(paper)]


def _polish(improved, improved_set, dist, docks, depot, m, guards, nearest, params):
    """The best ``polish_seeds`` SOM results and the route-first constructor's routes, each
    finished (Or-opt, MinMax moves, tidy-up); the best of them and ``improved_set``'s routes.
    Returns the route set, the constructor that gave it and the route-first longest route."""
    rf = params.route_first
    final, constructor, best_key, rf_longest = None if improved_set is None else improved_set.routes, "som", None, None
    # the constructor splits one tour at one depot: with several docks the SOM's routes are polished
    build = rf.enabled and np.ndim(depot) == 0
    if build or rf.polish_seeds:
        ls = params.local_search
        k = ls.neighbours
        near_t = nearest[:, :16] if k is not None and k >= 16 else nearest_points(dist, docks, 16)

        def finish(routes):
            if params.search.enabled:     # the search finishes the best of them (measured: a
                return [list(r) for r in routes]   # polished start ends no shorter, for seconds)
            return finish_routes(routes, dist, docks, ls, nearest, near_t, with_tidy=rf.tidy)

        keys = [score(r, dist, docks) for r in improved]
        order = sorted(range(len(improved)), key=lambda k: (keys[k][0], k))   # as _best: first min
        candidates = [(finish(improved[k]), "som") for k in order[:rf.polish_seeds]]
        if build:
            built = finish(route_first_routes(dist, depot, m, _with_search(rf, params.search)))
            rf_longest = float(route_lengths(built, dist, docks).max())
            candidates.append((built, "route_first"))
        best_key = None if final is None else score(final, dist, docks)
        for routes, label in candidates:
            if sorted(g for r in routes for g in r) != guards:     # defensive: never lose a guard
                log.warning("solve_minmax: %s routes do not visit every guard once: dropped", label)
                continue
            key = score(routes, dist, docks)
            if best_key is None or better(key, best_key):
                final, constructor, best_key = tuple(tuple(int(g) for g in r) for r in routes), label, key
        per_seed = ((np.zeros(0), None, np.zeros(0)) if improved_set is None     # no SOM seed ran
                    else (improved_set.per_seed_longest, improved_set.best_seed, improved_set.per_seed_total))
        improved_set = RouteSet(tuple(tuple(int(g) for g in r) for r in final), route_lengths(final, dist, docks),
                                *per_seed)
    return improved_set, constructor, rf_longest


class _Clock:
    """The routing budget: seconds per phase and the deadline (None: no limit); JAX's and
    numba's one-off compilations (``compile``) are not charged to it."""

    def __init__(self, time_limit_s: float | None):
        self.start = time.perf_counter()
        self.limit_s = time_limit_s
        self.deadline = None if time_limit_s is None else self.start + time_limit_s
        self.seconds: dict[str, float] = {}
        self._compiled = _compiled_s()

    def exclude_compiles(self) -> None:
        """Move the deadline by the compilations since the last call (or the start)."""
        now = _compiled_s()
        self.exclude("compile", now - self._compiled)
        self._compiled = now

    def timed(self, phase: str, fn):
        t = time.perf_counter()
        try:
            return fn()
        finally:
            self.seconds[phase] = self.seconds.get(phase, 0.0) + time.perf_counter() - t

    def exclude(self, phase: str, seconds: float) -> None:
        """Seconds not charged to the budget (the deadline moves by them), kept as ``phase``."""
        if seconds > 0:
            self.seconds[phase] = self.seconds.get(phase, 0.0) + seconds
            if self.deadline is not None:
                self.deadline += seconds

    def spent(self) -> dict[str, float]:
        """Each phase's seconds and ``total`` (the bound runs beside the others)."""
        return {**{k: round(v, 4) for k, v in self.seconds.items()},
                "total": round(time.perf_counter() - self.start, 4)}


def _compiled_s() -> float:
    """Seconds this process has compiled: JAX's kernels and numba's (once per install)."""
    return compile_seconds() + numba_compile_seconds()


def _search(improved_set: RouteSet, dist, docks, guards, params: RoutingParams, clock: _Clock):
    """The anytime search from the best routes so far, one run a CPU core
    (:func:`ruin_recreate_starts`), kept when better (longest, then total); returns the route
    set, ``stopped_by`` and the iterations run."""
    if not params.search.enabled:
        return improved_set, "converged", 0
    out = clock.timed("search", lambda: ruin_recreate_starts(improved_set.routes, dist, docks, params.search,
                                                             cpu_workers(), deadline=clock.deadline))
    if sorted(g for r in out.routes for g in r) != guards:      # defensive: never lose a guard
        log.warning("solve_minmax: the search's routes do not visit every guard once: dropped")
        return improved_set, out.stopped_by, out.iterations
    routes = [improve_route(r, dist, int(d)) for r, d in zip(out.routes, docks)]   # 2-opt + Or-opt each
    if better(score(routes, dist, docks), score(improved_set.routes, dist, docks)):
        routes = tuple(tuple(int(g) for g in r) for r in routes)
        improved_set = dataclasses.replace(improved_set, routes=routes, lengths=route_lengths(routes, dist, docks))
    return improved_set, out.stopped_by, out.iterations


def _with_search(rf: RouteFirstParams, search: SearchParams) -> RouteFirstParams:
    """The constructor's tour gets at most ``SEARCH_KICKS`` kicks per point when the search
    follows (measured on nrw1379, m = 5: 20 kicks cost 1.3 s more and the search ended no
    shorter)."""
    if not search.enabled or rf.kicks_per_point <= SEARCH_KICKS:
        return rf
    return dataclasses.replace(rf, kicks_per_point=SEARCH_KICKS)


def _home(depot) -> str:
    return "their docks" if np.ndim(depot) else "the depot"


def _few_guards(guards, dist, docks) -> list[list[int]]:
    """At most one guard per robot: each guard, farthest first, to the free robot whose dock is
    nearest (at one depot: guard ``i`` to robot ``i``, the optimum)."""
    routes = [[] for _ in docks]
    if (docks == docks[0]).all():
        for r, g in enumerate(guards):
            routes[r] = [g]
        return routes
    free = list(range(len(docks)))
    for g in sorted(guards, key=lambda g: -dist[docks, g].min()):
        r = min(free, key=lambda r: (dist[docks[r], g] + dist[g, docks[r]], r))
        routes[r] = [g]
        free.remove(r)
    return routes
