"""``place``: validate, run a registered method, certify exactly, repair."""
from __future__ import annotations

import logging
import math
import time
from numbers import Integral, Real

import numpy as np

from gridplan.certify import certify
from gridplan.errors import ParamError
from gridplan.maps import GridMap
from gridplan.placement._registry import get_method
from gridplan.placement._state import CoverState
from gridplan.placement.prune import prune_redundant
from gridplan.placement.repair import repair
from gridplan.placement.result import Placement
from gridplan.workspace import Workspace, make_workspace

log = logging.getLogger(__name__)


def place(grid_or_workspace, *, range_m, method, seed, depot=None, robot_radius_m=None, params=None) -> Placement:
    """Guards (sensing locations) that together see every observable reachable cell.

    ``grid_or_workspace``: a ``GridMap`` (then ``depot`` (x, y) metres and ``robot_radius_m``
    build the workspace) or a ready ``Workspace``. ``range_m``: sensing range in metres.
    ``method``: a registered name (``"rds"``, ``"bp"``); ``params``: that method's params
    dataclass (default: its defaults). ``seed``: integer; the same seed gives the same guards.

    The method places guards with the fast (conservative) kernel; redundant ones are dropped
    when ``params.prune`` (``prune.prune_redundant``); then the exact certificate
    (``gridplan.certify``) is computed and anything it finds unseen is repaired by exact RDS
    steps, so the result sees 100 % of the observable targets.

    >>> free = np.ones((6, 10), bool); free[:, 5] = False; free[2, 5] = True   # two rooms, a door
    >>> p = place(GridMap.from_array(free, resolution_m=1.0), range_m=4.0, method="rds", seed=1)
    >>> p.coverage_fraction, bool(p.n_guards >= 2)
    (1.0, True)
    """
    impl = get_method(method)
    params = _params(impl, params)
    seed = _seed(seed)
    start = time.perf_counter()
    workspace = _workspace(grid_or_workspace, depot, robot_radius_m)
    grid = workspace.grid
    # a range beyond the farthest pair of cell centres sees no more: clamp it (else the
    # windows and offset tables grow with the range, not the map)
    range_px = min(_range_px(range_m, grid.resolution_m), max(1.0, math.hypot(grid.shape[0] - 1, grid.shape[1] - 1)))
    state = CoverState(workspace, range_px)
    phase_s = {"setup": time.perf_counter() - start}
    rng = np.random.default_rng(seed)
    phase_s.update(impl.run(state, params, rng))
    n_pruned = 0
    if params.prune:
        start = time.perf_counter()
        n_pruned = prune_redundant(state, rng)
        phase_s["prune"] = time.perf_counter() - start

    start = time.perf_counter()
    guards = np.array(state.guards, dtype=np.int64).reshape(-1, 2)
    cert = certify(grid.free, workspace.reachable, guards, range_px, claimed_windows=state.windows)
    phase_s["certify"] = time.perf_counter() - start

    start = time.perf_counter()
    n_before = len(state.guards)
    unobservable = repair(state, cert.unseen_rc, rng, params.k)
    phase_s["repair"] = time.perf_counter() - start
    n_repair = len(state.guards) - n_before
    n_observable = cert.n_targets - len(unobservable)
    n_seen = cert.n_seen + len(cert.unseen_rc) - len(unobservable)
    if n_repair or len(cert.unseen_rc):
        log.info("%s: certificate found %d unseen cells; repair added %d guards, %d unobservable",
                 method, len(cert.unseen_rc), n_repair, len(unobservable))
    guards = np.array(state.guards, dtype=np.int64).reshape(-1, 2)
    return Placement(
        guards_rc=guards,
        guards_xy=grid.cell_to_world(guards).reshape(-1, 2),
        coverage_fraction=1.0 if n_observable == 0 else n_seen / n_observable,
        n_targets=cert.n_targets,
        unobservable_rc=unobservable,
        n_unreachable=workspace.n_unreachable_free,
        method=impl.name,
        params=params,
        range_m=float(range_m),
        range_px=range_px,
        seed=seed,
        n_repair_guards=n_repair,
        n_pruned_guards=n_pruned,
        phase_s=phase_s,
    )


def _params(impl, params):
    if params is None:
        return impl.params_type()
    if not isinstance(params, impl.params_type):
        raise ParamError(
            f"params for method {impl.name!r} must be {impl.params_type.__name__}, got {type(params).__name__}"
        )
    return params


def _seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise ParamError(f"seed must be an integer >= 0, got {seed!r}")
    return int(seed)


def _workspace(grid_or_workspace, depot, robot_radius_m) -> Workspace:
    if isinstance(grid_or_workspace, Workspace):
        if depot is not None or robot_radius_m not in (None, grid_or_workspace.robot_radius_m):
            raise ParamError("depot and robot_radius_m belong to the Workspace already given; pass a GridMap to set them")
        return grid_or_workspace
    if isinstance(grid_or_workspace, GridMap):
        return make_workspace(grid_or_workspace, depot_xy=depot,
                              robot_radius_m=0.0 if robot_radius_m is None else robot_radius_m)
    raise ParamError(f"place needs a GridMap or a Workspace, got {type(grid_or_workspace).__name__}")


def _range_px(range_m, resolution_m: float) -> float:
    if isinstance(range_m, bool) or not isinstance(range_m, Real) or not math.isfinite(range_m) or range_m <= 0:
        raise ParamError(f"range_m must be a finite number > 0, got {range_m!r}")
    range_px = float(range_m) / resolution_m
    if range_px < 1.0:
        raise ParamError(f"range_m={range_m!r} is smaller than one cell ({resolution_m:g} m)")
    return range_px
