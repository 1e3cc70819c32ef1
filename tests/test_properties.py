"""Issue 7, random maps: the planner on generated maps and parameters, checked independently.

Maps: rooms and corridors, thin walls with one-cell doors, pillars (holes), noise, strips of
1 x N and N x 1 cells; at 0.1 m per cell, 20 x 28, 1 x 40 and 40 x 1. Parameters: range, 1-4 robots,
rds or bp, robot radius 0 or one to one and a half cells, the default start or a random free
cell. For each: the planner either plans or raises one of the documented GridplanErrors
(checked to be true), and the plan is checked against a workspace computed here with scipy
(not the library's OpenCV code):

- every guard lies in the configuration space; `gridplan.certify.certify` on the plan's
  guards sees every reachable cell except ones that no cell of the configuration space sees
  (so the certificate is 1.0 of the observable targets);
- every route starts and ends at the start point, every guard is visited exactly once (and
  its cell centre is on its robot's path), route lengths are the polylines' lengths;
- every path segment stays in closed configuration-space cells: exact test over the cells
  between the segment's grid-line crossings, and dense sampling as a second opinion.

Map shapes and ranges come from short lists so that the jitted kernels compile a few times
only. Example counts come from the Hypothesis profile (`tests/conftest.py`): "ci" by default,
`--hypothesis-profile=long` for many more.
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy import ndimage

import gridplan
from gridplan.certify import certify
from gridplan.errors import GridplanError, MapError, ParamError
from gridplan.params import PlanParams

RES = 0.1
RANGES_M = (0.4, 1.5, 10.0)          # 10 m is beyond every map here: a few guards
RADII_M = (0.0, 0.0, 0.1, 0.15)
ROOM_SHAPES = ((20, 28),)            # one shape for rooms and noise: fewer compilations
NOISE_SHAPES = ROOM_SHAPES
STRIP_SHAPES = ((1, 40), (40, 1))
EIGHT = np.ones((3, 3), bool)

PROPERTY = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# --- maps ------------------------------------------------------------------------------------


def _rect(draw, H, W, max_h=None, max_w=None):
    r0, c0 = draw(st.integers(0, H - 1)), draw(st.integers(0, W - 1))
    h = draw(st.integers(1, max_h or H))
    w = draw(st.integers(1, max_w or W))
    return r0, c0, h, w


@st.composite
def room_maps(draw):
    """Rooms joined by corridors, split by thin walls with one-cell doors, with pillars."""
    H, W = draw(st.sampled_from(ROOM_SHAPES))
    free = np.zeros((H, W), bool)
    centres = []
    for _ in range(draw(st.integers(1, 4))):
        r0, c0, h, w = _rect(draw, H, W, max(2, H // 2), max(2, W // 2))
        free[r0:r0 + h, c0:c0 + w] = True
        centres.append((min(r0 + h // 2, H - 1), min(c0 + w // 2, W - 1)))
    for (ra, ca), (rb, cb) in zip(centres, centres[1:]):       # L-shaped corridors, 1-2 wide
        width = draw(st.integers(1, 2))
        free[min(ra, rb):max(ra, rb) + 1, ca:ca + width] = True
        free[rb:rb + width, min(ca, cb):max(ca, cb) + 1] = True
    for _ in range(draw(st.integers(0, 3))):                   # thin walls with one-cell doors
        if draw(st.booleans()):
            r = draw(st.integers(0, H - 1))
            free[r, :] = False
            for c in draw(st.lists(st.integers(0, W - 1), min_size=1, max_size=2)):
                free[r, c] = True
        else:
            c = draw(st.integers(0, W - 1))
            free[:, c] = False
            for r in draw(st.lists(st.integers(0, H - 1), min_size=1, max_size=2)):
                free[r, c] = True
    for _ in range(draw(st.integers(0, 4))):                   # pillars / holes
        r0, c0, h, w = _rect(draw, H, W, 3, 3)
        free[r0:r0 + h, c0:c0 + w] = False
    return _ensure_free(draw, free)


@st.composite
def noise_maps(draw):
    """An open hall with salt-and-pepper noise (a scan) and holes."""
    H, W = draw(st.sampled_from(NOISE_SHAPES))
    free = np.ones((H, W), bool)
    if draw(st.booleans()):
        free[[0, -1], :] = free[:, [0, -1]] = False
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    density = draw(st.sampled_from((0.02, 0.08, 0.15)))
    free &= rng.random((H, W)) >= density
    for _ in range(draw(st.integers(0, 3))):
        r0, c0, h, w = _rect(draw, H, W, 4, 4)
        free[r0:r0 + h, c0:c0 + w] = False
    return _ensure_free(draw, free)


@st.composite
def strip_maps(draw):
    """1 x N and N x 1 maps: free runs with blocked cells between them."""
    H, W = draw(st.sampled_from(STRIP_SHAPES))
    n = H * W
    line = np.zeros(n, bool)
    for _ in range(draw(st.integers(1, 4))):
        a = draw(st.integers(0, n - 1))
        line[a:a + draw(st.integers(1, n))] = True
    for i in draw(st.lists(st.integers(0, n - 1), max_size=4)):
        line[i] = False
    return _ensure_free(draw, line.reshape(H, W))


def _ensure_free(draw, free):
    if not free.any():
        free[draw(st.integers(0, free.shape[0] - 1)), draw(st.integers(0, free.shape[1] - 1))] = True
    return free


# --- an independent workspace (scipy, not the library's OpenCV code) -------------------------


def clearance_cells(free):
    """Distance from each cell centre to the nearest blocked cell centre, outside the map blocked."""
    return ndimage.distance_transform_edt(np.pad(free, 1))[1:-1, 1:-1]


def component(mask, rc):
    labels, _ = ndimage.label(mask, structure=EIGHT)
    return labels == labels[rc] if mask[rc] else np.zeros_like(mask)


def world_to_rc(grid, xy):
    """World metres -> continuous (row, col), snapped to the half-cell lattice it came from."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    col = (xy[:, 0] - grid.origin[0]) / grid.resolution_m
    row = grid.shape[0] - (xy[:, 1] - grid.origin[1]) / grid.resolution_m
    rc = np.stack([row, col], axis=1)
    snapped = np.round(rc * 2) / 2
    return np.where(np.abs(rc - snapped) < 1e-6, snapped, rc)


