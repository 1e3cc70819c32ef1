"""``place``: validate, run a registered method, certify exactly, repair."""
from __future__ import annotations

import dataclasses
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
from gridplan.placement.prune import prune_redundant, select_for_target
from gridplan.placement.repair import repair
from gridplan.placement.params import check_coverage  # noqa: F401  (re-export)
from gridplan.placement.result import Placement
from gridplan.workspace import Workspace, make_workspace

log = logging.getLogger(__name__)


def place(grid_or_workspace, *, range_m, method, seed, depot=None, robot_radius_m=None, params=None,
          coverage: float = 1.0) -> Placement:
    """Guards (sensing locations) that together see every observable reachable cell.

    ``grid_or_workspace``: a ``GridMap`` (then ``depot`` (x, y) metres and ``robot_radius_m``
    build the workspace) or a ready ``Workspace``. ``range_m``: sensing range in metres.
    ``method``: a registered name (``"rds"``, ``"bp"``); ``params``: that method's params
    dataclass (default: its defaults). ``seed``: integer; the same seed gives the same guards.

    The method places guards with the fast (conservative) kernel; redundant ones are dropped
    when ``params.prune`` (``prune.prune_redundant``); then the exact certificate
    (``gridplan.certify``) is computed and anything it finds unseen is repaired by exact RDS
    steps, so the result sees 100 % of the observable targets.

    ``coverage`` < 1 *(ours)*: the fewest of the method's guards whose claims hold that fraction
    of the targets are kept (``prune.select_for_target``, instead of the pruning), and the
    repair fills up to that fraction only. The result also holds ``raw_fraction``: what the
    guards see exactly of the raw map (specks blocking, every reachable free cell a target).

    >>> free = np.ones((6, 10), bool); free[:, 5] = False; free[2, 5] = True   # two rooms, a door
    >>> p = place(GridMap.from_array(free, resolution_m=1.0), range_m=4.0, method="rds", seed=1)
    >>> p.coverage_fraction, bool(p.n_guards >= 2)
    (1.0, True)
    """
    impl = get_method(method)
    params = _params(impl, params)
    coverage = check_coverage(coverage)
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
    if coverage < 1.0:
        start = time.perf_counter()
        n_pruned = select_for_target(state, rng, math.ceil(coverage * workspace.n_targets - 1e-9))
        phase_s["select"] = time.perf_counter() - start
    elif params.prune:
        start = time.perf_counter()
        n_pruned = prune_redundant(state, rng)
        phase_s["prune"] = time.perf_counter() - start

    done = certify_and_repair(state, workspace, range_px, rng, params.k, coverage)
    phase_s.update(done.phase_s)
    return Placement(
        guards_rc=done.guards_rc,
        guards_xy=grid.cell_to_world(done.guards_rc).reshape(-1, 2),
        coverage_fraction=done.fraction,
        n_targets=done.n_targets,
        unobservable_rc=done.unobservable_rc,
        n_unreachable=workspace.n_unreachable_free,
        method=impl.name,
        params=params,
        range_m=float(range_m),
        range_px=range_px,
        seed=seed,
        n_repair_guards=done.n_repair,
        n_pruned_guards=n_pruned,
        phase_s=phase_s,
        coverage_target=coverage,
        raw_fraction=done.raw_fraction,
        n_raw_targets=workspace.n_raw_targets,
        raw_unseen_rc=done.raw_unseen_rc,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class Certified:
    """The outcome of ``certify_and_repair``: final guards and what the exact test says."""

    guards_rc: np.ndarray
    n_targets: int
    n_seen: int
    unobservable_rc: np.ndarray
    n_repair: int
    raw_fraction: float
    raw_unseen_rc: np.ndarray
    phase_s: dict

    @property
    def fraction(self) -> float:
        """Seen over observable targets when everything observable is seen (a full cover),
        else seen over all targets (a coverage target below 1)."""
        n_left = self.n_targets - self.n_seen - len(self.unobservable_rc)
        denominator = self.n_targets if n_left else self.n_targets - len(self.unobservable_rc)
        return 1.0 if denominator == 0 else self.n_seen / denominator


def certify_and_repair(state, workspace: Workspace, range_px: float, rng: np.random.Generator, k: int,
                       coverage: float = 1.0) -> Certified:
    """Certify the guards of ``state`` exactly on ``workspace``, repair up to ``coverage`` of
    the targets, and certify the result on the raw map (specks blocking, every reachable cell a
    target): ``raw_fraction`` (``raw_certificate``). ``state``: a ``WindowGeometry`` with
    ``guards`` and ``windows`` (the repair appends to both)."""
    phase_s = {}
    start = time.perf_counter()
    guards = np.array(state.guards, dtype=np.int64).reshape(-1, 2)
    cert = certify(workspace.sight_free, workspace.targets, guards, range_px)
    phase_s["certify"] = time.perf_counter() - start

    start = time.perf_counter()
    n_before = len(state.guards)
    allowed = cert.n_targets - math.ceil(coverage * cert.n_targets - 1e-9)
    unobservable, left = repair(state, cert.unseen_rc, rng, k, allowed_unseen=allowed)
    phase_s["repair"] = time.perf_counter() - start
    n_repair = len(state.guards) - n_before
    if n_repair or len(cert.unseen_rc):
        log.info("certificate found %d unseen cells; repair added %d guards, %d unobservable, %d left",
                 len(cert.unseen_rc), n_repair, len(unobservable), len(left))
    guards = np.array(state.guards, dtype=np.int64).reshape(-1, 2)
    n_seen = cert.n_targets - len(unobservable) - len(left)
    if workspace.cleanup is None:
        raw_unseen = np.vstack([unobservable, left])
        raw_fraction = 1.0 if cert.n_targets == 0 else n_seen / cert.n_targets
    else:
        start = time.perf_counter()
        raw_unseen, raw_fraction = raw_certificate(workspace, guards, range_px, np.vstack([unobservable, left]))
        phase_s["raw_certify"] = time.perf_counter() - start
    return Certified(guards, cert.n_targets, n_seen, unobservable, n_repair, float(raw_fraction), raw_unseen, phase_s)


def raw_certificate(workspace: Workspace, guards_rc: np.ndarray, range_px: float, unseen_rc: np.ndarray):
    """``(raw_unseen_rc, raw_fraction)``: what ``guards_rc`` see exactly of the raw map (its
    ``free`` blocking sight, ``raw_targets`` to see), given ``unseen_rc``, the cleaned targets
    they leave unseen. Where the raw map's masks equal the cleaned ones (no clean-up change, as
    on a generated map) that is the same certificate, row-major; else it is computed anew."""
    if not (np.array_equal(workspace.grid.free, workspace.sight_free)
            and np.array_equal(workspace.raw_targets, workspace.targets & workspace.sight_free)):
        raw = certify(workspace.grid.free, workspace.raw_targets, guards_rc, range_px)
        return raw.unseen_rc, raw.fraction
    unseen = np.zeros(workspace.grid.shape, dtype=bool)
    unseen[tuple(np.asarray(unseen_rc, np.int64).reshape(-1, 2).T)] = True
    n_raw = int(np.count_nonzero(workspace.raw_targets))
    raw_unseen = np.argwhere(unseen)
    return raw_unseen, 1.0 if n_raw == 0 else (n_raw - len(raw_unseen)) / n_raw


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