# --- the collision check ---------------------------------------------------------------------


def _closed_cells(v: float) -> list[int]:
    """Indices of the closed unit intervals [k, k+1] that hold coordinate v."""
    k = round(v)
    return [k - 1, k] if abs(v - k) < 1e-9 else [math.floor(v)]


def point_ok(ok, p) -> bool:
    H, W = ok.shape
    return any(0 <= r < H and 0 <= c < W and ok[r, c] for r in _closed_cells(p[0]) for c in _closed_cells(p[1]))


def segment_ok_exact(ok, p, q) -> bool:
    """Every point of segment p-q lies in a closed cell of `ok`: between two consecutive
    grid-line crossings the segment stays in one cell (or on one grid line), so the midpoint
    of each stretch decides it; the crossings lie in the closure of the stretches around them."""
    ts = {0.0, 1.0}
    for a0, a1 in ((p[0], q[0]), (p[1], q[1])):
        if a1 != a0:
            lo, hi = sorted((a0, a1))
            ts.update((k - a0) / (a1 - a0) for k in range(math.ceil(lo), math.floor(hi) + 1))
    ts = sorted(ts)
    p, q = np.asarray(p, float), np.asarray(q, float)
    checks = [p, q] + [p + (q - p) * (a + b) / 2 for a, b in zip(ts, ts[1:]) if b > a]
    return all(point_ok(ok, x) for x in checks)


def segment_ok_sampled(ok, p, q, per_cell=40) -> bool:
    p, q = np.asarray(p, float), np.asarray(q, float)
    n = max(2, int(np.ceil(np.abs(q - p).max() * per_cell)) + 1)
    pts = p + (q - p) * np.linspace(0.0, 1.0, n)[:, None]
    # a sample inside the open cell (r, c) needs ok[r, c]; samples on grid lines are left to
    # the exact check (they may rightly be on a corner between blocked cells)
    frac = np.abs(pts - np.round(pts))
    inner = (frac > 1e-6).all(axis=1)
    cells = np.floor(pts[inner]).astype(int)
    H, W = ok.shape
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < H) & (cells[:, 1] >= 0) & (cells[:, 1] < W)
    return bool(inside.all() and ok[cells[:, 0], cells[:, 1]].all())


def test_segment_check_itself():
    ok = np.array([[True, False], [False, True]])
    assert segment_ok_exact(ok, (0.5, 0.5), (1.5, 1.5))           # through the shared corner
    assert not segment_ok_exact(ok, (0.5, 0.5), (1.5, 0.6))       # into a blocked cell
    assert not segment_ok_exact(ok, (0.5, 0.5), (0.5, 1.5))
    assert segment_ok_exact(ok, (1.0, 0.0), (1.0, 1.0))           # along an edge of a free cell
    ok = np.array([[True, True, True], [True, False, True]])
    assert segment_ok_exact(ok, (1.0, 0.5), (1.0, 2.5))           # along the wall's top edge
    assert not segment_ok_exact(ok, (1.2, 0.5), (1.2, 2.5))
    assert not segment_ok_sampled(ok, (1.2, 0.5), (1.2, 2.5))
    assert segment_ok_sampled(ok, (0.5, 0.5), (0.5, 2.5))


# --- the property ------------------------------------------------------------------------------

params_strategy = st.fixed_dictionaries({
    "range_m": st.sampled_from(RANGES_M),
    "robots": st.integers(1, 4),
    "method": st.sampled_from(("rds", "bp")),
    "robot_radius_m": st.sampled_from(RADII_M),
    "seed": st.integers(0, 3),
    "clean": st.booleans(),
})


def opened(mask: np.ndarray, side: int) -> np.ndarray:
    """Cells of ``mask`` inside some ``side`` x ``side`` square of mask cells (off-map counts
    as outside): the opening, computed from its definition."""
    if side <= 1:
        return mask.copy()
    pad = np.pad(mask, side - 1)
    full = np.lib.stride_tricks.sliding_window_view(pad, (side, side)).all(axis=(2, 3))  # by top-left
    covered = np.lib.stride_tricks.sliding_window_view(np.pad(full, side - 1), (side, side)).any(axis=(2, 3))
    H, W = mask.shape
    return covered[side - 1 : side - 1 + H, side - 1 : side - 1 + W] & mask


def cleaned_targets(free: np.ndarray, reachable: np.ndarray, depot) -> tuple[np.ndarray, np.ndarray]:
    """(sight, targets) of the default clean-up (0.15 m opening, specks < 0.02 m^2), computed
    here from their definitions with scipy, independently of gridplan.cleanup."""
    side = max(1, int(math.floor(0.15 / RES + 0.5)))
    speck_cells = int(math.ceil(0.02 / RES**2 - 1e-9))
    labels, n = ndimage.label(~free, structure=np.ones((3, 3)))
    sight = free.copy()
    for i, box in enumerate(ndimage.find_objects(labels), start=1):
        touches = box[0].start == 0 or box[1].start == 0 or box[0].stop == free.shape[0] or box[1].stop == free.shape[1]
        if not touches and np.count_nonzero(labels[box] == i) < speck_cells:
            sight |= labels == i
    candidates = opened(sight, side) & free & reachable
    if not candidates.any():
        return sight, candidates
    if not candidates[depot]:
        cells = np.argwhere(candidates)
        depot = tuple(cells[int(np.argmin(((cells - np.asarray(depot)) ** 2).sum(axis=1)))])
    return sight, component(candidates, depot)


def check_plan_or_documented_error(free, params, start_index):
    grid = gridplan.GridMap.from_array(free, resolution_m=RES)
    H, W = free.shape
    clearance = clearance_cells(free)
    radius_px = params["robot_radius_m"] / RES
    fits = free & (clearance >= radius_px - 1e-6)
    start_xy = None
    if start_index is not None:
        cells = np.argwhere(free)
        start_rc = tuple(int(v) for v in cells[start_index % len(cells)])
        start_xy = tuple(float(v) for v in grid.cell_to_world(start_rc))
    params = dict(params)
    clean = params.pop("clean")
    map_params = {} if clean else {"map": {"clean_m": 0.0, "speck_m2": 0.0}}
    try:
        plan = gridplan.plan(grid, PlanParams.from_dict({**params, "start_xy": start_xy, "routings": 2, **map_params}))
    except GridplanError as exc:      # must be a documented case, and true
        message = str(exc)
        assert "\n" not in message
        if "fits nowhere" in message:
            assert isinstance(exc, MapError) and not fits.any(), message
        elif "closer than the robot radius" in message:
            assert isinstance(exc, ParamError) and start_xy is not None and not fits[start_rc], message
        else:
            raise AssertionError(f"undocumented error: {type(exc).__name__}: {message}") from exc
        return None
    if start_xy is not None:
        assert fits[start_rc], "planned from a start where the robot does not fit"

    depot = tuple(int(v) for v in grid.world_to_cell(plan.start_xy))
    if start_xy is not None:
        assert depot == start_rc
    assert fits[depot]
    reachable = component(free, depot)
    cspace = component(fits & reachable, depot)
    assert plan.map_summary["reachable_cells"] == reachable.sum()
    assert plan.map_summary["cspace_cells"] == cspace.sum()

    # certificate: 1.0 of the observable targets, checked with certify on the plan's guards
    guards = np.asarray(plan.guards_rc, dtype=np.int64).reshape(-1, 2)
    assert len(guards) >= 1 and cspace[guards[:, 0], guards[:, 1]].all()
    assert len({tuple(g) for g in guards.tolist()}) == len(guards)
    # beyond the farthest pair of cell centres a range sees no more: clamp (equal visibility)
    range_px = min(params["range_m"] / RES, max(1.0, math.hypot(H - 1, W - 1)))
    sight, targets = cleaned_targets(free, reachable, depot) if clean else (free, reachable)
    cert = certify(sight, targets, guards, range_px)
    assert cert.n_targets == plan.certificate["reachable_cells"]
    assert len(cert.unseen_rc) == plan.certificate["unobservable_cells"]
    assert plan.coverage_fraction == 1.0
    if len(cert.unseen_rc):           # each unseen cell is seen from no cell of the cspace
        unseen = np.zeros_like(free)
        unseen[tuple(cert.unseen_rc.T)] = True
        assert certify(sight, unseen, np.argwhere(cspace), range_px).n_seen == 0
    raw = certify(free, reachable, guards, range_px)  # the raw map: every blocked cell blocks
    assert plan.certificate["raw_reachable_cells"] == raw.n_targets
    assert plan.certificate["raw_unseen_cells"] == len(raw.unseen_rc)
    assert plan.certificate["raw_fraction"] == pytest.approx(raw.fraction, abs=1e-12)

    # routes: closed at the start, every guard once, collision-free in the cspace
    assert len(plan.robots) == params["robots"]
    visited = sorted(g for r in plan.robots for g in r.guards)
    assert visited == list(range(len(guards)))
    start = np.array([depot[0] + 0.5, depot[1] + 0.5])
    for route in plan.robots:
        path = world_to_rc(grid, route.path_xy)
        assert len(path) >= 1
        assert np.allclose(path[0], start, atol=1e-9) and np.allclose(path[-1], start, atol=1e-9)
        assert route.length_m == pytest.approx(np.linalg.norm(np.diff(route.path_xy, axis=0), axis=1).sum(), rel=1e-12)
        # the guards' cell centres appear on the path in the route's order
        k = 0
        for g in route.guards:
            centre = guards[g] + 0.5
            while k < len(path) and not np.allclose(path[k], centre, atol=1e-9):
                k += 1
            assert k < len(path), f"guard {g} is not on its robot's path"
        for p, q in zip(path[:-1], path[1:]):
            assert segment_ok_exact(cspace, p, q), (p.tolist(), q.tolist())
            assert segment_ok_sampled(cspace, p, q), (p.tolist(), q.tolist())
        if not route.guards:
            assert route.length_m == 0.0
    assert plan.longest_m >= plan.lower_bound_m - 1e-9
    idle = sum(1 for r in plan.robots if not r.guards)
    if idle:
        assert "stay at the depot" in plan.note
    return plan


@PROPERTY
@given(free=room_maps(), params=params_strategy, start=st.none() | st.integers(0, 10**6))
def test_planner_on_random_office_maps(free, params, start):
    check_plan_or_documented_error(free, params, start)


@PROPERTY
@given(free=noise_maps(), params=params_strategy, start=st.none() | st.integers(0, 10**6))
def test_planner_on_random_noisy_maps(free, params, start):
    check_plan_or_documented_error(free, params, start)


@PROPERTY
@given(free=strip_maps(), params=params_strategy, start=st.none() | st.integers(0, 10**6))
def test_planner_on_1xN_and_Nx1_maps(free, params, start):
    check_plan_or_documented_error(free, params, start)
